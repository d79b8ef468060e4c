"""Diagnostics of a calibration: observability warnings and projection differences between models.

* :func:`observability_warnings`: all boards nearly fronto-parallel (focal length and distance
  trade off), image corners without observations (distortion extrapolated there), very high
  parameter correlations, few views, poorly determined parameters.
* :func:`projection_diff`: mrcal's "diff" idea: over a grid of the whole image, unproject with
  one model, rotate by the best-fitting rotation between the two models, project with the other
  and take the pixel distance.

References
----------
- Kogan, D. mrcal documentation, "Differencing" (https://mrcal.secretsauce.net/differencing.html).
- Zhang, Z. (2000). A flexible new technique for camera calibration (degenerate configurations:
  parallel board planes).

Examples
--------
>>> from camchar.calib import PinholeBrown
>>> a = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=319.5, cy=239.5)
>>> b = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=329.5, cy=239.5)
>>> d = projection_diff(a, b)  # a 10 px principal-point shift is mostly a 1 deg rotation
>>> round(d["rotation_deg"], 2), round(d["max_px"], 1), projection_diff(a, b, rotate=False)["max_px"].__round__(1)
(1.01, 3.8, 10.0)
"""

from __future__ import annotations

import numpy as np

from camchar.calib.geometry import kabsch_rotation, rotation_matrix

__all__ = ["observability_warnings", "projection_diff", "projection_diff_map", "corner_coverage", "board_tilts_deg",
           "observed_cells"]


def board_tilts_deg(poses: np.ndarray) -> np.ndarray:
    """Angle (degrees) between each board's normal and the optical axis."""
    R = rotation_matrix(poses[:, :3])
    return np.degrees(np.arccos(np.clip(np.abs(R[:, 2, 2]), 0, 1)))


def corner_coverage(pixels: np.ndarray, image_size, cells: int = 5) -> dict[str, int]:
    """Observations in each of the four corner cells of a ``cells x cells`` image grid."""
    w, h = image_size
    c = np.clip((pixels[:, 0] / w * cells).astype(int), 0, cells - 1)
    r = np.clip((pixels[:, 1] / h * cells).astype(int), 0, cells - 1)
    out = {}
    for name, (cc, rr) in {"top-left": (0, 0), "top-right": (cells - 1, 0), "bottom-left": (0, cells - 1),
                           "bottom-right": (cells - 1, cells - 1)}.items():
        out[name] = int(np.sum((c == cc) & (r == rr)))
    return out


def observability_warnings(model, poses, data, cov, corr, min_tilt_deg: float = 15.0) -> list[str]:
    """Plain-language warnings about what these data cannot determine."""
    out = []
    tilts = board_tilts_deg(poses)
    if tilts.size and tilts.max() < min_tilt_deg:
        out.append(f"all boards are within {tilts.max():.1f} deg of fronto-parallel: focal length and "
                   "board distance trade off (tilt the board 20-45 deg in some views)")
    if data.n_views < 6:
        out.append(f"only {data.n_views} views: uncertainties are large and outliers hard to spot")
    cov_c = corner_coverage(data.pixels, data.image_size)
    empty = [k for k, v in cov_c.items() if v == 0]
    if empty:
        out.append(f"no observations in the {', '.join(empty)} corner(s) of the image: the distortion "
                   "there is extrapolated")
    names = list(model.param_names)
    if corr is not None:
        C = np.asarray(corr, float)
        n = C.shape[0]
        pairs = [(names[i], names[j], C[i, j]) for i in range(n) for j in range(i + 1, n)
                 if np.isfinite(C[i, j]) and 0.995 < abs(C[i, j]) <= 1 + 1e-6]  # |c| > 1: singular, not a correlation
        if pairs:
            txt = ", ".join(f"{a}/{b} {c:+.3f}" for a, b, c in pairs[:6])
            out.append(f"parameters nearly interchangeable (|correlation| > 0.995): {txt}")
    if cov is not None:
        p = model.params
        sd = np.sqrt(np.abs(np.diag(cov)))
        for i, n in enumerate(names[:2]):
            if n in ("fx", "fy") and np.isfinite(sd[i]) and sd[i] > 0.02 * abs(p[i]):
                out.append(f"{n} is poorly determined: {p[i]:.1f} +/- {sd[i]:.1f} px")
    return out


def observed_cells(q, observed, image_size, cells=10):
    """Which pixels ``q`` fall in a cell (of a ``cells`` x ``cells`` image grid) holding an observation.

    Examples
    --------
    >>> observed_cells(np.array([[5.0, 5.0], [95.0, 95.0]]), np.array([[1.0, 1.0]]), (100, 100)).tolist()
    [True, False]
    """
    w, h = image_size

    def cell(p):
        c = np.clip((p[:, 0] / w * cells).astype(int), 0, cells - 1)
        r = np.clip((p[:, 1] / h * cells).astype(int), 0, cells - 1)
        return r * cells + c

    occ = np.zeros(cells * cells, bool)
    occ[cell(np.asarray(observed, float).reshape(-1, 2))] = True
    return occ[cell(np.asarray(q, float).reshape(-1, 2))]





def projection_diff(a, b, step_px: int = 16, rotate: bool = True, observed: np.ndarray | None = None,
                    rays: dict | None = None) -> dict:
    """Largest and RMS pixel difference between two models over the whole image.

    Rays of ``a`` on a pixel grid are rotated by the rotation that best maps them onto the rays
    of ``b`` at the same pixels (so a pure change of camera orientation is not a difference),
    then projected with ``b``. With ``observed`` pixels, the rotation is fitted where there were
    observations (cells of a 10 x 10 image grid) and the difference is also reported there,
    apart from the extrapolated rest.

    Returns
    -------
    dict
        ``max_px``, ``rms_px`` (whole image), ``max_observed_px``, ``rms_observed_px``
        (observed cells; NaN without ``observed``), ``rotation_deg``, ``valid`` (grid points
        where both models are defined).

    ``rays``: a dict kept by the caller across calls, so each model's grid is unprojected once
    when many pairs are compared (keyed by model identity and grid step).
    """
    q, e, inside, R, n_ok = _diff_on_grid(a, b, step_px, rotate, observed, rays)
    nan = float("nan")
    if R is None:
        return {"max_px": nan, "rms_px": nan, "max_observed_px": nan, "rms_observed_px": nan,
                "rotation_deg": nan, "valid": n_ok}
    fin = np.isfinite(e)
    e_all, e_in = e[fin], e[inside & fin]
    ang = float(np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))))

    def mx(v):
        return float(v.max()) if v.size else nan

    def rms(v):
        return float(np.sqrt(np.mean(v**2))) if v.size else nan

    return {"max_px": mx(e_all), "rms_px": rms(e_all),
            "max_observed_px": mx(e_in) if observed is not None else nan,
            "rms_observed_px": rms(e_in) if observed is not None else nan,
            "rotation_deg": ang, "valid": int(e_all.size)}


def projection_diff_map(a, b, step_px: int = 16, rotate: bool = True, observed: np.ndarray | None = None):
    """The pixel differences that :func:`projection_diff` summarises, at each point of its grid.

    Returns
    -------
    grid : (M, 2) ndarray
        ``a.pixel_grid(step_px)``.
    diff_px : (M,) ndarray
        NaN where either model is undefined.
    inside : (M,) ndarray of bool
        Grid points in observed cells of a 10 x 10 image grid (all True without ``observed``).
    """
    q, e, inside, _, _ = _diff_on_grid(a, b, step_px, rotate, observed, None)
    return q, e, inside


def _diff_on_grid(a, b, step_px, rotate, observed, rays):
    """Grid, differences, observed mask, fitted rotation (None if < 3 valid points), valid count."""
    q = a.pixel_grid(step_px)

    def unproject(m):
        if rays is None or m.image_size != a.image_size:
            return m.unproject(q)
        key = (id(m), step_px)
        if key not in rays:
            rays[key] = (m, m.unproject(q))  # the model is kept so its id stays its own
        return rays[key][1]

    ra, rb = unproject(a), unproject(b)
    ok = np.all(np.isfinite(ra), axis=1) & np.all(np.isfinite(rb), axis=1)
    e = np.full(len(q), np.nan)
    inside = (observed_cells(q, observed, a.image_size) if observed is not None and len(observed)
              else np.ones(len(q), bool))
    if ok.sum() < 3:
        return q, e, inside, None, int(ok.sum())
    fit_on = ok & inside if (ok & inside).sum() >= 3 else ok
    R = kabsch_rotation(ra[fit_on], rb[fit_on]) if rotate else np.eye(3)
    e[ok] = np.linalg.norm(b.project(ra[ok] @ R.T) - q[ok], axis=1)
    return q, e, inside, R, int(ok.sum())
