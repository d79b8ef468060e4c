"""Fit results and the ``calibration.json`` file (schema ``camchar.calibration/1``).

A :class:`FitResult` keeps everything one fit produced (model, poses, the observations it used,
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
          "poses": [[rx, ry, rz, tx, ty, tz], ...],  # board -> camera, Rodrigues + metres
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
from camchar.io.atomic import atomic_write_json
from camchar.targets import Board
from camchar.io.jsonfile import read_json

__all__ = ["FitResult", "CalibrationResult", "SCHEMA", "load_calibration"]

SCHEMA = "camchar.calibration/1"


def _f(x):
    """Float or None (JSON null) for non-finite values."""
    if x is None:
        return None
    x = float(x)
    return x if np.isfinite(x) else None


def _arr(a):
    """Nested lists of floats, non-finite values as None (JSON null)."""
    a = np.asarray(a, float)
    if np.all(np.isfinite(a)):
        return a.tolist()
    return np.where(np.isfinite(a), a, None).tolist()


@dataclass
class FitResult:
    """One fitted model with its data, residuals, uncertainties and diagnostics."""

    name: str
    model: CameraModel
    poses: np.ndarray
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

    def to_dict(self) -> dict[str, Any]:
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
            "poses": _arr(self.poses),
            "residuals": {
                "view": self.data.view.tolist(), "point": self.data.point.tolist(),
                "observed_px": _arr(self.data.pixels), "residual_px": _arr(self.residual_px),
                "residual_rad": None if self.residual_rad is None else _arr(self.residual_rad),
            },
            "outliers": self.outliers,
            "warnings": self.warnings,
            "cv_rms_px": _f(self.cv_rms_px),
            "cv_folds": self.cv_folds,
            "fov_deg": {k: _f(v) for k, v in self.model.field_of_view_deg().items()},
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

    def to_dict(self) -> dict[str, Any]:
        return {
            "schema": SCHEMA,
            "created": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
            "image_size": list(self.image_size),
            "board": None if self.board is None else self.board.to_dict(),
            "data": self.data_summary,
            "models": {n: f.to_dict() for n, f in self.fits.items()},
            "comparison": self.comparison,
            "model_diff": self.model_diff,
            "recommended": self.recommended,
            "warnings": self.warnings,
        }

    def save(self, path, force: bool = False) -> Path:
        """Write ``calibration.json`` atomically (refusing to overwrite unless ``force``)."""
        return atomic_write_json(path, self.to_dict(), force=force)


def load_calibration(path) -> dict[str, Any]:
    """Read a ``calibration.json``; ``models[name]["model"]`` entries become CameraModel objects
    under ``models[name]["camera"]``."""
    d = read_json(path, SCHEMA, "camchar calibration")
    for m in d.get("models", {}).values():
        m["camera"] = model_from_dict(m["model"])
    return d
