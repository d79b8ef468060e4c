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

import re
import time
from dataclasses import dataclass, field, replace
from typing import Callable

import cv2
import numpy as np

from camchar.calib.bundle import CalibData, Fitted, covariance, fit_bundle, fit_poses, refit_subsets, residuals
from camchar.calib.diagnostics import observability_warnings, projection_diff
from camchar.calib.fisheye import fit_fisheye
from camchar.calib.heikkila1997 import calibrate_heikkila1997, closed_form_start, fit_inverse_model
from camchar.calib.inputs import screen_views
from camchar.calib.polyfit import angle_residuals_to_px, fit_polyangle
from camchar.calib.result import CalibrationResult, FitResult
from camchar.calib.names import ALL_MODELS, DEFAULT_MODELS, check_model_name, parse_models
from camchar.calib.validity import CANNOT_REPRESENT, model_validity
from camchar.errors import InputError
from camchar.parallel import WorkerDied, fork_map

__all__ = ["calibrate", "prepare", "fit_model", "follow_up_models", "fit_rounds", "assemble", "selection_lines",
           "Prepared", "FITS", "DEFAULT_MODELS", "ALL_MODELS", "parse_models", "finish_fit", "screening_model",
           "lens_is_wide", "radial_structure_px"]

#: Outlier threshold in robust sigmas (per coordinate; 5 sigma: ~4e-6 false drops per point).
OUTLIER_K = 5.0

#: Screening rounds at most (refit, then every point judged again by the new fit).
SCREEN_ROUNDS = 4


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
    "fisheye": lambda data, start, opts: fit_fisheye(data, start),
    "mrcal-opencv8": _fit_mrcal("opencv8"),
    "mrcal-splined": _fit_mrcal("splined"),
}


def _fitter(name: str):
    if name in FITS:
        return FITS[name]
    return _fit_poly(int(check_model_name(name)[4:]))


def _residuals(fitted: Fitted, data: CalibData | None = None, poses=None):
    data = fitted.data if data is None else data
    poses = fitted.rt_cam_board if poses is None else poses
    r = residuals(fitted.model, poses, data, fitted.kind)
    if fitted.kind == "angle":
        # predicted minus observed, in pixel equivalents; unweighted azimuth difference
        ang_o = fitted.model.angles(data.pixels)
        dang = np.stack([-r[:, 0] / np.cos(ang_o[:, 1] - r[:, 1]), -r[:, 1]], axis=-1)
        return angle_residuals_to_px(fitted.model, data.pixels, dang), r
    return r, None


def _cross_validate(name, fitted: Fitted, opts, folds: int = 5):
    """RMS per point of held-out views over ``folds`` leave-views-out refits (and their count).

    Every model but mrcal's (those fitted by OpenCV too: their parameters are camchar models
    that the bundle adjustment evaluates) is refitted to each training subset by
    :func:`~camchar.calib.bundle.refit_subsets` from the full optimum, which also fits the
    held-out views' poses with the camera fixed (a fold whose fit fails is left out); mrcal's
    by their registry fit, seeded the same way, and the held-out poses by
    :func:`~camchar.calib.bundle.fit_poses`."""
    data = fitted.data
    V = data.n_views
    if V < 6:
        return None, 0
    k = min(folds, V // 2)
    order = np.arange(V)
    tests = [order[f::k] for f in range(k)]
    trains = [np.setdiff1d(order, t) for t in tests]
    if name.startswith("mrcal"):
        refits = []
        for tr, te in zip(trains, tests):
            try:
                start = (fitted.model, fitted.rt_cam_board[tr])
                m = _fitter(name)(data.subset_views(tr), start, dict(opts)).model
                refits.append((m, fit_poses(m, fitted.rt_cam_board[te], data.subset_views(te), fitted.kind)))
            except Exception:  # noqa: BLE001 - a fold that fails is left out of the estimate
                refits.append((None, None))
    else:
        refits = [(f.model, f.held_out_poses) for f in refit_subsets(
            fitted.model, fitted.rt_cam_board, data, fitted.kind, fitted.free, trains, held_out=tests)]
    errs = []
    for test, (m, ps) in zip(tests, refits):
        if m is None:
            continue
        rpx, _ = _residuals(replace(fitted, model=m, rt_cam_board=ps, data=data.subset_views(test)))
        errs.append(np.sum(rpx**2, axis=1))
    if not errs:
        return None, 0
    return float(np.sqrt(np.mean(np.concatenate(errs)))), len(errs)


def finish_fit(name: str, fitted: Fitted, t0: float, opts: dict, outliers=None,
               cross_validate: bool = True) -> FitResult:
    """Covariance, residuals, warnings and cross-validation for one :class:`Fitted`."""
    fit_time = time.perf_counter() - t0
    cov, sigma2, cond = covariance(fitted.model, fitted.rt_cam_board, fitted.data, fitted.kind, fitted.free)
    rpx, rrad = _residuals(fitted)
    sd = np.sqrt(np.abs(np.diag(cov)))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(sd, sd)
    warns = observability_warnings(fitted.model, fitted.rt_cam_board, fitted.data, cov, corr)
    if not np.isfinite(cond) or cond > 1e15:
        warns.append("the normal matrix is singular: some parameters are not determined by these data")
    solver = fitted.extra.get("solver") or {}
    if solver.get("status") == 0:
        warns.append(f"the fit did not converge ({solver.get('message')}, {solver.get('nfev')} steps): its "
                     "parameters are where the solver stopped, and it is not cross-validated")
    # a fit that did not converge is not cross-validated: its folds would not converge either
    cv, nf = _cross_validate(name, fitted, opts) if cross_validate and solver.get("status") != 0 else (None, 0)
    extra = dict(fitted.extra)
    extra["validity"] = model_validity(fitted.model, fitted.data.pixels)
    if not extra["validity"]["valid"]:
        warns.insert(0, f"{CANNOT_REPRESENT}: " + "; ".join(extra["validity"]["reasons"]))
    if fitted.kind == "angle":
        extra["ifov_rad_per_px"] = {"azimuth": float(fitted.model.params[0]),
                                    "inclination": float(fitted.model.params[fitted.model.n_terms + 1])}
    fr = FitResult(name=name, model=fitted.model, rt_cam_board=fitted.rt_cam_board, data=fitted.data,
                     kind=fitted.kind, free=fitted.free, residual_px=rpx, residual_rad=rrad, cov=cov, sigma2=sigma2,
                     outliers=list(outliers or []), warnings=warns, cv_rms_px=cv, cv_folds=nf, fit_time_s=fit_time,
                     files={}, extra=extra)
    _add_uncertainty(fr)
    return fr


def _add_uncertainty(fr: FitResult) -> None:
    """The fit's projection uncertainty (map and centre/corner summary) into ``fr.extra``; mrcal's
    own map, where the fit made one, is kept beside it as ``uncertainty_mrcal``."""
    from camchar.calib.uncertainty import uncertainty_record

    if "uncertainty" in fr.extra:
        fr.extra["uncertainty_mrcal"] = fr.extra.pop("uncertainty")
    try:
        with np.errstate(all="ignore"):
            fr.extra["uncertainty"] = uncertainty_record(fr)
    except (InputError, np.linalg.LinAlgError, ValueError) as e:
        fr.extra["uncertainty"] = {"error": f"{type(e).__name__}: {e}"}


def _summary_row(fr: FitResult) -> dict:
    m = fr.model
    if fr.kind == "angle":
        n = m.n_terms
        fx, fy = 1 / m.params[0], 1 / m.params[n + 1]
        cx, cy = m.origin
    else:
        fx, fy, cx, cy = (float(v) for v in m.params[:4])
    valid = fr.extra.get("validity", {}).get("valid", True)
    return {"model": fr.name, "lens_model": m.name, "n_params": int(fr.free.sum()), "valid": bool(valid),
            "invalid_reason": None if valid else "; ".join(fr.extra["validity"]["reasons"]),
            "rms_per_point_px": fr.rms_per_point_px, "rms_per_coordinate_px": fr.rms_per_coordinate_px,
            "rms_angle_rad": fr.rms_angle_rad, "cv_rms_px": fr.cv_rms_px,
            "fx": float(fx), "fy": float(fy), "cx": float(cx), "cy": float(cy),
            "fov_deg": fr.field_of_view_deg(), "max_diff_px": {}, "max_diff_observed_px": {}}


def _score(fr: FitResult) -> float:
    return fr.cv_rms_px if fr.cv_rms_px is not None else fr.rms_per_point_px


def _valid(fr: FitResult) -> bool:
    return bool(fr.extra.get("validity", {}).get("valid", True))


def _recommend(fits: dict[str, FitResult]) -> dict | None:
    """Among the valid models within 5 % of the best score, the one with fewest parameters."""
    if not fits:
        return None
    ok = {n: f for n, f in fits.items() if _valid(f)}
    pool = ok or fits
    score = {n: _score(f) for n, f in pool.items()}
    best = min(score.values())
    near = [n for n, s in score.items() if s <= 1.05 * best]
    pick = min(near, key=lambda n: (pool[n].free.sum(), score[n]))
    what = "cross-validated" if pool[pick].cv_rms_px is not None else "fitted"
    out = {"model": pick, "reason": f"{pick} has the lowest {what} RMS ({score[pick]:.3f} px per point) "
           f"among models within 5 % of the best, with the fewest parameters ({int(pool[pick].free.sum())})"}
    left = sorted(set(fits) - set(ok))
    if left:
        out["reason"] += f"; not considered ({CANNOT_REPRESENT}): {', '.join(left)}"
        out["disqualified"] = {n: fits[n].extra["validity"]["reasons"] for n in left}
    if not ok:
        out["reason"] = f"no model can represent this lens; {pick} fits best: " + out["reason"]
    return out


#: A lens is wide when its field of view (diagonal, Heikkilä's fit) exceeds this, or the
#: observed rays reach half of it from the axis.
WIDE_FOV_DEG = 100.0

#: Radial structure in Heikkilä's residuals that makes a lens "wide" whatever its field of
#: view: the radial residual explained by an odd polynomial of the radius, RMS in pixels, and
#: as a fraction of the residual's RMS per coordinate.
RADIAL_STRUCTURE_PX = 0.15
RADIAL_STRUCTURE_FRACTION = 0.5


def radial_structure_px(model, pixels: np.ndarray, residuals_px: np.ndarray) -> float:
    """RMS (px) of the part of the radial residuals explained by an odd polynomial of the radius.

    A model that holds the lens leaves residuals without radial structure (noise only); a
    pinhole-distortion model of a fisheye leaves a smooth radial pattern that no pose absorbs.

    Examples
    --------
    >>> import numpy as np
    >>> from camchar.calib import PinholeBrown
    >>> cam = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=319.5, cy=239.5)
    >>> px = np.random.default_rng(0).uniform([0, 0], [640, 480], (400, 2))
    >>> d = px - [319.5, 239.5]
    >>> rho = np.linalg.norm(d, axis=1, keepdims=True) / 400
    >>> round(radial_structure_px(cam, px, d / np.linalg.norm(d, axis=1, keepdims=True) * 2 * rho**3), 1)
    0.6
    >>> radial_structure_px(cam, px, np.random.default_rng(1).normal(0, 0.2, (400, 2))) < 0.05
    True
    """
    c = np.asarray(model.project(np.array([[0.0, 0.0, 1.0]])), float).reshape(2)
    if not np.all(np.isfinite(c)):
        return 0.0
    d = np.asarray(pixels, float) - c
    r = np.linalg.norm(d, axis=1)
    ok = r > 1.0
    if ok.sum() < 10:
        return 0.0
    rho = r[ok] / np.hypot(*model.image_size) * 2
    e = np.sum(np.asarray(residuals_px, float)[ok] * d[ok], axis=1) / r[ok]
    A = np.stack([rho, rho**3, rho**5, rho**7], axis=1)
    coef, *_ = np.linalg.lstsq(A, e, rcond=None)
    return float(np.sqrt(np.mean((A @ coef) ** 2)))


def lens_is_wide(heik: Fitted) -> tuple[bool, str]:
    """Whether Heikkilä's first fit shows a wide-angle lens, and why.

    Wide: a diagonal field of view beyond :data:`WIDE_FOV_DEG` (or none: the pinhole model
    folds over), observed rays more than half of it from the axis, or radial structure in the
    residuals (:func:`radial_structure_px`) that the pinhole-distortion model cannot take up.
    """
    fov = heik.model.field_of_view_deg()["diagonal"]
    rays = heik.model.unproject(heik.data.pixels)
    theta = np.degrees(np.arccos(np.clip(rays[:, 2] / np.linalg.norm(rays, axis=1), -1, 1)))
    reach = float(np.nanmax(theta)) if np.isfinite(theta).any() else float("nan")
    if not np.isfinite(fov):
        return True, "Heikkilä's pinhole model has no field of view over the whole image (it folds over)"
    if fov > WIDE_FOV_DEG:
        return True, f"field of view {fov:.0f} deg diagonal (beyond {WIDE_FOV_DEG:.0f} deg)"
    if np.isfinite(reach) and 2 * reach > WIDE_FOV_DEG:
        return True, f"observed rays reach {reach:.0f} deg from the axis"
    rpx, _ = _residuals(heik)
    s = radial_structure_px(heik.model, heik.data.pixels, rpx)
    rms = float(np.sqrt(np.mean(rpx**2) / 2))
    if s > RADIAL_STRUCTURE_PX and s > RADIAL_STRUCTURE_FRACTION * rms:
        return True, (f"Heikkilä's residuals have radial structure ({s:.2f} px RMS of {rms:.2f} px per coordinate): "
                      "the lens is not the pinhole-distortion kind")
    return False, f"field of view {fov:.0f} deg diagonal, no radial structure in the residuals"


#: Models added to the default set for a wide lens (the polynomial orders continue by
#: :func:`follow_up_models` while cross-validation keeps improving).
WIDE_ADDED = ("fisheye", "poly5", "poly7")

#: The polynomial order chosen: the lowest whose cross-validated RMS is within this factor of
#: the best order's.
POLY_ORDER_TOLERANCE = 1.03


def screening_model(wide: bool) -> str:
    """The model whose residuals decide the outliers: ``fisheye`` for a wide lens, else ``heikkila``.

    Decided by the data (:func:`lens_is_wide`), not by the models requested, so the same
    points are dropped whatever ``--models`` says.

    Examples
    --------
    >>> screening_model(False), screening_model(True)
    ('heikkila', 'fisheye')
    """
    return "fisheye" if wide else "heikkila"


def _screen_fit(name, heik: Fitted, opts) -> Fitted:
    try:
        return _fitter(name)(heik.data, (heik.model, heik.rt_cam_board), opts)
    except (InputError, cv2.error, np.linalg.LinAlgError, ValueError):
        return heik  # the screening model failed: fall back to Heikkilä's residuals


def _circular(data: CalibData) -> bool:
    """Dots (their centres corrected by Heikkilä's step 3)."""
    board = data.meta.get("board")
    return board is not None and board.pattern in ("dots", "acircles")


def _refit(fitted: Fitted, data: CalibData) -> Fitted:
    """``fitted``'s model refitted to ``data`` (fewer points), warm from its optimum."""
    model, poses, info = fit_bundle(fitted.model, fitted.rt_cam_board, data, fitted.kind, fitted.free)
    return replace(fitted, model=model, rt_cam_board=poses, data=data, extra={**fitted.extra, "solver": info})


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
    auto: bool = False
    wide: bool = False
    selection: dict = field(default_factory=dict)
    #: ``{name: (model, poses)}``: a start other than the screening fit (set by :func:`fit_rounds`).
    seeds: dict = field(default_factory=dict)
    #: False when ``heik`` is Heikkilä's fit before the screening (``heik.data`` the screened
    #: points all the same): its refit on those is left to :func:`fit_model`.
    heik_final: bool = True


def prepare(data: CalibData, models=None, rejected: list[dict] | None = None,
            cross_validate: bool = True, n_views_total: int | None = None, opts: dict | None = None,
            auto: bool | None = None) -> Prepared:
    """Screen the views, fit Heikkilä's model and drop the outliers: steps 1-3 of :func:`calibrate`.

    ``models=None`` (or ``auto=True``) lets the data choose the model set: the defaults, and for
    a wide lens (:func:`lens_is_wide`) the fisheye model and polynomial angle models of higher
    order (:data:`WIDE_ADDED`, continued by :func:`follow_up_models`).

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
    auto = models is None if auto is None else auto
    models = list(DEFAULT_MODELS if models is None else models)
    for n in models:
        _fitter(n)
    data, blunders = _drop_impossible(data)
    t0 = time.perf_counter()
    try:
        start = closed_form_start(data)
    except np.linalg.LinAlgError:
        raise InputError("degenerate geometry: the closed-form start failed (are the views all alike?)", src) from None
    opts["closed_form"] = start
    heik = calibrate_heikkila1997(data, start=start, inverse=False)  # step 4 once, on the final fit
    if not np.all(np.isfinite(heik.model.params)):
        raise InputError("degenerate geometry: the fit did not converge", src)
    # Robust screening: points far beyond the residual spread of a screening fit - Heikkilä's,
    # or for a wide lens the fisheye model (a pinhole fit of a fisheye lens would drop the
    # informative edge points as outliers).
    wide, why = lens_is_wide(heik)
    screen = screening_model(wide)
    scr = heik if screen == "heikkila" else _screen_fit(screen, heik, opts)
    full = data
    bad = np.zeros(full.n_points, bool)
    # The outliers are decided afresh on all points after each refit: a gross blunder drags the
    # first fit, so points near it look bad at first and come back once it is gone.
    for _ in range(SCREEN_ROUNDS):
        rpx, _ = _residuals(scr, full)  # views keep their indices: the poses fit all points
        norm = np.linalg.norm(rpx, axis=1)
        sigma = 1.4826 * np.median(np.abs(rpx[~bad]))
        now = ~np.isfinite(norm) | (norm > OUTLIER_K * max(sigma, 1e-6))
        if np.array_equal(now, bad):
            break
        bad = now
        data = full.select(~bad)
        if scr is heik:
            # one step-3 pass per round (dots): warm from the last round's bias-corrected fit,
            # the centres' correction has converged already (fx within 1e-7 of three passes)
            heik = scr = calibrate_heikkila1997(data, start=(start[0], heik.rt_cam_board, start[2]), initial=heik.model,
                                                iterations=1, inverse=False)
        else:
            scr = _refit(scr, data)
    # Heikkilä's fit once more, on the screened points: here for dots (its bias-corrected centres
    # are every model's observations); otherwise by its own model's fit_model, beside the other
    # fits (they start from the screening fit), with the screened points as its data meanwhile
    heik_final = not (scr is not heik and bad.any())
    if not heik_final and _circular(data):
        heik = calibrate_heikkila1997(data, start=(start[0], heik.rt_cam_board, start[2]), initial=heik.model,
                                      inverse=False)
        heik_final = True
    if heik_final:
        heik.extra["inverse_model"] = fit_inverse_model(heik.model)
    else:
        heik = replace(heik, data=data)
    opts["closed_form"] = (start[0], heik.rt_cam_board, start[2])
    outliers = list(blunders) + [
        {"view": full.view_names[full.view[i]], "point": int(full.point[i]), "residual_px": float(norm[i]),
         "reason": f"residual {norm[i]:.2f} px > {OUTLIER_K:g} x robust sigma {sigma:.3f} px "
                   f"(median absolute residual) in the {screen} screening fit"} for i in np.flatnonzero(bad)]
    heik_time = time.perf_counter() - t0
    _, _, cond = covariance(heik.model, heik.rt_cam_board, heik.data, "pixel", heik.free)
    if not np.isfinite(cond) or cond > 1e16:
        raise InputError("degenerate geometry: the views do not determine the camera (all boards in one "
                         "plane or pose?)", src)
    added = [m for m in WIDE_ADDED if m not in models] if (auto and wide) else []
    selection = {"auto": bool(auto), "wide": bool(wide), "why": why, "screening_model": screen, "added": added}
    return Prepared(data, heik, heik_time, screen, scr, outliers, rejected, int(n_total), models + added, opts,
                    cross_validate, bool(auto), bool(wide), selection, heik_final=heik_final)


def follow_up_models(prep: Prepared, outcomes: dict) -> list[str]:
    """Models to fit after the first round: the next polynomial order, for a wide lens of an
    automatic run, while the polynomials lead (the highest order fitted beats every other valid
    model) and the last order's cross-validated RMS beat the one before by more than
    :data:`POLY_ORDER_TOLERANCE` (up to order 9).

    ``outcomes``: ``{name: (FitResult | None, warning)}`` of everything fitted so far."""
    if not (prep.auto and prep.wide):
        return []
    cv = _poly_cv(outcomes)
    if not cv:
        return []
    top = max(cv)
    below = max((o for o in cv if o < top), default=None)
    if top >= 9 or below is None or f"poly{top + 2}" in outcomes:
        return []
    # a higher order only where the polynomials lead: the top order beats every valid model
    others = [_score(got[0]) for n, got in outcomes.items() if isinstance(got, tuple) and got[0] is not None
              and not re.fullmatch(r"poly\d+", n) and _valid(got[0])]
    if others and min(others) <= cv[top]:
        return []
    return [f"poly{top + 2}"] if cv[top] * POLY_ORDER_TOLERANCE < cv[below] else []


def _poly_cv(outcomes: dict) -> dict[int, float]:
    """``{order: score}`` of the polynomial fits of order 3 and above (cross-validated RMS, else fitted)."""
    out = {}
    for name, got in outcomes.items():
        fr = got[0] if isinstance(got, tuple) else None
        if fr is None or not re.fullmatch(r"poly\d+", name) or int(name[4:]) < 3:
            continue
        if not fr.extra.get("validity", {}).get("valid", True):
            continue
        out[int(name[4:])] = fr.cv_rms_px if fr.cv_rms_px is not None else fr.rms_per_point_px
    return out


#: Margin (px) beyond the image border within which an observation is still possible.
IMAGE_MARGIN_PX = 2.0


def _drop_impossible(data: CalibData) -> tuple[CalibData, list[dict]]:
    """Observations that no camera could make (non-finite, or outside the image): gross
    blunders of a detector or a hand-edited file, dropped before anything is fitted to them."""
    w, h = data.image_size
    px = data.pixels
    m = IMAGE_MARGIN_PX
    ok = np.all(np.isfinite(px), axis=1) & (px[:, 0] >= -0.5 - m) & (px[:, 0] <= w - 0.5 + m) & \
        (px[:, 1] >= -0.5 - m) & (px[:, 1] <= h - 0.5 + m)
    if ok.all():
        return data, []
    out = [{"view": data.view_names[data.view[i]], "point": int(data.point[i]), "residual_px": float("nan"),
            "reason": f"observed at ({px[i, 0]:.6g}, {px[i, 1]:.6g}), outside the {w}x{h} image"}
           for i in np.flatnonzero(~ok)]
    return data.select(ok), out


def fit_model(prep: Prepared, name: str) -> tuple[FitResult | None, str | None]:
    """Fit one model of ``prep.models`` and finish it (step 4-5 of :func:`calibrate`):
    ``(FitResult, None)``, or ``(None, warning)`` when the model could not be fitted to these
    data (its solver failed, or its library is missing)."""
    t1 = time.perf_counter()
    heik, scr = prep.heik, prep.scr
    try:
        if name == "heikkila":
            t1 = time.perf_counter() - prep.heik_time_s
            # (refitted here when prepare left it: warm from the fit before the screening)
            fitted = heik if prep.heik_final else calibrate_heikkila1997(heik.data, start=prep.opts["closed_form"],
                                                                         initial=heik.model)
        elif name == prep.screen and scr is not heik:
            fitted = scr  # the screening fit is this model's fit on the screened data
        else:
            # seeded by the screening fit: Heikkilä's, or for a wide lens the fisheye model's,
            # whose rays are much closer to any other wide model's optimum
            fitted = _fitter(name)(heik.data, prep.seeds.get(name, (scr.model, scr.rt_cam_board)), prep.opts)
        return finish_fit(name, fitted, t1, prep.opts, prep.outliers, prep.cross_validate), None
    except (InputError, ImportError) as e:
        return None, f"{name}: not fitted: {getattr(e, 'message', None) or e}"
    except (cv2.error, np.linalg.LinAlgError, ValueError, FloatingPointError) as e:
        # a solver that fails on these data (OpenCV's, or a singular system): the model
        # is left out and the others go on
        return None, f"{name}: not fitted: {type(e).__name__}: {str(e).strip()[:300]}"


def _selection(prep: Prepared, outcomes: dict) -> dict:
    """What the data chose: wide or not and why, the models added, the polynomial order."""
    sel = dict(prep.selection)
    sel["added"] = [*sel.get("added", []), *(n for n in outcomes if n not in prep.models)]
    cv = _poly_cv(outcomes)
    if cv and sel.get("wide"):
        best = min(cv.values())
        chosen = min(o for o, v in cv.items() if v <= POLY_ORDER_TOLERANCE * best)
        sel["poly_order"] = {"chosen": chosen, "score_px": {str(o): cv[o] for o in sorted(cv)},
                             "rule": f"the lowest order within {100 * (POLY_ORDER_TOLERANCE - 1):.0f} % of the best "
                                     "cross-validated RMS"}
    return sel


def selection_lines(selection: dict) -> list[str]:
    """Human lines saying which models the data added and why (for summaries).

    Examples
    --------
    >>> selection_lines({"auto": True, "wide": True, "why": "field of view 150 deg diagonal",
    ...                  "screening_model": "fisheye", "added": ["fisheye", "poly5"],
    ...                  "poly_order": {"chosen": 5, "rule": "the lowest order within 3 %"}})
    ['wide lens (field of view 150 deg diagonal): added fisheye, poly5; outliers screened with fisheye',
     'polynomial order 5 chosen: the lowest order within 3 %']
    """
    if not selection:
        return []
    lines = []
    if selection.get("wide"):
        added = selection.get("added") or []
        what = f"added {', '.join(added)}" if added else "no models added (--models given)"
        lines.append(f"wide lens ({selection['why']}): {what}; outliers screened with {selection['screening_model']}")
    if selection.get("poly_order"):
        po = selection["poly_order"]
        lines.append(f"polynomial order {po['chosen']} chosen: {po['rule']}")
    return lines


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
        "model_selection": _selection(prep, fitted),
    })
    for name in [*prep.models, *(n for n in fitted if n not in prep.models)]:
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


def calibrate(data: CalibData, models=None, rejected: list[dict] | None = None,
              cross_validate: bool = True, n_views_total: int | None = None, opts: dict | None = None,
              workers: int = 1, auto: bool | None = None) -> CalibrationResult:
    """Fit every model in ``models`` to ``data`` and compare them.

    Parameters
    ----------
    data : CalibData
        Observations (``data.meta["board"]`` holds the board when known).
    models : sequence of str, optional
        Names from :data:`FITS` or ``polyN``; ``None``: chosen from the data (see :func:`prepare`).
    rejected : list of dict, optional
        Views left out before this call (``{image, reason}``), carried into the summary.
    cross_validate : bool
        Leave-views-out cross-validation of every model.
    n_views_total : int, optional
        Views offered in all (default: the views of ``data`` plus ``rejected``).
    workers : int
        Processes for the fits after Heikkilä's (forked where that is safe, see
        :func:`camchar.parallel.fork_map`; 1: in this process).
    auto : bool, optional
        Add models the data call for to ``models`` (default: only when ``models`` is None).

    Returns
    -------
    CalibrationResult

    Raises
    ------
    InputError
        Fewer than three usable views, or geometry from which nothing can be determined.
    """
    prep = prepare(data, models, rejected, cross_validate, n_views_total, opts, auto)
    return assemble(prep, fit_rounds(prep, lambda names: fork_map(lambda n: fit_model(prep, n), names, workers)))


def fit_rounds(prep: Prepared, fit_many: Callable[[list[str]], list]) -> dict:
    """``{name: outcome}`` of ``prep.models`` and then of :func:`follow_up_models`, round by round.

    ``fit_many(names)`` returns each name's outcome in order: a tuple whose first item is the
    :class:`FitResult` or None (:func:`fit_model`'s, perhaps with more items after it), or a
    :class:`~camchar.parallel.WorkerDied`."""
    outcomes: dict = {}
    todo = list(prep.models)
    while todo:
        outcomes.update(zip(todo, fit_many(todo)))
        todo = follow_up_models(prep, outcomes)
        for name in todo:  # the next order starts from the one below it (its rays and poses)
            got = outcomes.get(f"poly{int(name[4:]) - 2}")
            if isinstance(got, tuple) and got[0] is not None:
                prep.seeds[name] = (got[0].model, got[0].rt_cam_board)
    return outcomes


#: Grid step (px) of the projection differences between models.
DIFF_STEP_PX = 16

#: Up to this many models every pair is compared; beyond, each model with the recommended one.
ALL_PAIRS_UP_TO = 5


def _pairs(names: list[str], recommended: str | None) -> list[tuple[str, str]]:
    """The model pairs whose projections :func:`_compare` differences."""
    if len(names) <= ALL_PAIRS_UP_TO or recommended not in names:
        return [(a, b) for i, a in enumerate(names) for b in names[i + 1:]]
    return [(recommended, b) for b in names if b != recommended]


def _compare(res: CalibrationResult) -> None:
    rows = {n: _summary_row(f) for n, f in res.fits.items()}
    names = list(res.fits)
    res.recommended = _recommend(res.fits)
    # each model's grid rays, unprojected once for all its pairs (FitResult.precompute)
    rays = {(id(f.model), DIFF_STEP_PX): (f.model, f.grid_rays(DIFF_STEP_PX)) for f in res.fits.values()}
    for a, b in _pairs(names, (res.recommended or {}).get("model")):
        d = projection_diff(res.fits[a].model, res.fits[b].model, step_px=DIFF_STEP_PX,
                            observed=res.fits[a].data.pixels, rays=rays)
        res.model_diff.append({"a": a, "b": b, **d})
        for x, y in ((a, b), (b, a)):
            rows[x]["max_diff_px"][y] = d["max_px"]
            rows[x]["max_diff_observed_px"][y] = d["max_observed_px"]
    res.comparison = list(rows.values())
    _poly_systematic(res)


#: A polynomial model whose estimated systematic error exceeds this gets a warning (camchar's accuracy
#: target for polynomial models).
POLY_SYSTEMATIC_WARN_PX = 0.3


def _poly_systematic(res: CalibrationResult) -> None:
    """Estimate each polynomial fit's systematic error against the best model (the recommended
    one: valid, and the fewest parameters among the lowest cross-validated RMS).

    Two figures: the RMS per point beyond the reference's (``sqrt(rms^2 - rms_ref^2)``: the
    reference's residual stands for the noise floor) and the RMS projection difference of the
    rays from the reference's over the observed cells (mrcal-style, a rotation fitted; at close
    range it also holds what the board poses absorbed, so it can exceed the first figure). Above
    :data:`POLY_SYSTEMATIC_WARN_PX` a warning suggests a higher order. Nothing is said of a
    polynomial that is itself the reference, or that cannot represent the lens (it says so).
    """
    ref = (res.recommended or {}).get("model")
    if ref not in res.fits or not _valid(res.fits[ref]):
        return
    r0 = res.fits[ref].rms_per_point_px
    diffs = {(d["a"], d["b"]): d for d in res.model_diff}
    for name, fr in res.fits.items():
        if fr.kind != "angle" or name == ref or not _valid(fr):
            continue
        excess = float(np.sqrt(max(fr.rms_per_point_px**2 - r0**2, 0.0)))
        d = diffs.get((name, ref)) or diffs.get((ref, name)) or {}
        dr = d.get("rms_observed_px")
        dr = None if dr is None or not np.isfinite(dr) else float(dr)
        fr.extra["systematic_px"] = {"reference": ref, "excess_rms_per_point_px": excess,
                                     "rms_diff_observed_px": dr, "warn_above_px": POLY_SYSTEMATIC_WARN_PX}
        worst = max(excess, dr or 0.0)
        # The residual excess is the honest figure; the projection difference alone also moves
        # where the views leave the model free, so it does not raise a warning by itself.
        if excess > POLY_SYSTEMATIC_WARN_PX / 2 and worst > POLY_SYSTEMATIC_WARN_PX:
            order = fr.model.order
            advice = f"fit --order {order + 2} (or higher)" if order < 9 else "no polynomial order up to 9 holds it"
            fr.warnings.append(
                f"systematic error of the order-{order} polynomial about {worst:.2f} px (RMS per point "
                f"{excess:.2f} px beyond {ref}'s residual; {dr if dr is not None else float('nan'):.2f} px RMS "
                f"from {ref}, the recommended model, over the observed image): this order does not hold the "
                f"lens's field; {advice}")
