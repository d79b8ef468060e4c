"""Fit results and the ``calibration.json`` file (schema ``camchar.calibration/1``).

A :class:`FitResult` keeps everything one fit produced (model, view poses, the observations it used,
residuals, covariance, diagnostics) so that reports and ``camchar convert`` need nothing else.
A :class:`CalibrationResult` holds the fits of one calibration run and writes
``calibration.json``::

    {
      "schema": "camchar.calibration/1",
      "created": "2026-12-12T20:30:00Z",
      "image_size": [768, 576],
      "board": {Board.to_dict()} | null,             # null for a control-point CSV
      "data": {"source": "...", "n_views_total": 30, "n_views_used": 29, "n_points_used": 1560,
               "rejected": [{"image": "...", "reason": "..."}]},
      "models": {
        "heikkila": {
          "model": {CameraModel.to_dict()},          # rebuild with camchar.calib.model_from_dict
          "param_names": [...], "params": [...],
          "param_std": [...],                        # 1-sigma; null for a parameter held fixed
          "fixed": ["k3"],
          "correlation": [[...]],                    # free and fixed parameters; null rows for fixed
          "residual_kind": "pixel" | "angle",
          "rms_per_coordinate_px": 0.14,             # mrcal's: sqrt(mean over x and y coordinates)
          "rms_per_point_px": 0.20,                  # OpenCV's: sqrt(mean squared point distance)
          "rms_angle_rad": 2.1e-4 | null,            # angle models: sqrt(mean squared ray angle)
          "per_view_rms_px": [...],                  # per-point RMS within each used view
          "views": ["img1.png", ...],                # names of the used views (index = residuals.view)
          "rt_cam_board": [[rx, ry, rz, tx, ty, tz], ...],  # board -> camera: x_cam = R(r) x_board + t
                                                     # (Rodrigues, metres); "poses" in older files
          "residuals": {"view": [...], "point": [...], "observed_px": [[c, r], ...],
                        "residual_px": [[dc, dr], ...],   # model minus observed (pixel equivalents)
                        "residual_rad": [[daz, del], ...] | null},
          "outliers": [{"view": "...", "point": 17, "residual_px": 3.2, "reason": "..."}],
          "warnings": ["..."],
          "cv_rms_px": 0.21 | null,                  # leave-views-out: per-point RMS on held-out views
          "cv_folds": 5,
          "fov_deg": {"horizontal": .., "vertical": .., "diagonal": ..},
          "files": {"imagecal": "heikkila.imagecal.txt", "imagecal_poly1": "heikkila.poly1.imagecal.txt",
                    "opencv": .., "mrcal": .., "ros": ..},   # written by camchar.calib.export
          "imagecal_approximation": [                # null for polynomial models (written exactly)
              {"order": 3, "file": "heikkila.imagecal.txt", "n_samples": 27936,
               "max_px": 0.9, "rms_px": 0.2, "max_mrad": 1.1, "rms_mrad": 0.12},
              {"order": 1, "file": "heikkila.poly1.imagecal.txt", ...}],
          "fit_time_s": 0.08,
          "extra": {...}                             # method specifics: Heikkilä step 4, mrcal grid ...
        }, ...
      },
      "comparison": [{"model": .., "n_params": .., "rms_per_point_px": .., "rms_per_coordinate_px": ..,
                      "cv_rms_px": .., "fx": .., "fy": .., "cx": .., "cy": .., "fov_deg": {..},
                      "max_diff_px": {"other": px, ...},          # whole image (incl. extrapolation)
                      "max_diff_observed_px": {"other": px, ...}}],  # where there were observations
      "model_diff": [{"a": .., "b": .., "max_px": .., "rms_px": .., "max_observed_px": ..,
                      "rms_observed_px": .., "rotation_deg": .., "valid": ..}],
      "recommended": {"model": "opencv5", "reason": "..."},
      "warnings": ["..."]
    }

For polynomial angle models ``fx``/``fy`` in the comparison are the reciprocal of the linear
(angle per pixel) terms and ``cx``/``cy`` the polynomial origin.

Examples
--------
>>> r = CalibrationResult(image_size=(640, 480), board=None, data_summary={"source": "x"})
>>> r.to_dict()["schema"]
'camchar.calibration/1'
"""

from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from camchar.calib.bundle import CalibData
from camchar.calib.model import CameraModel, model_from_dict
from camchar.errors import InputError
from camchar.io.atomic import atomic_write_json, raw_json
from camchar.targets import Board
from camchar.io.jsonfile import read_json

__all__ = ["FitResult", "CalibrationResult", "SCHEMA", "load_calibration", "StoredCalibration", "StoredFit",
           "DataSummary", "Residuals", "Outlier", "ImagecalApproximation", "Uncertainty", "Recommendation",
           "ModelDiff"]

SCHEMA = "camchar.calibration/1"


def _f(x):
    """Float or None (JSON null) for non-finite values."""
    if x is None:
        return None
    x = float(x)
    return x if np.isfinite(x) else None


#: Decimals kept of the per-point arrays in ``calibration.json``: a micro-pixel, a nanoradian
#: (far below any detector's precision; shorter numbers write and read faster).
PX_DECIMALS, RAD_DECIMALS = 6, 9


def _arr(a, decimals: int | None = None):
    """Nested lists of floats (rounded to ``decimals``), non-finite values as None (JSON null).

    Examples
    --------
    >>> _arr([[1.23456789, np.nan]], 3)
    [[1.235, None]]
    """
    a = np.asarray(a, float)
    if decimals is not None:
        a = np.round(a, decimals)
    bad = ~np.isfinite(a)
    if not bad.any():
        return a.tolist()
    out = a.tolist()
    for idx in zip(*np.nonzero(bad)):  # few: set them one by one in the nested lists
        ref = out
        for i in idx[:-1]:
            ref = ref[i]
        ref[idx[-1]] = None
    return out


@dataclass
class FitResult:
    """One fitted model with its data, residuals, uncertainties and diagnostics.

    ``rt_cam_board`` is ``(V, 6)``, mrcal's naming: per used view a rotation vector (Rodrigues)
    ``r`` and a translation ``t`` in metres taking board coordinates to camera coordinates,
    ``x_cam = R(r) x_board + t`` (:func:`~camchar.calib.geometry.transform_points`).
    """

    name: str
    model: CameraModel
    rt_cam_board: np.ndarray
    data: CalibData
    kind: str
    free: np.ndarray
    residual_px: np.ndarray
    residual_rad: np.ndarray | None
    cov: np.ndarray
    sigma2: float
    outliers: list[dict] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    cv_rms_px: float | None = None
    cv_folds: int = 0
    fit_time_s: float = 0.0
    files: dict = field(default_factory=dict)
    extra: dict = field(default_factory=dict)
    imagecal_approximation: list | None = None
    #: What is computed once and kept: the field of view, grid rays, the encoded residuals.
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def param_std(self) -> np.ndarray:
        sd = np.sqrt(np.abs(np.diag(self.cov)))
        sd[~self.free] = np.nan
        return sd

    @property
    def correlation(self) -> np.ndarray:
        sd = np.sqrt(np.abs(np.diag(self.cov)))
        with np.errstate(invalid="ignore", divide="ignore"):
            return self.cov / np.outer(sd, sd)

    @property
    def rms_per_coordinate_px(self) -> float:
        return float(np.sqrt(np.mean(self.residual_px**2)))

    @property
    def rms_per_point_px(self) -> float:
        return float(np.sqrt(np.mean(np.sum(self.residual_px**2, axis=1))))

    @property
    def rms_angle_rad(self) -> float | None:
        if self.residual_rad is None:
            return None
        return float(np.sqrt(np.mean(np.sum(self.residual_rad**2, axis=1))))

    @property
    def per_view_rms_px(self) -> np.ndarray:
        out = np.full(self.data.n_views, np.nan)
        for v, m in self.data.views():
            if m.any():
                out[v] = np.sqrt(np.mean(np.sum(self.residual_px[m] ** 2, axis=1)))
        return out

    def field_of_view_deg(self) -> dict[str, float]:
        """The model's :meth:`~camchar.calib.model.CameraModel.field_of_view_deg`, computed
        once (in the fit's worker: the comparison and ``calibration.json`` both want it)."""
        if "fov_deg" not in self._cache:
            self._cache["fov_deg"] = self.model.field_of_view_deg()
        return dict(self._cache["fov_deg"])

    def grid_rays(self, step_px: int) -> np.ndarray:
        """The model's rays ``(M, 3)`` at ``model.pixel_grid(step_px)``, computed once (the
        projection differences between models compare them pair by pair)."""
        key = ("grid_rays", int(step_px))
        if key not in self._cache:
            self._cache[key] = self.model.unproject(self.model.pixel_grid(int(step_px)))
        return self._cache[key]

    def residuals_record(self, encoded: bool = False) -> dict[str, Any]:
        """Per point: view and point index, observed pixel and residuals (``calibration.json``'s
        ``residuals``); ``encoded``: each array as its JSON text (:class:`~camchar.io.atomic.RawJSON`),
        encoded once and kept (the bulk of the file: a worker encodes it beside the other fits,
        :meth:`encode_residuals`)."""
        if encoded and "residuals_json" in self._cache:
            return self._cache["residuals_json"]
        rec = {
            "view": self.data.view.tolist(), "point": self.data.point.tolist(),
            "observed_px": _arr(self.data.pixels, PX_DECIMALS), "residual_px": _arr(self.residual_px, PX_DECIMALS),
            "residual_rad": None if self.residual_rad is None else _arr(self.residual_rad, RAD_DECIMALS),
        }
        return {k: raw_json(v) for k, v in rec.items()} if encoded else rec

    def encode_residuals(self) -> None:
        """Encode :meth:`residuals_record` now and keep the text for :meth:`to_dict`
        ``(encoded=True)``: the residuals are final once the fit is finished."""
        self._cache["residuals_json"] = self.residuals_record(encoded=True)

    def precompute(self, grid_step_px: int) -> None:
        """Compute now what is kept for later (:meth:`field_of_view_deg`, :meth:`grid_rays` of
        ``grid_step_px``, :meth:`encode_residuals`): in the fit's worker, off the serial path."""
        self.field_of_view_deg()
        self.grid_rays(grid_step_px)
        self.encode_residuals()

    def to_dict(self, encoded: bool = False) -> dict[str, Any]:
        """The fit's ``calibration.json`` record; ``encoded``: its per-point arrays as JSON text
        (see :meth:`residuals_record`), for :func:`~camchar.io.atomic.dumps_json`."""
        names = list(self.model.param_names)
        sd = self.param_std
        return {
            "model": self.model.to_dict(),
            "param_names": names,
            "params": _arr(self.model.params),
            "param_std": [None if not self.free[i] else _f(sd[i]) for i in range(len(names))],
            "fixed": [n for n, f in zip(names, self.free) if not f],
            "correlation": _arr(self.correlation),
            "residual_kind": self.kind,
            "rms_per_coordinate_px": self.rms_per_coordinate_px,
            "rms_per_point_px": self.rms_per_point_px,
            "rms_angle_rad": self.rms_angle_rad,
            "per_view_rms_px": _arr(self.per_view_rms_px),
            "views": list(self.data.view_names),
            "rt_cam_board": _arr(self.rt_cam_board),
            "residuals": self.residuals_record(encoded),
            "outliers": self.outliers,
            "warnings": self.warnings,
            "cv_rms_px": _f(self.cv_rms_px),
            "cv_folds": self.cv_folds,
            "fov_deg": {k: _f(v) for k, v in self.field_of_view_deg().items()},
            "files": dict(self.files),
            "imagecal_approximation": self.imagecal_approximation,
            "fit_time_s": float(self.fit_time_s),
            "extra": self.extra,
        }


@dataclass
class CalibrationResult:
    """All fits of one calibration run; ``to_dict`` is the ``calibration.json`` content."""

    image_size: tuple[int, int]
    board: Board | None
    data_summary: dict
    fits: dict[str, FitResult] = field(default_factory=dict)
    comparison: list[dict] = field(default_factory=list)
    model_diff: list[dict] = field(default_factory=list)
    recommended: dict | None = None
    warnings: list[str] = field(default_factory=list)

    def to_dict(self, encoded: bool = False) -> dict[str, Any]:
        """The ``calibration.json`` content (``encoded``: see :meth:`FitResult.to_dict`)."""
        return {
            "schema": SCHEMA,
            "created": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
            "image_size": list(self.image_size),
            "board": None if self.board is None else self.board.to_dict(),
            "data": self.data_summary,
            "models": {n: f.to_dict(encoded) for n, f in self.fits.items()},
            "comparison": self.comparison,
            "model_diff": self.model_diff,
            "recommended": self.recommended,
            "warnings": self.warnings,
        }

    def save(self, path, force: bool = False) -> Path:
        """Write ``calibration.json`` atomically (refusing to overwrite unless ``force``)."""
        return atomic_write_json(path, self.to_dict(encoded=True), force=force)


# --- reading calibration.json back: one typed, read-only view for the report and other readers ----
@dataclass(frozen=True)
class DataSummary:
    """``data``: what the calibration was fitted from."""

    source: str | None = None
    n_views_total: int | None = None
    n_views_used: int | None = None
    n_points_used: int | None = None
    rejected: tuple[dict, ...] = ()  # {"image", "reason"}
    n_outliers: int | None = None
    screening_model: str | None = None


@dataclass(frozen=True)
class Residuals:
    """``models[name].residuals``: one row per observation used by the fit."""

    view: np.ndarray  # (N,) int
    point: np.ndarray  # (N,) int
    observed_px: np.ndarray  # (N, 2)
    residual_px: np.ndarray  # (N, 2) model minus observed
    residual_rad: np.ndarray | None = None  # (N, 2) angle models


@dataclass(frozen=True)
class Outlier:
    """One rejected observation (``point`` None: the whole view)."""

    view: str
    point: int | None = None
    residual_px: float | None = None
    reason: str | None = None


@dataclass(frozen=True)
class ImagecalApproximation:
    """How closely one written imagecal (angle polynomial) file follows the fitted model."""

    order: int
    file: str | None = None
    n_samples: int | None = None
    max_px: float | None = None
    rms_px: float | None = None
    max_mrad: float | None = None
    rms_mrad: float | None = None
    covered_rms_px: float | None = None  # over the image the views covered
    covered_max_px: float | None = None
    target_px: float | None = None  # the RMS the order was chosen to reach there


@dataclass(frozen=True)
class Uncertainty:
    """Projection uncertainty over the image (1-sigma, px) on a pixel grid, when the fit stored it."""

    grid_px: np.ndarray  # (M, 2)
    stdev_px: np.ndarray  # (M,), NaN where not available
    median_px: float | None = None
    max_px: float | None = None
    what: str | None = None


@dataclass(frozen=True)
class StoredFit:
    """One ``models[name]`` entry of ``calibration.json``; ``camera`` is the rebuilt CameraModel."""

    name: str
    camera: CameraModel
    model: dict  # the CameraModel.to_dict form as stored
    param_names: tuple[str, ...]
    params: np.ndarray
    param_std: np.ndarray  # NaN for a fixed parameter
    fixed: tuple[str, ...] = ()
    correlation: np.ndarray | None = None
    residual_kind: str | None = None
    rms_per_coordinate_px: float | None = None
    rms_per_point_px: float | None = None
    rms_angle_rad: float | None = None
    per_view_rms_px: np.ndarray | None = None  # (V,) NaN for a view without points
    views: tuple[str, ...] = ()
    rt_cam_board: np.ndarray | None = None  # (V, 6) board -> camera: rotation vector, translation (m)
    residuals: Residuals | None = None
    outliers: tuple[Outlier, ...] = ()
    warnings: tuple[str, ...] = ()
    cv_rms_px: float | None = None
    cv_folds: int = 0
    fov_deg: dict = field(default_factory=dict)  # horizontal, vertical, diagonal
    files: dict = field(default_factory=dict)
    imagecal_approximation: tuple[ImagecalApproximation, ...] | None = None
    fit_time_s: float | None = None
    uncertainty: Uncertainty | None = None
    uncertainty_error: str | None = None
    extra: dict = field(default_factory=dict)

    @property
    def lens_model(self) -> str:
        """The lens-model family (``pinhole-brown``, ``poly``, ``mrcal``, ...)."""
        return str(self.model.get("model", ""))

    @property
    def n_free(self) -> int:
        return len(self.param_names) - len(self.fixed)


@dataclass(frozen=True)
class Recommendation:
    model: str
    reason: str | None = None


@dataclass(frozen=True)
class ModelDiff:
    """One ``model_diff`` entry: projection difference between two models after the best rotation."""

    a: str
    b: str
    max_px: float | None = None
    rms_px: float | None = None
    max_observed_px: float | None = None
    rms_observed_px: float | None = None
    rotation_deg: float | None = None
    valid: int | None = None


@dataclass(frozen=True)
class StoredCalibration:
    """``calibration.json`` read back (:func:`load_calibration`); every field as the writer stored it.

    ``comparison`` rows are kept as the stored dicts (their columns are what the writer chose to
    compare); every other part is typed. Keys this reader does not know are ignored.
    """

    path: Path
    image_size: tuple[int, int]
    models: dict[str, StoredFit]
    board: Board | None = None
    data: DataSummary = DataSummary()
    comparison: tuple[dict, ...] = ()
    model_diff: tuple[ModelDiff, ...] = ()
    recommended: Recommendation | None = None
    warnings: tuple[str, ...] = ()
    created: str | None = None

    @property
    def recommended_fit(self) -> StoredFit | None:
        """The recommended model's entry (None when the file names none or an absent one)."""
        return self.models.get(self.recommended.model) if self.recommended else None

    def diff(self, a: str, b: str) -> ModelDiff | None:
        """The ``model_diff`` entry between ``a`` and ``b`` (either order), or None."""
        return next((d for d in self.model_diff if {d.a, d.b} == {a, b}), None)


class _Reader:
    """Typed access to one JSON object, raising InputError naming the file and the key."""

    def __init__(self, path: Path):
        self.path = path

    def fail(self, where: str, what: str):
        raise InputError(f"{where}: {what} (file incomplete or corrupt)", self.path)

    def obj(self, v, where: str, optional: bool = True) -> dict:
        if v is None and optional:
            return {}
        if not isinstance(v, dict):
            self.fail(where, "expected an object")
        return v

    def num(self, v, where: str) -> float | None:
        if v is None:
            return None
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(where, f"expected a number, got {type(v).__name__}")
        return float(v)

    def int_(self, v, where: str) -> int | None:
        x = self.num(v, where)
        return None if x is None else int(x)

    def str_(self, v, where: str) -> str | None:
        return None if v is None else str(v)

    def strs(self, v, where: str) -> tuple[str, ...]:
        if v is None:
            return ()
        if not isinstance(v, list):
            self.fail(where, "expected a list")
        return tuple(str(x) for x in v)

    def array(self, v, where: str, cols: int | None = None, optional: bool = True) -> np.ndarray | None:
        if v is None and optional:
            return None
        try:
            a = np.array([[np.nan if x is None else x for x in r] if isinstance(r, list) else
                          (np.nan if r is None else r) for r in v], dtype=float)
        except (TypeError, ValueError):
            self.fail(where, "expected a list of numbers")
        if cols is not None:
            if a.size == 0:
                a = a.reshape(0, cols)
            if a.ndim != 2 or a.shape[1] != cols:
                self.fail(where, f"expected rows of {cols} numbers")
        a.setflags(write=False)
        return a


def _read_fit(rd: _Reader, name: str, m) -> StoredFit:
    w = f"models.{name}"
    m = rd.obj(m, w, optional=False)
    md = rd.obj(m.get("model"), f"{w}.model", optional=False)
    try:
        camera = model_from_dict(md)
    except InputError as e:
        rd.fail(f"{w}.model", e.message)
    except (TypeError, ValueError, KeyError) as e:
        rd.fail(f"{w}.model", f"cannot rebuild the camera model ({type(e).__name__}: {e})")
    names = rd.strs(m.get("param_names"), f"{w}.param_names") or tuple(camera.param_names)
    params = rd.array(m.get("params"), f"{w}.params")
    params = np.asarray(camera.params, float) if params is None else params
    sd = rd.array(m.get("param_std"), f"{w}.param_std")
    sd = np.full(len(names), np.nan) if sd is None else sd
    if params.shape != (len(names),) or sd.shape != (len(names),):
        rd.fail(w, "param_names, params and param_std differ in length")
    r = m.get("residuals")
    res = None
    if r is not None:
        r = rd.obj(r, f"{w}.residuals")
        res = Residuals(view=rd.array(r.get("view") or [], f"{w}.residuals.view").astype(int),
                        point=rd.array(r.get("point") or [], f"{w}.residuals.point").astype(int),
                        observed_px=rd.array(r.get("observed_px") or [], f"{w}.residuals.observed_px", 2),
                        residual_px=rd.array(r.get("residual_px") or [], f"{w}.residuals.residual_px", 2),
                        residual_rad=rd.array(r.get("residual_rad"), f"{w}.residuals.residual_rad", 2))
        if len(res.observed_px) != len(res.residual_px):
            rd.fail(f"{w}.residuals", "observed_px and residual_px differ in length")
    outl = []
    for i, o in enumerate(m.get("outliers") or []):
        o = rd.obj(o, f"{w}.outliers[{i}]", optional=False)
        outl.append(Outlier(str(o.get("view", "?")), rd.int_(o.get("point"), f"{w}.outliers[{i}].point"),
                            rd.num(o.get("residual_px"), f"{w}.outliers[{i}].residual_px"),
                            rd.str_(o.get("reason"), "")))
    approx = None
    if m.get("imagecal_approximation") is not None:
        approx = []
        for i, a in enumerate(m["imagecal_approximation"]):
            ww = f"{w}.imagecal_approximation[{i}]"
            a = rd.obj(a, ww, optional=False)
            approx.append(ImagecalApproximation(
                rd.int_(a.get("order"), ww), rd.str_(a.get("file"), ww), rd.int_(a.get("n_samples"), ww),
                *(rd.num(a.get(k), f"{ww}.{k}") for k in ("max_px", "rms_px", "max_mrad", "rms_mrad", "covered_rms_px",
                                                          "covered_max_px", "target_px"))))
        approx = tuple(approx)
    extra = rd.obj(m.get("extra"), f"{w}.extra")
    unc, unc_err = _read_uncertainty(rd, m.get("uncertainty", extra.get("uncertainty")), w)
    corr = rd.array(m.get("correlation"), f"{w}.correlation", len(names)) if m.get("correlation") else None
    key = "rt_cam_board" if m.get("rt_cam_board") else "poses"  # "poses" in files written before the rename
    rt = rd.array(m.get(key), f"{w}.{key}", 6) if m.get(key) else None
    return StoredFit(
        name=name, camera=camera, model=md, param_names=names, params=params, param_std=sd,
        fixed=rd.strs(m.get("fixed"), f"{w}.fixed"), correlation=corr,
        residual_kind=rd.str_(m.get("residual_kind"), w),
        **{k: rd.num(m.get(k), f"{w}.{k}") for k in ("rms_per_coordinate_px", "rms_per_point_px", "rms_angle_rad",
                                                     "cv_rms_px", "fit_time_s")},
        per_view_rms_px=rd.array(m.get("per_view_rms_px"), f"{w}.per_view_rms_px"),
        views=rd.strs(m.get("views"), f"{w}.views"), rt_cam_board=rt, residuals=res, outliers=tuple(outl),
        warnings=rd.strs(m.get("warnings"), f"{w}.warnings"), cv_folds=rd.int_(m.get("cv_folds"), w) or 0,
        fov_deg={k: rd.num(v, f"{w}.fov_deg.{k}") for k, v in rd.obj(m.get("fov_deg"), f"{w}.fov_deg").items()},
        files={str(k): str(v) for k, v in rd.obj(m.get("files"), f"{w}.files").items() if v},
        imagecal_approximation=approx, uncertainty=unc, uncertainty_error=unc_err, extra=extra)


def _read_uncertainty(rd: _Reader, u, where: str) -> tuple[Uncertainty | None, str | None]:
    """The projection-uncertainty map, or (None, the reason the fit gave for not having one)."""
    if not isinstance(u, dict):
        return None, None
    if u.get("error"):
        return None, str(u["error"])
    if not u.get("grid_px") or not u.get("stdev_px"):
        return None, None
    w = f"{where}.uncertainty"
    g = rd.array(u["grid_px"], f"{w}.grid_px", 2)
    sd = rd.array(u["stdev_px"], f"{w}.stdev_px")
    if sd.shape != (len(g),):
        rd.fail(w, "grid_px and stdev_px differ in length")
    return (Uncertainty(g, sd, rd.num(u.get("median_px"), w), rd.num(u.get("max_px"), w), rd.str_(u.get("what"), w)),
            None)


def load_calibration(path) -> StoredCalibration:
    """Read a ``calibration.json`` into a typed, read-only :class:`StoredCalibration`.

    Fields added to the schema later are optional here, so older files still load; keys this
    reader does not know are ignored.

    Raises
    ------
    InputError
        Unreadable file, invalid JSON, another schema, or a required part (``image_size``,
        ``models`` with rebuildable camera models) missing or of the wrong type, naming the file.

    Examples
    --------
    >>> import tempfile, os
    >>> from camchar.calib import PinholeBrown
    >>> cam = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=319.5, cy=239.5)
    >>> p = os.path.join(tempfile.mkdtemp(), "calibration.json")
    >>> d = {"schema": SCHEMA, "image_size": [640, 480], "models": {"pinhole": {"model": cam.to_dict()}},
    ...      "recommended": {"model": "pinhole", "reason": "only one"}, "future_key": 1}
    >>> _ = atomic_write_json(p, d)
    >>> c = load_calibration(p)
    >>> c.image_size, float(c.recommended_fit.camera.params[0]), c.recommended_fit.rms_per_point_px
    ((640, 480), 500.0, None)
    """
    path = Path(path)
    d = read_json(path, SCHEMA, "camchar calibration")
    rd = _Reader(path)
    size = d.get("image_size")
    if not (isinstance(size, list) and len(size) == 2 and all(isinstance(v, (int, float)) and v > 0 for v in size)):
        rd.fail("image_size", "expected [width, height] in pixels")
    models = d.get("models")
    if not isinstance(models, dict):
        rd.fail("models", "expected an object of fitted models")
    board = None
    if d.get("board") is not None:
        try:
            board = Board.from_dict(rd.obj(d["board"], "board"))
        except (InputError, TypeError, ValueError) as e:
            rd.fail("board", getattr(e, "message", str(e)))
    ds = rd.obj(d.get("data"), "data")
    data = DataSummary(rd.str_(ds.get("source"), "data"),
                       *(rd.int_(ds.get(k), f"data.{k}") for k in ("n_views_total", "n_views_used", "n_points_used")),
                       tuple(x for x in (ds.get("rejected") or []) if isinstance(x, dict)),
                       rd.int_(ds.get("n_outliers"), "data.n_outliers"), rd.str_(ds.get("screening_model"), "data"))
    rec = d.get("recommended")
    if isinstance(rec, dict) and rec.get("model"):
        rec = Recommendation(str(rec["model"]), rd.str_(rec.get("reason"), "recommended"))
    elif rec is not None:
        rd.fail("recommended", "expected {\"model\", \"reason\"}")
    diffs = []
    for i, x in enumerate(d.get("model_diff") or []):
        x = rd.obj(x, f"model_diff[{i}]", optional=False)
        diffs.append(ModelDiff(str(x.get("a")), str(x.get("b")),
                               *(rd.num(x.get(k), f"model_diff[{i}].{k}") for k in
                                 ("max_px", "rms_px", "max_observed_px", "rms_observed_px", "rotation_deg")),
                               rd.int_(x.get("valid"), f"model_diff[{i}].valid")))
    comp = d.get("comparison") or []
    if not isinstance(comp, list) or not all(isinstance(r, dict) for r in comp):
        rd.fail("comparison", "expected a list of objects")
    return StoredCalibration(
        path=path, image_size=(int(size[0]), int(size[1])),
        models={str(n): _read_fit(rd, str(n), m) for n, m in models.items()},
        board=board, data=data, comparison=tuple(comp), model_diff=tuple(diffs), recommended=rec,
        warnings=rd.strs(d.get("warnings"), "warnings"), created=rd.str_(d.get("created"), "created"))
