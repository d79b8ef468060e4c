"""One calibration run: every requested model fitted to the same observations, and compared.

SYNOPSIS
--------
>>> import numpy as np
>>> from camchar.calib import PinholeBrown
>>> from camchar.calib.bundle import synthetic_data
>>> from camchar.targets import Board
>>> cam = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=321.0, cy=238.0, k1=-0.2, k2=0.05)
>>> rng = np.random.default_rng(1)
>>> poses = np.array([[*rng.normal(0, 0.35, 3), -0.1, -0.07, rng.uniform(0.35, 0.6)] for _ in range(10)])
>>> data = synthetic_data(cam, Board("chessboard", 9, 6, 0.026), poses, noise_px=0.2)
>>> res = calibrate(data, ["heikkila", "poly3", "opencv5"])
>>> sorted(res.fits), res.recommended["model"] in res.fits
(['heikkila', 'opencv5', 'poly3'], True)
>>> abs(res.fits["heikkila"].rms_per_coordinate_px - 0.2) < 0.02
True

The pipeline: (1) screen views (too few, collinear or duplicate points); (2) closed-form start
(Zhang or DLT); (3) Heikkilä's fit with robust outlier rejection (points beyond ``k`` robust
sigmas, sigma from the median absolute residual), whose surviving points every other model
uses so all compare on the same data; (4) each requested model from its registry entry in
:data:`FITS`, seeded from Heikkilä; (5) per fit: covariance, residuals, observability warnings,
field of view, leave-views-out cross-validation, then ``on_fit`` (the CLI writes the model's
files there); steps 4 and 5 run in forked worker processes, one model each, with
``workers > 1``; (6) the comparison table and the pairwise projection differences.

References
----------
- Heikkilä, J. and Silvén, O. (1997). A four-step camera calibration procedure with implicit
  image correction. CVPR 1997.
- Hobbs, S. E. (2003). Cranfield College of Aeronautics Report 208.
- Kogan, D. mrcal documentation (projection uncertainty, differencing, cross-validation).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import cv2
import numpy as np

from camchar.calib.bundle import CalibData, covariance, evaluate, fit_poses, refit_subsets
from camchar.calib.diagnostics import observability_warnings, projection_diff
from camchar.calib.heikkila1997 import Fitted, calibrate_heikkila1997, closed_form_start
from camchar.calib.inputs import screen_views
from camchar.calib.polyfit import angle_residuals_to_px, fit_polyangle
from camchar.calib.result import CalibrationResult, FitResult
from camchar.calib.names import ALL_MODELS, DEFAULT_MODELS, WIDE_MODELS, check_model_name, parse_models
from camchar.errors import InputError
from camchar.parallel import WorkerDied, fork_map

__all__ = ["calibrate", "prepare", "fit_model", "assemble", "Prepared", "FITS", "DEFAULT_MODELS", "ALL_MODELS", "WIDE_MODELS", "parse_models", "finish_fit",
           "screening_model"]

#: Outlier threshold in robust sigmas (per coordinate; 5 sigma: ~4e-6 false drops per point).
OUTLIER_K = 5.0


def _fit_heikkila(data, start, opts):
    return calibrate_heikkila1997(data, start=opts.get("closed_form"))


def _fit_poly(order):
    def fit(data, start, opts):
        return fit_polyangle(data, order, start)
    return fit


def _fit_cv(method):
    def fit(data, start, opts):
        from camchar.calib.opencv_fits import fit_opencv
        return fit_opencv(data, method, start)
    return fit


def _fit_mrcal(kind):
    def fit(data, start, opts):
        from camchar.calib.mrcal_fit import fit_mrcal
        return fit_mrcal(data, kind, start, **opts.get("mrcal", {}))
    return fit


#: Registry: model name -> fit(data, start=(model, poses), opts) -> Fitted. ``polyN`` is built on demand.
FITS: dict[str, Callable] = {
    "heikkila": _fit_heikkila,
    "poly1": _fit_poly(1),
    "poly3": _fit_poly(3),
    "opencv5": _fit_cv("opencv5"),
    "opencv8": _fit_cv("opencv8"),
    "fisheye": _fit_cv("fisheye"),
    "mrcal-opencv8": _fit_mrcal("opencv8"),
    "mrcal-splined": _fit_mrcal("splined"),
}


def _fitter(name: str):
    if name in FITS:
        return FITS[name]
    return _fit_poly(int(check_model_name(name)[4:]))


def _residuals(fitted: Fitted, data: CalibData | None = None, poses=None):
    data = fitted.data if data is None else data
    poses = fitted.poses if poses is None else poses
    _, _, r = evaluate(fitted.model, poses, data, fitted.kind, fitted.free)
    if fitted.kind == "angle":
        # predicted minus observed, in pixel equivalents; unweighted azimuth difference
        ang_o = fitted.model.angles(data.pixels)
        dang = np.stack([-r[:, 0] / np.cos(ang_o[:, 1] - r[:, 1]), -r[:, 1]], axis=-1)
        return angle_residuals_to_px(fitted.model, data.pixels, dang), r
    return r, None


def _robust_outliers(res_px: np.ndarray, k: float = OUTLIER_K):
    sigma = 1.4826 * np.median(np.abs(res_px))
    norm = np.linalg.norm(res_px, axis=1)
    return norm > k * max(sigma, 1e-6), sigma, norm


def _cross_validate(name, fitted: Fitted, opts, folds: int = 5):
    """RMS per point of held-out views over ``folds`` leave-views-out refits (and their count).

    Every model but mrcal's (those fitted by OpenCV too: their parameters are camchar models
    that the bundle adjustment evaluates) is refitted to each training subset by
    :func:`~camchar.calib.bundle.refit_subsets` from the full optimum (a fold whose fit fails
    is left out); mrcal's by their registry fit, seeded the same way. The held-out views' poses are then fitted with the
    camera fixed."""
    data = fitted.data
    V = data.n_views
    if V < 6:
        return None, 0
    k = min(folds, V // 2)
    order = np.arange(V)
    tests = [order[f::k] for f in range(k)]
    trains = [np.setdiff1d(order, t) for t in tests]
    if name.startswith("mrcal"):
        models = []
        for tr in trains:
            try:
                models.append(_fitter(name)(data.subset_views(tr), (fitted.model, fitted.poses[tr]), dict(opts)).model)
            except Exception:  # noqa: BLE001 - a fold that fails is left out of the estimate
                models.append(None)
    else:
        models = [m for m, _ in refit_subsets(fitted.model, fitted.poses, data, fitted.kind, fitted.free, trains)]
    errs = []
    for test, m in zip(tests, models):
        if m is None:
            continue
        dte = data.subset_views(test)
        ps = fit_poses(m, fitted.poses[test], dte, fitted.kind)
        rpx, _ = _residuals(Fitted(m, ps, dte, fitted.kind, fitted.free))
        errs.append(np.sum(rpx**2, axis=1))
    if not errs:
        return None, 0
    return float(np.sqrt(np.mean(np.concatenate(errs)))), len(errs)


def finish_fit(name: str, fitted: Fitted, t0: float, opts: dict, outliers=None, cross_validate: bool = True) -> FitResult:
    """Covariance, residuals, warnings and cross-validation for one :class:`Fitted`."""
    fit_time = time.perf_counter() - t0
    cov, sigma2, cond = covariance(fitted.model, fitted.poses, fitted.data, fitted.kind, fitted.free)
    rpx, rrad = _residuals(fitted)
    sd = np.sqrt(np.abs(np.diag(cov)))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(sd, sd)
    warns = observability_warnings(fitted.model, fitted.poses, fitted.data, cov, corr)
    if not np.isfinite(cond) or cond > 1e15:
        warns.append("the normal matrix is singular: some parameters are not determined by these data")
    cv, nf = _cross_validate(name, fitted, opts) if cross_validate else (None, 0)
    extra = dict(fitted.extra)
    if fitted.kind == "angle":
        extra["ifov_rad_per_px"] = {"azimuth": float(fitted.model.params[0]),
                                    "inclination": float(fitted.model.params[fitted.model.n_terms + 1])}
    return FitResult(name, fitted.model, fitted.poses, fitted.data, fitted.kind, fitted.free, rpx, rrad, cov,
                     sigma2, list(outliers or []), warns, cv, nf, fit_time, {}, extra)


def _summary_row(fr: FitResult) -> dict:
    m = fr.model
    if fr.kind == "angle":
        n = m.n_terms
        fx, fy = 1 / m.params[0], 1 / m.params[n + 1]
        cx, cy = m.origin
    else:
        fx, fy, cx, cy = (float(v) for v in m.params[:4])
    return {"model": fr.name, "lens_model": m.name, "n_params": int(fr.free.sum()),
            "rms_per_point_px": fr.rms_per_point_px, "rms_per_coordinate_px": fr.rms_per_coordinate_px,
            "rms_angle_rad": fr.rms_angle_rad, "cv_rms_px": fr.cv_rms_px,
            "fx": float(fx), "fy": float(fy), "cx": float(cx), "cy": float(cy),
            "fov_deg": m.field_of_view_deg(), "max_diff_px": {}, "max_diff_observed_px": {}}


def _recommend(fits: dict[str, FitResult]) -> dict | None:
    if not fits:
        return None
    score = {n: (f.cv_rms_px if f.cv_rms_px is not None else f.rms_per_point_px) for n, f in fits.items()}
    best = min(score.values())
    # Among models within 5 % of the best, the one with fewest parameters.
    near = [n for n, s in score.items() if s <= 1.05 * best]
    pick = min(near, key=lambda n: (fits[n].free.sum(), score[n]))
    what = "cross-validated" if fits[pick].cv_rms_px is not None else "fitted"
    return {"model": pick, "reason": f"{pick} has the lowest {what} RMS ({score[pick]:.3f} px per point) "
            f"among models within 5 % of the best, with the fewest parameters ({int(fits[pick].free.sum())})"}


def screening_model(models) -> str:
    """The model whose residuals decide the outliers: ``fisheye`` for wide-angle requests, else ``heikkila``.

    Examples
    --------
    >>> screening_model(["heikkila", "poly3"]), screening_model(["heikkila", "mrcal-splined"])
    ('heikkila', 'fisheye')
    """
    return "fisheye" if any(m in WIDE_MODELS for m in models) else "heikkila"


def _screen_fit(name, heik: Fitted, opts, previous: Fitted | None = None) -> Fitted:
    start = (heik.model, heik.poses) if previous is None else (previous.model, heik.poses)
    try:
        return _fitter(name)(heik.data, start, opts)
    except InputError:
        return heik  # the screening model failed: fall back to Heikkilä's residuals


@dataclass
class Prepared:
    """What every model's fit starts from: the screened observations, Heikkilä's fit (the
    start of every other model), the outliers dropped and the model set to fit.

    Built by :func:`prepare`; each model is then fitted by :func:`fit_model` (independently:
    in any order, in any process) and the results are put together by :func:`assemble`."""

    data: CalibData
    heik: Fitted
    heik_time_s: float
    screen: str
    scr: Fitted
    outliers: list[dict]
    rejected: list[dict]
    n_views_total: int
    models: list[str]
    opts: dict
    cross_validate: bool = True
    notes: list[str] = field(default_factory=list)


def prepare(data: CalibData, models=DEFAULT_MODELS, rejected: list[dict] | None = None,
            cross_validate: bool = True, n_views_total: int | None = None, opts: dict | None = None) -> Prepared:
    """Screen the views, fit Heikkilä's model and drop the outliers: steps 1-3 of :func:`calibrate`.

    Raises
    ------
    InputError
        Fewer than three usable views, or geometry from which nothing can be determined.
    """
    opts = dict(opts or {})
    rejected = list(rejected or [])
    n_total = n_views_total if n_views_total is not None else data.n_views + len(rejected)
    data, dropped = screen_views(data)
    rejected += dropped
    src = data.meta.get("source")
    if data.n_views < 3:
        why = "; ".join(f"{r['image']}: {r['reason']}" for r in rejected[:5])
        raise InputError(f"only {data.n_views} usable view(s); calibration needs at least 3"
                         + (f" (left out: {why})" if why else ""), src)
    models = list(models)
    for n in models:
        _fitter(n)
    t0 = time.perf_counter()
    try:
        start = closed_form_start(data)
    except np.linalg.LinAlgError:
        raise InputError("degenerate geometry: the closed-form start failed (are the views all alike?)", src) from None
    opts["closed_form"] = start
    heik = calibrate_heikkila1997(data, start=start)
    if not np.all(np.isfinite(heik.model.params)):
        raise InputError("degenerate geometry: the fit did not converge", src)
    # Robust screening: points far beyond the residual spread of a screening fit - Heikkilä's,
    # or for a wide-angle request OpenCV's fisheye model (a pinhole fit of a fisheye lens would
    # drop the informative edge points as outliers).
    screen = screening_model(models)
    scr = heik if screen == "heikkila" else _screen_fit(screen, heik, opts)
    outliers = []
    for _ in range(2):
        rpx, _ = _residuals(scr)
        bad, sigma, norm = _robust_outliers(rpx)
        if not bad.any():
            break
        d = scr.data
        for i in np.flatnonzero(bad):
            outliers.append({"view": d.view_names[d.view[i]], "point": int(d.point[i]),
                             "residual_px": float(norm[i]),
                             "reason": f"residual {norm[i]:.2f} px > {OUTLIER_K:g} x robust sigma {sigma:.3f} px "
                                       f"(median absolute residual) in the {screen} screening fit"})
        keep = ~bad
        data = data.select(keep)
        start = (start[0], heik.poses, start[2])
        opts["closed_form"] = start
        heik = calibrate_heikkila1997(data, start=start, initial=heik.model)
        scr = heik if screen == "heikkila" else _screen_fit(screen, heik, opts, scr)
    heik_time = time.perf_counter() - t0
    _, _, cond = covariance(heik.model, heik.poses, heik.data, "pixel", heik.free)
    if not np.isfinite(cond) or cond > 1e16:
        raise InputError("degenerate geometry: the views do not determine the camera (all boards in one "
                         "plane or pose?)", src)
    return Prepared(data, heik, heik_time, screen, scr, outliers, rejected, int(n_total), models, opts,
                    cross_validate)


def fit_model(prep: Prepared, name: str) -> tuple[FitResult | None, str | None]:
    """Fit one model of ``prep.models`` and finish it (step 4-5 of :func:`calibrate`):
    ``(FitResult, None)``, or ``(None, warning)`` when the model could not be fitted to these
    data (its solver failed, or its library is missing)."""
    t1 = time.perf_counter()
    heik, scr = prep.heik, prep.scr
    try:
        if name == "heikkila":
            fitted, t1 = heik, time.perf_counter() - prep.heik_time_s
        elif name == prep.screen and scr is not heik:
            fitted = scr  # the screening fit is this model's fit on the screened data
        else:
            fitted = _fitter(name)(heik.data, (heik.model, heik.poses), prep.opts)
        return finish_fit(name, fitted, t1, prep.opts, prep.outliers, prep.cross_validate), None
    except (InputError, ImportError) as e:
        return None, f"{name}: not fitted: {getattr(e, 'message', None) or e}"
    except (cv2.error, np.linalg.LinAlgError, ValueError, FloatingPointError) as e:
        # a solver that fails on these data (OpenCV's, or a singular system): the model
        # is left out and the others go on
        return None, f"{name}: not fitted: {type(e).__name__}: {str(e).strip()[:300]}"


#: What :func:`assemble` says of a model whose worker process died.
WORKER_DIED = ("not fitted: its worker process died (a crash in a native library, or out of memory), "
               "also when tried again alone")


def assemble(prep: Prepared, fitted: dict) -> CalibrationResult:
    """The run's :class:`CalibrationResult` from each model's :func:`fit_model` outcome
    (``{name: (FitResult | None, warning | None)}``, or a :class:`~camchar.parallel.WorkerDied`):
    the comparison table, the projection differences and the recommendation (step 6)."""
    data = prep.heik.data
    res = CalibrationResult(data.image_size, data.meta.get("board"), {
        "source": data.meta.get("source") or "", "n_views_total": prep.n_views_total,
        "n_views_used": int(data.n_views), "n_points_used": int(data.n_points), "rejected": prep.rejected,
        "n_outliers": len(prep.outliers), "screening_model": prep.screen,
    })
    for name in prep.models:
        got = fitted.get(name)
        fr, warning = (None, f"{name}: {WORKER_DIED}") if isinstance(got, WorkerDied) or got is None else got
        if fr is None:
            res.warnings.append(warning)
        else:
            res.fits[name] = fr
    if prep.outliers:
        res.warnings.append(f"{len(prep.outliers)} point(s) dropped as outliers (see each model's 'outliers')")
    if prep.rejected:
        res.warnings.append(f"{len(prep.rejected)} view(s) left out (see data.rejected)")
    _compare(res)
    return res


def calibrate(data: CalibData, models=DEFAULT_MODELS, rejected: list[dict] | None = None,
              cross_validate: bool = True, n_views_total: int | None = None, opts: dict | None = None,
              workers: int = 1) -> CalibrationResult:
    """Fit every model in ``models`` to ``data`` and compare them.

    Parameters
    ----------
    data : CalibData
        Observations (``data.meta["board"]`` holds the board when known).
    models : sequence of str
        Names from :data:`FITS` or ``polyN``.
    rejected : list of dict, optional
        Views left out before this call (``{image, reason}``), carried into the summary.
    cross_validate : bool
        Leave-views-out cross-validation of every model.
    n_views_total : int, optional
        Views offered in all (default: the views of ``data`` plus ``rejected``).
    workers : int
        Processes for the fits after Heikkilä's (forked where that is safe, see
        :func:`camchar.parallel.fork_map`; 1: in this process).

    Returns
    -------
    CalibrationResult

    Raises
    ------
    InputError
        Fewer than three usable views, or geometry from which nothing can be determined.
    """
    prep = prepare(data, models, rejected, cross_validate, n_views_total, opts)
    outcomes = fork_map(lambda name: fit_model(prep, name), prep.models, workers)
    return assemble(prep, dict(zip(prep.models, outcomes)))


def _compare(res: CalibrationResult) -> None:
    rows = {n: _summary_row(f) for n, f in res.fits.items()}
    names = list(res.fits)
    rays: dict = {}  # each model's grid rays, unprojected once for all its pairs
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            d = projection_diff(res.fits[a].model, res.fits[b].model, observed=res.fits[a].data.pixels, rays=rays)
            res.model_diff.append({"a": a, "b": b, **d})
            for x, y in ((a, b), (b, a)):
                rows[x]["max_diff_px"][y] = d["max_px"]
                rows[x]["max_diff_observed_px"][y] = d["max_observed_px"]
    res.comparison = list(rows.values())
    _poly_systematic(res)
    res.recommended = _recommend(res.fits)


#: A polynomial model whose estimated systematic error exceeds this gets a warning (issue 3's 0.3 px).
POLY_SYSTEMATIC_WARN_PX = 0.3


def _poly_systematic(res: CalibrationResult) -> None:
    """Estimate each polynomial fit's systematic error against a pixel-residual reference model
    (Heikkilä's when fitted, else the pixel model with the lowest RMS).

    Two figures: the RMS per point beyond the reference's (``sqrt(rms^2 - rms_ref^2)``: the
    reference's residual stands for the noise floor) and the RMS projection difference of the
    rays from the reference's over the observed cells (mrcal-style, a rotation fitted; at close
    range it also holds what the board poses absorbed, so it can exceed the first figure). Above
    :data:`POLY_SYSTEMATIC_WARN_PX` a warning suggests a higher order.
    """
    pix = {n: f for n, f in res.fits.items() if f.kind == "pixel"}
    if not pix:
        return
    ref = "heikkila" if "heikkila" in pix else min(pix, key=lambda n: pix[n].rms_per_point_px)
    r0 = pix[ref].rms_per_point_px
    diffs = {(d["a"], d["b"]): d for d in res.model_diff}
    for name, fr in res.fits.items():
        if fr.kind != "angle":
            continue
        excess = float(np.sqrt(max(fr.rms_per_point_px**2 - r0**2, 0.0)))
        d = diffs.get((name, ref)) or diffs.get((ref, name)) or {}
        dr = d.get("rms_observed_px")
        dr = None if dr is None or not np.isfinite(dr) else float(dr)
        fr.extra["systematic_px"] = {"reference": ref, "excess_rms_per_point_px": excess,
                                     "rms_diff_observed_px": dr, "warn_above_px": POLY_SYSTEMATIC_WARN_PX}
        worst = max(excess, dr or 0.0)
        if worst > POLY_SYSTEMATIC_WARN_PX:
            order = fr.model.order
            fr.warnings.append(
                f"systematic error of the order-{order} polynomial about {worst:.2f} px (RMS per point "
                f"{excess:.2f} px beyond {ref}'s residual; {dr if dr is not None else float('nan'):.2f} px RMS "
                f"from {ref} over the observed image): this order does not hold the lens's field; "
                f"fit --order {order + 2} (or higher)")
