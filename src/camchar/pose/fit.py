"""Camera pose from marker angles: Mfitvid's Levenberg-Marquardt fit, with several starts.

SYNOPSIS
--------
>>> import numpy as np
>>> from camchar.calib import PolyAngle
>>> from camchar.pose import fit_pose, synthetic_pixels
>>> cam = PolyAngle.first_order((768, 576), 2.2e-3, 2.3e-3)
>>> leds = np.array([[-0.67, 0, -0.13], [-0.12, 0.76, -0.02], [-0.67, 0, 0.07], [-0.12, -0.76, -0.02]])
>>> truth = np.array([-5.6, 0.1, -0.4, 0.02, -0.05, 0.01])
>>> res = fit_pose(cam, leds, synthetic_pixels(cam, leds, truth))
>>> bool(np.allclose(res.params, truth, atol=1e-6)), res.start
(True, 'pnp-sqpnp')

The six parameters are the camera position ``X, Y, Z`` (m) in the target's NED axes and its
``yaw, pitch, roll`` (rad, 3-2-1); see :mod:`camchar.pose.geometry` for the axes. Residuals are
the differences between the azimuth / inclination of each marker *observed* through the
calibration (``model.angles(pixels)`` for the polynomial model, the unprojected ray for any
other central model) and *predicted* from the pose, divided by the measurement uncertainty
``sigma_rad`` (0.004 rad in the study). The fit is Levenberg-Marquardt in the form of
Numerical Recipes' ``mrqmin`` (which Mfitvid's "modelfit" follows): curvature matrix
``alpha = J^T W J``, covariance ``alpha^-1`` (pseudo-inverse by SVD), so the standard deviations
are those implied by ``sigma_rad``, not rescaled by the residuals (``std_scaled`` gives that).

Starts: the given position with zero attitude ("given"), the study's roll = pi ("study-roll-pi"),
OpenCV's SQPnP and EPnP, P3P on each triple of markers (through the central-camera
equivalent of the calibration: rays to normalised coordinates), and a "behind" guess on the
target's -x axis. Distinct minima are kept; when a second one fits as well (chi-square within
``ambiguity_dchi2``) the result is flagged ``ambiguous``.

References
----------
- Hobbs, S. E. (2003). Target position and trajectory measurements by videogrammetry.
  Cranfield College of Aeronautics Report 208 (Mfitvid).
- Press, W. H. et al. (1992). Numerical Recipes in C, 2nd ed., section 15.5
  (Levenberg-Marquardt ``mrqmin``, curvature and covariance matrices).
- Terzakis, G. and Lourakis, M. (2020). A consistently fast and globally optimal solution to the
  perspective-n-point problem (SQPnP), ECCV; Lepetit, V. et al. (2009) EPnP, IJCV 81.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from camchar.calib.model import CameraModel
from camchar.calib.polyangle import angles_from_rays
from camchar.errors import InputError
from camchar.pose.geometry import (
    BODY_TO_OPENCV, euler_from_dcm, marker_angles, marker_body, normalise_pose, wrap_angle,
)

__all__ = [
    "PARAM_NAMES", "PoseResult", "fit_pose", "observed_angles", "synthetic_pixels", "pose_starts",
    "levenberg_marquardt", "CORRELATION_WARNING",
]

PARAM_NAMES = ("X", "Y", "Z", "yaw", "pitch", "roll")
#: |correlation| above which a parameter pair is reported as nearly unobservable.
CORRELATION_WARNING = 0.95


def observed_angles(model: CameraModel, pixels: np.ndarray) -> np.ndarray:
    """``(N, 2)`` azimuth / inclination (rad) of pixels through a calibration."""
    px = np.asarray(pixels, dtype=float).reshape(-1, 2)
    if hasattr(model, "angles"):
        return model.angles(px)
    return angles_from_rays(model.unproject(px))


def synthetic_pixels(model: CameraModel, markers: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """``(N, 2)`` pixels where ``model`` images markers seen from ``pose`` (for tests, studies)."""
    b = marker_body(pose, markers)
    return model.project(b @ BODY_TO_OPENCV.T)


# --- Levenberg-Marquardt ------------------------------------------------------------------
def _jacobian(fun, p, h=1e-7):
    r0 = fun(p)
    J = np.empty((r0.size, p.size))
    for j in range(p.size):
        a, b = p.copy(), p.copy()
        a[j] += h
        b[j] -= h
        J[:, j] = (fun(a) - fun(b)) / (2 * h)
    return r0, J


def levenberg_marquardt(fun, p0, max_iter: int = 200, lam0: float = 1e-3, tol: float = 1e-14):
    """Minimise ``sum(fun(p)**2)`` (``fun`` returns weighted residuals) by Levenberg-Marquardt.

    Returns ``(p, chi2, iterations, converged)``.

    Examples
    --------
    >>> f = lambda p: np.array([p[0] - 1.0, 10 * (p[1] - p[0] ** 2)])
    >>> p, chi2, it, ok = levenberg_marquardt(f, np.array([-1.0, 2.0]))
    >>> np.round(p, 8).tolist(), ok
    ([1.0, 1.0], True)
    """
    p = np.asarray(p0, dtype=float).copy()
    r, J = _jacobian(fun, p)
    chi2 = float(r @ r)
    lam = lam0
    it = 0
    converged = False
    while it < max_iter:
        it += 1
        A = J.T @ J
        g = J.T @ r
        D = np.diag(np.maximum(np.diag(A), 1e-30))
        try:
            step = -np.linalg.solve(A + lam * D, g)
        except np.linalg.LinAlgError:
            lam *= 10
            continue
        pn = p + step
        rn = fun(pn)
        chi2n = float(rn @ rn) if np.all(np.isfinite(rn)) else np.inf
        if chi2n <= chi2:
            small = chi2 - chi2n <= tol * max(chi2, 1e-300) or np.max(np.abs(step)) < 1e-13
            p, chi2 = pn, chi2n
            r, J = _jacobian(fun, p)
            lam = max(lam / 10, 1e-12)
            if small or chi2 < 1e-28:
                converged = True
                break
        else:
            lam *= 10
            if lam > 1e12:
                converged = True  # no downhill step left: at a minimum to machine precision
                break
    return p, chi2, it, converged


# --- result -------------------------------------------------------------------------------
@dataclass
class PoseResult:
    """A fitted pose with everything Mfitvid reported (see module docstring)."""

    params: np.ndarray
    std: np.ndarray
    curvature: np.ndarray
    covariance: np.ndarray
    correlation: np.ndarray
    chi2: float
    dof: int
    iterations: int
    converged: bool
    residuals_rad: np.ndarray
    residuals_px: np.ndarray
    sigma_rad: float
    start: str
    labels: list[str]
    svd_deleted: int = 0
    ambiguous: bool = False
    alternatives: list[dict] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    source: str | None = None

    @property
    def std_scaled(self) -> np.ndarray:
        """Standard deviations rescaled by the residuals (``sqrt(chi2 / dof)``), NaN when dof = 0."""
        return self.std * np.sqrt(self.chi2 / self.dof) if self.dof > 0 else np.full(6, np.nan)

    @property
    def rms_rad(self) -> float:
        return float(np.sqrt(np.mean(self.residuals_rad**2)))

    @property
    def rms_px(self) -> float:
        return float(np.sqrt(np.nanmean(self.residuals_px**2)))

    def value(self, name: str) -> float:
        return float(self.params[PARAM_NAMES.index(name)])

    def mfitvid_text(self, when: str | None = None) -> str:
        """Curvature, covariance and correlation matrices in Mfitvid's text layout."""
        from camchar.pose.mfitvid import format_mfitvid_matrices

        return format_mfitvid_matrices(self.curvature, self.covariance, self.correlation, source=self.source or "",
                                       when=when, deleted=(self.svd_deleted, self.svd_deleted))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (angles in radians and degrees)."""
        return {
            "source": self.source,
            "params": {n: float(v) for n, v in zip(PARAM_NAMES, self.params)},
            "std": {n: float(v) for n, v in zip(PARAM_NAMES, self.std)},
            "std_scaled": {n: float(v) for n, v in zip(PARAM_NAMES, self.std_scaled)},
            "attitude_deg": {n: float(np.degrees(v)) for n, v in zip(PARAM_NAMES[3:], self.params[3:])},
            "chi2": self.chi2, "dof": self.dof, "iterations": self.iterations, "converged": self.converged,
            "rms_rad": self.rms_rad, "rms_px": self.rms_px, "sigma_rad": self.sigma_rad,
            "start": self.start, "labels": self.labels,
            "residuals_rad": {"azimuth": self.residuals_rad[:, 0].tolist(),
                              "inclination": self.residuals_rad[:, 1].tolist()},
            "residuals_px": self.residuals_px.tolist(),
            "curvature": self.curvature.tolist(), "covariance": self.covariance.tolist(),
            "correlation": self.correlation.tolist(),
            "ambiguous": self.ambiguous, "alternatives": self.alternatives, "warnings": self.warnings,
        }


def _residual_fun(markers, obs, sigma):
    def fun(p):
        pred = marker_angles(p, markers)
        d = obs - pred
        d[:, 0] = wrap_angle(d[:, 0])
        return (d / sigma).ravel()

    return fun


# --- starts ---------------------------------------------------------------------------------
def _pose_from_cv(rvec, tvec) -> np.ndarray | None:
    import cv2

    R, _ = cv2.Rodrigues(np.asarray(rvec, dtype=float))
    t = np.asarray(tvec, dtype=float).ravel()
    if not np.all(np.isfinite(R)) or not np.all(np.isfinite(t)):
        return None
    C = BODY_TO_OPENCV.T @ R
    X = -R.T @ t
    return np.concatenate([X, euler_from_dcm(C)])


def pose_starts(model: CameraModel, markers: np.ndarray, pixels: np.ndarray,
                start_xyz=None) -> list[tuple[str, np.ndarray]]:
    """Named starting poses (see module docstring); each ``(name, (6,) pose)``."""
    import cv2

    markers = np.asarray(markers, dtype=float)
    starts: list[tuple[str, np.ndarray]] = []
    if start_xyz is not None:
        xyz = np.asarray(start_xyz, dtype=float)
        starts.append(("given", np.concatenate([xyz, [0.0, 0.0, 0.0]])))
        starts.append(("study-roll-pi", np.concatenate([xyz, [0.0, 0.0, 3.14]])))
    rays = model.unproject(np.asarray(pixels, dtype=float))
    ok = np.all(np.isfinite(rays), axis=1) & (rays[:, 2] > 1e-6)
    if ok.sum() >= 3:
        norm = (rays[ok, :2] / rays[ok, 2:3]).astype(np.float64).reshape(-1, 1, 2)
        obj = markers[ok].astype(np.float64).reshape(-1, 1, 3)
        K = np.eye(3)
        if ok.sum() >= 4:
            for name, flag in (("pnp-sqpnp", cv2.SOLVEPNP_SQPNP), ("pnp-epnp", cv2.SOLVEPNP_EPNP)):
                try:
                    n, rv, tv, _ = cv2.solvePnPGeneric(obj, norm, K, None, flags=flag)
                except cv2.error:
                    continue
                for k in range(n):
                    p = _pose_from_cv(rv[k], tv[k])
                    if p is not None:
                        starts.append((name if n == 1 else f"{name}-{k}", p))
        for tri in itertools.combinations(range(obj.shape[0]), 3):
            try:
                n, rv, tv = cv2.solveP3P(obj[list(tri)], norm[list(tri)], K, None, flags=cv2.SOLVEPNP_P3P)
            except cv2.error:
                continue
            for k in range(n):
                p = _pose_from_cv(rv[k], tv[k])
                if p is not None:
                    starts.append((f"p3p-{''.join(map(str, tri))}-{k}", p))
    # A crude one: behind the target on -x, at the distance its angular size implies.
    ang = observed_angles(model, pixels)
    span = max(np.ptp(markers[:, 1]), np.ptp(markers[:, 2]), 1e-3)
    aspan = max(np.ptp(ang[:, 0]), np.ptp(ang[:, 1]), 1e-6)
    starts.append(("behind", np.array([-span / aspan, 0.0, 0.0, 0.0, 0.0, 0.0])))
    return starts


# --- the fit -------------------------------------------------------------------------------
def _same_pose(p, q, tol_m=1e-3, tol_rad=1e-3):
    return np.all(np.abs(p[:3] - q[:3]) < tol_m) and np.all(np.abs(wrap_angle(p[3:] - q[3:])) < tol_rad)


def _uncertainty(J):
    alpha = J.T @ J
    U, s, Vt = np.linalg.svd(alpha)
    keep = s > s[0] * 1e-12 if s[0] > 0 else np.zeros_like(s, dtype=bool)
    inv = np.where(keep, 1.0 / np.where(keep, s, 1.0), 0.0)
    cov = (Vt.T * inv) @ U.T
    std = np.sqrt(np.clip(np.diag(cov), 0, None))
    with np.errstate(divide="ignore", invalid="ignore"):
        corr = cov / np.outer(std, std)
    return alpha, cov, std, corr, int((~keep).sum())


def _checked_inputs(marker_xyz, pixels, sigma_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """Marker positions ``(N, 3)`` and pixels ``(N, 2)`` as arrays, or :class:`InputError` saying what is wrong."""
    markers = np.asarray(marker_xyz, dtype=float)
    px = np.asarray(pixels, dtype=float)
    if markers.ndim != 2 or markers.shape[1] != 3:
        raise InputError(f"marker positions must be (N, 3), got {markers.shape}")
    if px.shape != (markers.shape[0], 2):
        raise InputError(f"pixels must be (N, 2) matching {markers.shape[0]} markers, got {px.shape}")
    if markers.shape[0] < 3:
        raise InputError(f"a pose needs at least 3 markers, got {markers.shape[0]}")
    if not np.all(np.isfinite(px)) or not np.all(np.isfinite(markers)):
        raise InputError("marker positions and pixels must be finite numbers")
    if not sigma_rad > 0:
        raise InputError(f"sigma_rad must be positive, got {sigma_rad}")
    return markers, px


def _minima(fun, markers: np.ndarray, starts) -> list[dict]:
    """The distinct physical minima reached from ``starts``, best (lowest chi-square) first."""
    span = float(np.max(np.linalg.norm(markers - markers.mean(axis=0), axis=1)))
    runaway_m = 1e3 * max(span, 1e-3)
    minima: list[dict] = []
    for name, p0 in starts:
        p0 = np.asarray(p0, dtype=float)
        if not np.all(np.isfinite(p0)):
            continue
        p, chi2, it, conv = levenberg_marquardt(fun, p0)
        p = normalise_pose(p)
        # a pose with markers behind the camera is not a physical solution, nor is a camera
        # that ran away to where the target shrinks to a point (what an upside-down start does)
        if np.any(marker_body(p, markers)[:, 0] <= 0) or np.linalg.norm(p[:3]) > runaway_m:
            continue
        for m in minima:
            if _same_pose(m["params"], p):
                m["starts"].append(name)
                if chi2 < m["chi2"]:
                    m.update(params=p, chi2=chi2, iterations=it, converged=conv)
                break
        else:
            minima.append({"params": p, "chi2": chi2, "iterations": it, "converged": conv, "starts": [name]})
    if not minima:
        raise InputError(
            "no start converged to a pose with all markers in front of the camera "
            f"(tried {', '.join(n for n, _ in starts)})"
        )
    minima.sort(key=lambda m: m["chi2"])
    return minima


def _pose_warnings(corr, best, minima, ambiguous, deleted, res_rad, pred_px, px, labels) -> list[str]:
    """What the user should know about a fitted pose: correlations, large residuals, ambiguity."""
    warnings = []
    for i, j in itertools.combinations(range(6), 2):
        if np.isfinite(corr[i, j]) and abs(corr[i, j]) > CORRELATION_WARNING:
            warnings.append(
                f"{PARAM_NAMES[i]} and {PARAM_NAMES[j]} are correlated at {corr[i, j]:+.3f}: "
                "the marker layout barely separates them"
            )
    dof = 2 * len(px) - 6
    if dof > 0 and best["chi2"] > dof + 4 * np.sqrt(2 * dof):
        k = int(np.argmax(np.hypot(*res_rad.T)))
        warnings.append(
            f"residuals are {np.sqrt(best['chi2'] / dof):.1f} x sigma; the worst is marker {labels[k]!r} "
            f"({np.hypot(*(pred_px[k] - px[k])):.1f} px): check its pixels (a typing slip?) and the calibration"
        )
    if ambiguous:
        warnings.append(
            f"ambiguous: another pose fits about as well (chi2 {minima[1]['chi2']:.3g} vs {best['chi2']:.3g})"
        )
    if deleted:
        warnings.append(f"{deleted} parameter combination(s) unobservable (SVD deleted them)")
    return warnings


def fit_pose(
    model: CameraModel,
    marker_xyz,
    pixels,
    sigma_rad: float = 0.004,
    starts=None,
    start_xyz=None,
    labels=None,
    ambiguity_dchi2: float = 1.0,
    source: str | None = None,
) -> PoseResult:
    """Fit camera position and attitude to marker pixels through a calibration.

    Parameters
    ----------
    model : CameraModel
        The calibration (a :class:`~camchar.calib.polyangle.PolyAngle` from an imagecal file,
        or any central model).
    marker_xyz : (N, 3) array_like
        Marker positions in the target's NED axes (m), N >= 3.
    pixels : (N, 2) array_like
        Measured ``(col, row)`` of each marker.
    sigma_rad : float
        Angular measurement uncertainty (the study: 0.004 rad).
    starts : list of (name, (6,) pose), optional
        Starting poses; default :func:`pose_starts`.
    start_xyz : (3,) array_like, optional
        A known approximate position (the study started from the measured one).
    labels : list of str, optional
        Marker names, carried into the result.
    ambiguity_dchi2 : float
        A second distinct minimum with chi-square within this of the best flags ``ambiguous``.

    Returns
    -------
    PoseResult

    References
    ----------
    - Hobbs (2003), Mfitvid; Press et al. (1992), section 15.5.

    Examples
    --------
    >>> from camchar.calib import PolyAngle
    >>> cam = PolyAngle.first_order((768, 576), 2.2e-3, 2.3e-3)
    >>> leds = np.array([[-0.67, 0, -0.13], [-0.12, 0.76, -0.02], [-0.67, 0, 0.07], [-0.12, -0.76, -0.02]])
    >>> px = np.array([[416, 210], [498, 230], [416, 236], [332, 238]], dtype=float)  # 17jul-0000, D row 288 -> 238
    >>> r = fit_pose(cam, leds, px, start_xyz=[-4.67, 0, -0.1])
    >>> np.round(r.params[:3], 2).tolist(), r.dof
    ([-4.22, -0.08, 0.53], 2)
    """
    markers, px = _checked_inputs(marker_xyz, pixels, sigma_rad)
    n = markers.shape[0]
    labels = list(labels) if labels is not None else [chr(65 + i) if i < 26 else str(i) for i in range(n)]
    obs = observed_angles(model, px)
    if not np.all(np.isfinite(obs)):
        raise InputError("some pixels have no ray in this calibration (outside its domain)")
    fun = _residual_fun(markers, obs, sigma_rad)
    starts = pose_starts(model, markers, px, start_xyz) if starts is None else list(starts)
    minima = _minima(fun, markers, starts)
    best = minima[0]
    p = best["params"]
    r, J = _jacobian(fun, p)
    alpha, cov, std, corr, deleted = _uncertainty(J)
    res_rad = (r * sigma_rad).reshape(n, 2)
    pred_px = synthetic_pixels(model, markers, p)
    alts = [
        {"params": {k: float(v) for k, v in zip(PARAM_NAMES, m["params"])}, "chi2": float(m["chi2"]),
         "starts": m["starts"]}
        for m in minima[1:]
    ]
    ambiguous = len(minima) > 1 and minima[1]["chi2"] - best["chi2"] < ambiguity_dchi2
    warnings = _pose_warnings(corr, best, minima, ambiguous, deleted, res_rad, pred_px, px, labels)
    return PoseResult(
        params=p, std=std, curvature=alpha, covariance=cov, correlation=corr, chi2=float(best["chi2"]),
        dof=2 * n - 6, iterations=int(best["iterations"]), converged=bool(best["converged"]),
        residuals_rad=res_rad, residuals_px=pred_px - px, sigma_rad=float(sigma_rad),
        start=best["starts"][0], labels=labels, svd_deleted=deleted, ambiguous=bool(ambiguous),
        alternatives=alts, warnings=warnings, source=source,
    )


