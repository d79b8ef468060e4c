"""Can a fitted camera model represent the lens? The checks that keep a model from being recommended.

A least-squares fit always returns numbers, also when the model cannot hold the lens: a
Brown-Conrady polynomial fitted to a fisheye folds over inside the image (beyond some radius
the projection turns back, so one pixel has two rays and the field of view is undefined), and
an angle-per-pixel model of a 180-degree lens collapses to an absurd focal length. Such a model
must not be recommended, and its numbers must not be shown as if they meant something.

:func:`model_validity` checks, over the image region the calibration covered (out to a
margin beyond the outermost observation along each direction, and never beyond the image):

1. the focal length (pixels per radian near the centre) is positive and plausible;
2. every pixel there has a ray (the projection is invertible), and the ray projects back to
   the pixel (round trip);
3. along spokes from the principal point, the angle from the optical axis strictly increases
   with the distance from it (no fold-over; the test mrcal applies to its models' validity
   region, and the condition Kannala and Brandt state for a radially symmetric projection);
4. the field of view through the image edges is finite (when the whole image was covered).

References
----------
- Kannala, J. and Brandt, S. S. (2006). A generic camera model and calibration method for
  conventional, wide-angle, and fish-eye lenses. IEEE TPAMI 28(8), 1335-1340 (monotonic
  radial projection).
- Kogan, D. mrcal documentation, "Lens models" (the valid-projection region of a model).

Examples
--------
>>> import numpy as np
>>> from camchar.calib import PinholeBrown
>>> good = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=319.5, cy=239.5, k1=-0.2, k2=0.05)
>>> model_validity(good)["valid"]
True
>>> folds = PinholeBrown((640, 480), fx=300.0, fy=300.0, cx=319.5, cy=239.5, k1=-0.6, k2=0.1)
>>> v = model_validity(folds)
>>> v["valid"], "fold" in v["reasons"][0]
(False, True)
"""

from __future__ import annotations

import numpy as np

__all__ = ["model_validity", "CANNOT_REPRESENT", "FOCAL_RANGE_DIAG"]

#: What the summary and the report say in place of an invalid model's numbers.
CANNOT_REPRESENT = "cannot represent this lens"

#: Plausible focal lengths, in image diagonals (pixels per radian near the centre): below, more
#: than about 180 degrees across the diagonal at the centre's scale; above, under 0.3 degrees.
FOCAL_RANGE_DIAG = (0.05, 200.0)

_SPOKES = 24
_SAMPLES = 80


def _axis_pixel(model) -> np.ndarray:
    o = np.asarray(model.project(np.array([[0.0, 0.0, 1.0]])), float).reshape(2)
    if np.all(np.isfinite(o)):
        return o
    w, h = model.image_size
    return np.array([(w - 1) / 2, (h - 1) / 2])


def _border_distance(c: np.ndarray, d: np.ndarray, size) -> float:
    """Distance from ``c`` along unit ``d`` to the image border (pixel centres 0..w-1)."""
    w, h = size
    t = np.inf
    for k, hi in ((0, w - 1.0), (1, h - 1.0)):
        if d[k] > 1e-12:
            t = min(t, (hi - c[k]) / d[k])
        elif d[k] < -1e-12:
            t = min(t, (0.0 - c[k]) / d[k])
    return max(float(t), 0.0)


def _focal_px(model, c: np.ndarray) -> float:
    """Pixels per radian at ``c`` (geometric mean of the two axes), from the rays one pixel apart."""
    r = model.unproject(np.array([c, c + [1.0, 0.0], c + [0.0, 1.0]]))
    if not np.all(np.isfinite(r)):
        return float("nan")
    ax = np.arccos(np.clip(r[0] @ r[1], -1, 1))
    ay = np.arccos(np.clip(r[0] @ r[2], -1, 1))
    return float(1.0 / np.sqrt(max(ax * ay, 1e-300)))


def model_validity(model, observed: np.ndarray | None = None, margin: float = 1.1) -> dict:
    """Whether ``model`` can represent the lens over the covered image, and why not.

    Parameters
    ----------
    model : CameraModel
        A fitted central model.
    observed : (N, 2) ndarray, optional
        The calibration's observed pixels; the checks reach ``margin`` times the outermost
        observation's distance from the principal point along each spoke (at most the image
        border). Without it, the whole image.
    margin : float
        How far beyond the observations the model must stay valid.

    Returns
    -------
    dict
        ``valid`` (bool), ``reasons`` (list of str, empty when valid), ``focal_px`` (pixels
        per radian at the principal point), ``checked_radius_px`` (largest radius checked).
    """
    size = model.image_size
    w, h = size
    diag = float(np.hypot(w, h))
    c = _axis_pixel(model)
    reasons: list[str] = []
    f = _focal_px(model, c)
    lo, hi = FOCAL_RANGE_DIAG
    if not np.isfinite(f) or not lo * diag <= f <= hi * diag:
        reasons.append(f"implausible focal length ({f:.4g} px per radian at the centre; "
                       f"{lo * diag:.0f}-{hi * diag:.0f} expected for a {w}x{h} image)")
    reach = np.inf
    if observed is not None and len(observed):
        obs = np.asarray(observed, float)
        reach = margin * float(np.max(np.linalg.norm(obs - c, axis=1)))
    # every spoke's samples unprojected (and projected back) in one call each
    dirs = np.linspace(0, 2 * np.pi, _SPOKES, endpoint=False)
    d = np.stack([np.cos(dirs), np.sin(dirs)], axis=1)
    R = np.array([min(_border_distance(c, dk, size), reach) for dk in d])
    keep = R >= 2
    d, R = d[keep], R[keep]
    rmax = float(R.max()) if R.size else 0.0
    t = np.linspace(0.0, 1.0, _SAMPLES)[None, :] * R[:, None]  # (S, K) distances along each spoke
    px = c + t[..., None] * d[:, None, :]
    rays = model.unproject(px.reshape(-1, 2)).reshape(px.shape[:2] + (3,))
    ok = np.all(np.isfinite(rays), axis=2)
    fold_at, nan_at, trip = [], [], 0.0
    with np.errstate(invalid="ignore"):
        theta = np.arccos(np.clip(rays[..., 2] / np.linalg.norm(rays, axis=2), -1, 1))
    good = ok.all(axis=1)
    for k in np.flatnonzero(~good):
        nan_at.append(float(t[k, np.argmin(ok[k])]))
    for k in np.flatnonzero(good):
        drop = np.flatnonzero(np.diff(theta[k]) <= 0)
        if drop.size and t[k, drop[0] + 1] > 1.0:
            fold_at.append(float(t[k, drop[0] + 1]))
            good[k] = False
    if good.any():
        back = model.project(rays[good].reshape(-1, 3)).reshape(-1, _SAMPLES, 2)
        trip = float(np.nanmax(np.linalg.norm(back - px[good], axis=2)))
    if fold_at:
        reasons.append(f"the projection folds over {min(fold_at):.0f} px from the principal point (the angle from "
                       "the axis stops increasing): one pixel would see two directions")
    if nan_at:
        reasons.append(f"no ray for pixels {min(nan_at):.0f} px from the principal point: the projection folds "
                       "over (turns back) or leaves its domain inside the covered image")
    if not (fold_at or nan_at) and not trip < 0.05:
        reasons.append(f"rays do not project back to their pixels (round trip off by {trip:.2g} px)")
    if not np.isfinite(reach) or reach >= np.hypot(max(c[0], w - 1 - c[0]), max(c[1], h - 1 - c[1])):
        fov = model.field_of_view_deg()
        if not all(np.isfinite(v) for v in fov.values()) and not (fold_at or nan_at):
            reasons.append("the field of view through the image edges is undefined")
    return {"valid": not reasons, "reasons": reasons, "focal_px": f, "checked_radius_px": rmax}
