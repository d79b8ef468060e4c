"""Fit an OpenCV-family lens model to the rays of any central camera model.

The reverse of the imagecal export (:func:`camchar.calib.formats.imagecal.fit_polyangle`,
which fits Hobbs' angle polynomial to a model's rays): here the rays of a *source* model (an
imagecal angle polynomial, a fisheye lens, a mrcal model, ...) are sampled on a pixel grid
over the whole image and a *target* model that OpenCV, ROS or mrcal can read is fitted to them
by least squares on the reprojection error in pixels::

    min over p   sum_i || target(p).project(ray_i) - pixel_i ||^2

(Levenberg-Marquardt with the target's analytic Jacobian). The start is the source's
principal point (the pixel that sees along the optical axis) and its local scale there (px per
radian), with no distortion. The approximation error is then measured on a grid twice as fine
(mostly pixels the fit did not see): ``max_px`` / ``rms_px`` (reprojection of the source's rays
through the fitted model) and ``max_mrad`` / ``rms_mrad`` (angle between the two models' rays at
the same pixel).

Targets (:data:`TARGETS`): ``pinhole-brown`` (OpenCV's 5 coefficients, plumb_bob),
``opencv-rational`` (8 coefficients, mrcal's LENSMODEL_OPENCV8) and ``opencv-fisheye``
(Kannala-Brandt). A pinhole target cannot image rays at or beyond 90 degrees, so it is refused
for a source whose field reaches :data:`PINHOLE_MAX_THETA_DEG` from the axis. ``"auto"`` fits
each candidate a file format can hold (:data:`FORMAT_CANDIDATES`) and keeps the first, in that
order, whose largest error is within 10 % (or 0.05 px) of the best one's (and which inverts at
every pixel), so the simplest model that does as well is written.

An angle polynomial need not be a radially symmetric lens: the first-order ("angle per pixel")
model puts azimuth and inclination proportional to the column and row offsets, so a row is a
cone of constant inclination, whose rays lie, at the image corner of the study's Eyecam file,
about 8 degrees of azimuth away from where any radial lens would put them. No OpenCV model holds
that: the least-squares fit over the whole image ends some 45 px off at the corners, and
trades the focal lengths for it (fx 477 px instead of 1 / 2.2e-3 = 454.5). ``hold_axis=True``
keeps the focal lengths and the principal point at the source's axis values instead.

SYNOPSIS
--------
>>> from camchar.calib import PolyAngle
>>> study = PolyAngle.first_order((768, 576), ifov_x_rad=2.2e-3, ifov_y_rad=2.3e-3)
>>> cam, err = fit_central_model(study, "pinhole-brown", step_px=16.0)
>>> round(cam.param("fx")), round(cam.param("fy")), round(err["max_px"]), round(err["rms_px"])
(477, 415, 45, 13)
>>> cam, err = fit_central_model(study, "pinhole-brown", step_px=16.0, hold_axis=True)
>>> round(cam.param("fx"), 1), round(cam.param("fy"), 1), cam.param("cx"), cam.param("cy")
(454.5, 434.8, 383.5, 287.5)

References
----------
- Hobbs, S. E. (2003). Target position and trajectory measurements by videogrammetry.
  Cranfield College of Aeronautics Report 208 (the imagecal angle polynomial).
- OpenCV, "Camera Calibration and 3D Reconstruction" (calib3d) and the ``cv::fisheye``
  module: the target models.
- Kannala, J. and Brandt, S. S. (2006). A generic camera model and calibration method for
  conventional, wide-angle, and fish-eye lenses. IEEE TPAMI 28(8), 1335-1340.
- Moré, J. J. (1978). The Levenberg-Marquardt algorithm: implementation and theory.
  Numerical Analysis, Lecture Notes in Mathematics 630, 105-116.
"""

from __future__ import annotations

import numpy as np

from camchar.calib.fisheye import OpenCVFisheye
from camchar.calib.model import CameraModel
from camchar.calib.pinhole import OpenCVRational, PinholeBrown
from camchar.errors import InputError

__all__ = [
    "TARGETS", "TARGET_ALIASES", "FORMAT_CANDIDATES", "PINHOLE_MAX_THETA_DEG", "sample_rays", "field_half_angle_deg",
    "fit_to_rays", "ray_fit_error", "AXIS_PARAMS", "fit_central_model", "fit_for_format", "approximation_comment",
]

#: Target lens models: camchar model name -> class (constructor ``(size, fx, fy, cx, cy)``).
TARGETS: dict[str, type[CameraModel]] = {
    "pinhole-brown": PinholeBrown,
    "opencv-rational": OpenCVRational,
    "opencv-fisheye": OpenCVFisheye,
}

#: Short names accepted for the targets (``--lens brown``).
TARGET_ALIASES = {"brown": "pinhole-brown", "rational": "opencv-rational", "fisheye": "opencv-fisheye"}

#: Candidate targets per file format, simplest first (what ``"auto"`` tries).
FORMAT_CANDIDATES: dict[str, tuple[str, ...]] = {
    "opencv": ("pinhole-brown", "opencv-fisheye", "opencv-rational"),
    "ros": ("pinhole-brown", "opencv-fisheye", "opencv-rational"),
    "mrcal": ("pinhole-brown", "opencv-rational"),  # LENSMODEL_OPENCV5 / OPENCV8; mrcal has no KB model
}

#: A pinhole target is refused when the source's field reaches this angle from the axis (the
#: normalised radius tan(theta) is then over 11 and grows without bound towards 90 degrees).
PINHOLE_MAX_THETA_DEG = 85.0

_PINHOLE = ("pinhole-brown", "opencv-rational")


def sample_rays(model: CameraModel, step_px: float = 8.0) -> tuple[np.ndarray, np.ndarray]:
    """Pixels of a grid every ``step_px`` over the whole image and the model's unit rays there.

    The grid includes the last row and column (so the image corners are sampled); pixels the
    model does not image (NaN rays, e.g. outside a fisheye's image circle) are left out.

    Parameters
    ----------
    model : CameraModel
    step_px : float

    Returns
    -------
    pixels : (N, 2) ndarray
    rays : (N, 3) ndarray

    Examples
    --------
    >>> from camchar.calib import PinholeBrown
    >>> px, rays = sample_rays(PinholeBrown((64, 48), 50.0, 50.0, 31.5, 23.5), 16.0)
    >>> px.shape, px.max(axis=0).tolist()
    ((20, 2), [63.0, 47.0])
    """
    w, h = model.image_size
    cols = np.unique(np.append(np.arange(0.0, w - 0.5, step_px), w - 1.0))
    rows = np.unique(np.append(np.arange(0.0, h - 0.5, step_px), h - 1.0))
    cc, rr = np.meshgrid(cols, rows)
    px = np.stack([cc.ravel(), rr.ravel()], axis=-1)
    rays = model.unproject(px)
    ok = np.all(np.isfinite(rays), axis=1)
    return px[ok], rays[ok] / np.linalg.norm(rays[ok], axis=1, keepdims=True)


def field_half_angle_deg(rays: np.ndarray) -> float:
    """Largest angle (degrees) of ``(N, 3)`` rays from the optical axis ``(0, 0, 1)``.

    Examples
    --------
    >>> field_half_angle_deg(np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]))
    90.0
    """
    return float(np.degrees(np.arctan2(np.hypot(rays[:, 0], rays[:, 1]), rays[:, 2]).max()))


def _start(source: CameraModel, kind: str) -> CameraModel:
    """Target model with the source's principal point and local scale, no distortion."""
    w, h = source.image_size
    c = np.asarray(source.project(np.array([0.0, 0.0, 1.0])), dtype=float)
    if not np.all(np.isfinite(c)):
        c = np.array([(w - 1) / 2, (h - 1) / 2])
    r = source.unproject(np.array([c, c + [1.0, 0.0], c + [0.0, 1.0]]))
    f = []
    for k in (1, 2):  # px per radian along x and y at the principal point
        ang = np.arctan2(np.linalg.norm(np.cross(r[0], r[k])), float(r[0] @ r[k]))
        f.append(1.0 / ang if np.isfinite(ang) and ang > 0 else float(max(w, h)))
    return TARGETS[kind]((w, h), f[0], f[1], float(c[0]), float(c[1]))


def fit_to_rays(kind: str, pixels: np.ndarray, rays: np.ndarray, start: CameraModel,
                hold: tuple[str, ...] = ()) -> CameraModel:
    """Least-squares fit of a target model to pixel / ray pairs (reprojection error in px).

    Parameters
    ----------
    kind : str
        A key of :data:`TARGETS`.
    pixels : (N, 2) ndarray
    rays : (N, 3) ndarray
        Camera-frame rays seen at ``pixels``.
    start : CameraModel
        Starting model of class ``TARGETS[kind]`` (e.g. from the source's principal point).
    hold : tuple of str
        Parameters kept at their start values (e.g. ``("fx", "fy", "cx", "cy")``).

    Returns
    -------
    model : CameraModel
        Of class ``TARGETS[kind]``; ``meta["rayfit"]`` holds the solver's status.

    References
    ----------
    - Moré (1978), Levenberg-Marquardt; OpenCV calib3d / fisheye projection models.

    Examples
    --------
    >>> from camchar.calib import PinholeBrown
    >>> true = PinholeBrown((640, 480), 500.0, 505.0, 321.0, 238.0, k1=-0.2, k2=0.05)
    >>> px, rays = sample_rays(true, 20.0)
    >>> fit = fit_to_rays("pinhole-brown", px, rays, PinholeBrown((640, 480), 480.0, 480.0, 319.5, 239.5))
    >>> bool(np.allclose(fit.params, true.params, atol=1e-6))
    True
    """
    from scipy.optimize import least_squares

    if kind not in TARGETS:
        raise InputError(f"unknown target lens model {kind!r}; known: {', '.join(TARGETS)}")
    pixels = np.asarray(pixels, dtype=float).reshape(-1, 2)
    rays = np.asarray(rays, dtype=float).reshape(-1, 3)
    unknown = set(hold) - set(start.param_names)
    if unknown:
        raise InputError(f"{kind} has no parameters {', '.join(sorted(unknown))}")
    free = np.array([n not in hold for n in start.param_names])
    if pixels.shape[0] < free.sum():
        raise InputError(f"{pixels.shape[0]} samples cannot fix the {free.sum()} parameters of {kind}")

    def full(q):
        p = start.params.copy()
        p[free] = q
        return p

    def residuals(q):
        r = (start._project(rays, full(q)) - pixels).ravel()
        return np.where(np.isfinite(r), r, 1e6)

    def jac(q):
        return start.with_params(full(q)).project_jacobian(rays)[2].reshape(-1, free.size)[:, free]

    sol = least_squares(residuals, start.params[free], jac=jac, method="lm", x_scale="jac", xtol=1e-12,
                        ftol=1e-12, max_nfev=400)
    model = start.with_params(full(sol.x))
    model.meta = {"rayfit": {"status": int(sol.status), "nfev": int(sol.nfev)}}
    return model


def ray_fit_error(model: CameraModel, pixels: np.ndarray, rays: np.ndarray) -> dict[str, float]:
    """How far ``model`` is from the pixel / ray pairs it should reproduce.

    Returns
    -------
    dict
        ``n_samples``; ``max_px``, ``rms_px``: distance between ``model.project(rays)`` and
        ``pixels``; ``max_mrad``, ``rms_mrad``: angle between ``model.unproject(pixels)`` and
        ``rays``; ``n_failed``: samples the model cannot project or unproject (left out of
        the figures; a fitted model whose distortion folds over inside the image has some).

    Examples
    --------
    >>> from camchar.calib import PinholeBrown
    >>> cam = PinholeBrown((64, 48), 50.0, 50.0, 31.5, 23.5)
    >>> px, rays = sample_rays(cam, 8.0)
    >>> e = ray_fit_error(cam, px + [0.5, 0.0], rays)
    >>> round(e["max_px"], 9), e["n_failed"]
    (0.5, 0)
    """
    e = np.linalg.norm(model.project(rays) - pixels, axis=1)
    back = model.unproject(pixels)
    ang = np.arctan2(np.linalg.norm(np.cross(back, rays), axis=1), np.sum(back * rays, axis=1))
    ok = np.isfinite(e) & np.isfinite(ang)
    e, ang = e[ok], ang[ok]
    nan = float("nan")
    return {"n_samples": int(pixels.shape[0]), "n_failed": int((~ok).sum()),
            "max_px": float(e.max()) if e.size else nan, "rms_px": float(np.sqrt(np.mean(e**2))) if e.size else nan,
            "max_mrad": float(ang.max() * 1e3) if e.size else nan,
            "rms_mrad": float(np.sqrt(np.mean(ang**2)) * 1e3) if e.size else nan}


def _fit_one(source, kind, px, rays, check_px, check_rays, theta_deg, hold):
    if kind in _PINHOLE and theta_deg >= PINHOLE_MAX_THETA_DEG:
        raise InputError(f"the {source.name} model sees {theta_deg:.1f} deg from its axis; a pinhole model ({kind}) "
                         f"cannot hold {PINHOLE_MAX_THETA_DEG:g} deg or more: use opencv-fisheye")
    model = fit_to_rays(kind, px, rays, _start(source, kind), hold)
    err = ray_fit_error(model, check_px, check_rays)
    return model, err


#: Parameters ``hold_axis=True`` keeps at the source's values on the optical axis.
AXIS_PARAMS = ("fx", "fy", "cx", "cy")


def fit_central_model(source: CameraModel, kind: str = "auto", step_px: float = 8.0,
                      candidates: tuple[str, ...] = FORMAT_CANDIDATES["opencv"],
                      hold_axis: bool = False) -> tuple[CameraModel, dict]:
    """Fit a target lens model to the rays of ``source`` over the whole image.

    Parameters
    ----------
    source : CameraModel
        Any central model (e.g. an imagecal :class:`~camchar.calib.PolyAngle`).
    kind : str
        A key of :data:`TARGETS`, or ``"auto"``: fit every one of ``candidates`` the field
        allows and keep the first within 10 % (or 0.05 px) of the best largest error.
    step_px : float
        Spacing of the fitting grid; the error is measured on a grid of ``step_px / 2``.
    candidates : tuple of str
        For ``"auto"``, simplest first.
    hold_axis : bool
        Keep the principal point and the focal lengths at the source's values on its axis (the
        pixel that sees along it and the px per radian there) and fit only the distortion: the
        converted model then agrees with the source to first order at the centre, at the cost
        of a larger error towards the edges when the source is not a radial lens.

    Returns
    -------
    model : CameraModel
    error : dict
        ``target_model``, ``source_model``, ``n_samples`` (fitted rays), ``n_checked``,
        ``max_px``, ``rms_px``, ``max_mrad``, ``rms_mrad`` (on the check grid),
        ``field_half_angle_deg`` of the source and, for ``"auto"``, ``candidates``
        (the largest error of each model tried).

    References
    ----------
    - Hobbs (2003), the imagecal model; OpenCV calib3d and fisheye models.

    Examples
    --------
    See the module docstring.
    """
    px, rays = sample_rays(source, step_px)
    check_px, check_rays = sample_rays(source, step_px / 2.0)
    if px.shape[0] < 20:
        raise InputError(f"{source.name}: only {px.shape[0]} pixels of the grid see a ray; cannot fit a lens model")
    theta = field_half_angle_deg(check_rays)
    hold = AXIS_PARAMS if hold_axis else ()
    tried: dict[str, dict] = {}
    if kind == "auto":
        fits = {}
        for name in candidates:
            if name in _PINHOLE and theta >= PINHOLE_MAX_THETA_DEG:
                continue
            fits[name] = _fit_one(source, name, px, rays, check_px, check_rays, theta, hold)
            tried[name] = {k: fits[name][1][k] for k in ("max_px", "rms_px", "n_failed")}
        if not fits:
            raise InputError(f"none of {', '.join(candidates)} can hold the {theta:.1f} deg field of {source.name}")
        score = {n: (e["max_px"] if e["n_failed"] == 0 else np.inf) for n, (_, e) in fits.items()}
        best = min(score.values())
        kind = next(n for n in fits if score[n] <= max(1.1 * best, best + 0.05)) if np.isfinite(best) else min(
            fits, key=lambda n: fits[n][1]["n_failed"])
        model, err = fits[kind]
    else:
        if kind not in TARGETS:
            raise InputError(f"unknown target lens model {kind!r}; use auto or one of {', '.join(TARGETS)}")
        model, err = _fit_one(source, kind, px, rays, check_px, check_rays, theta, hold)
    out = {"target_model": kind, "source_model": source.name, "n_samples": int(px.shape[0]),
           "n_checked": err.pop("n_samples"), **err, "field_half_angle_deg": theta, "step_px": float(step_px),
           "held": list(hold)}
    if tried:
        out["candidates"] = tried
    model.meta = {"approximates": source.name, "approximation": {k: v for k, v in out.items() if k != "candidates"}}
    return model, out


def fit_for_format(source: CameraModel, fmt: str, kind: str = "auto", step_px: float = 8.0,
                   hold_axis: bool = False) -> tuple[CameraModel, dict]:
    """:func:`fit_central_model` with the candidates a file format can hold.

    Examples
    --------
    >>> from camchar.calib import PolyAngle
    >>> cam, err = fit_for_format(PolyAngle.first_order((768, 576), 2.2e-3, 2.3e-3), "mrcal", step_px=32.0)
    >>> err["target_model"] in FORMAT_CANDIDATES["mrcal"]
    True
    """
    if fmt not in FORMAT_CANDIDATES:
        raise InputError(f"no lens model is fitted for format {fmt!r}; formats: {', '.join(FORMAT_CANDIDATES)}")
    if kind != "auto" and kind not in FORMAT_CANDIDATES[fmt]:
        raise InputError(f"{fmt} cannot hold a {kind} model; use one of {', '.join(FORMAT_CANDIDATES[fmt])}")
    return fit_central_model(source, kind, step_px, FORMAT_CANDIDATES[fmt], hold_axis)


def approximation_comment(err: dict) -> list[str]:
    """Comment lines (without ``#``) stating a fit's approximation error, for file headers.

    Examples
    --------
    >>> approximation_comment({"target_model": "pinhole-brown", "source_model": "poly", "n_samples": 10,
    ...                        "n_checked": 40, "max_px": 1.5, "rms_px": 0.25, "max_mrad": 3.0, "rms_mrad": 0.5,
    ...                        "field_half_angle_deg": 58.4, "step_px": 8.0})
    ['camchar: pinhole-brown fitted to 10 rays of a poly model (grid every 8 px, whole image,
      field 58.4 deg from the axis);', 'approximation error on 40 pixels: max 1.5 px / 3 mrad, RMS 0.25 px / 0.5 mrad']
    """
    held = f", {' '.join(err['held'])} held at the source's axis values" if err.get("held") else ""
    return [f"camchar: {err['target_model']} fitted to {err['n_samples']} rays of a {err['source_model']} model "
            f"(grid every {err['step_px']:g} px, whole image, "
            f"field {err['field_half_angle_deg']:.1f} deg from the axis{held});",
            f"approximation error on {err['n_checked']} pixels: "
            f"max {err['max_px']:.3g} px / {err['max_mrad']:.3g} mrad, "
            f"RMS {err['rms_px']:.3g} px / {err['rms_mrad']:.3g} mrad"
            + (f"; {err['n_failed']} pixels not invertible" if err.get("n_failed") else "")]
