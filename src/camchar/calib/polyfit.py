"""Fit of Hobbs' polynomial angle models (Mfitvid image calibration) to board observations.

The residual of a point is the angle between the ray the model assigns to the observed pixel
and the ray to the board point under the view's pose (see :mod:`camchar.calib.bundle`); it is
reported in radians and, through the local angle-per-pixel of the model, in pixel equivalents.
Order 1 is the study's "angle per pixel"; order 3 is Mfitvid's image calibration; any order
can be fitted (``order=5`` for wide lenses a cubic cannot hold).

References
----------
- Hobbs, S. E. (2003). Target position and trajectory measurements by videogrammetry.
  Cranfield College of Aeronautics Report 208 (Mfitvid image calibration, 3rd order).

Examples
--------
>>> import numpy as np
>>> from camchar.calib import PinholeBrown
>>> from camchar.calib.bundle import synthetic_data
>>> from camchar.targets import Board
>>> cam = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=319.5, cy=239.5)
>>> poses = np.array([[0.2, -0.1, 0.0, -0.1, -0.07, 0.5], [-0.2, 0.2, 0.1, -0.1, -0.07, 0.6],
...                   [0.0, 0.3, 0.0, -0.1, -0.07, 0.5]])
>>> fit = fit_polyangle(synthetic_data(cam, Board("chessboard", 9, 6, 0.026), poses), 3,
...                     start=(cam, poses))
>>> round(float(1 / fit.model.params[0]))  # linear term: 1 / (rad per pixel) = focal length
500
>>> fit.model.order, fit.model.n_terms
(3, 9)
"""

from __future__ import annotations

import numpy as np

from camchar.calib.bundle import CalibData, Fitted, fit_bundle
from camchar.calib.polyangle import PolyAngle, angles_from_rays, monomial_exponents, monomials, n_monomials

__all__ = ["fit_polyangle", "poly_from_model", "angle_residuals_to_px", "principal_origin"]


def poly_from_model(model, order: int, pixels: np.ndarray | None = None, origin=None) -> PolyAngle:
    """Linear least-squares polynomial angle model of ``order`` approximating a central model.

    The rays of ``model`` at ``pixels`` (default a grid over the whole image) are converted to
    azimuth and inclination and the coefficients fitted to them; ``origin`` (default the image
    centre) is the polynomial's origin pixel.
    """
    w, h = model.image_size
    px = model.pixel_grid(12) if pixels is None else np.asarray(pixels, float)
    rays = model.unproject(px)
    ok = np.all(np.isfinite(rays), axis=1)
    ang = angles_from_rays(rays[ok])
    template = PolyAngle((w, h), np.zeros(n_monomials(order)), np.zeros(n_monomials(order)), origin=origin)
    M = monomials(template.offsets(px[ok]), monomial_exponents(n_monomials(order)))
    scale = np.abs(M).max(axis=0)
    coef, *_ = np.linalg.lstsq(M / scale, ang, rcond=None)
    coef = coef / scale[:, None]
    return PolyAngle((w, h), coef[:, 0], coef[:, 1], origin=template.origin)


def principal_origin(model):
    """The pixel that sees along ``model``'s optical axis, or None when it is not in the image."""
    o = np.asarray(model.project(np.array([[0.0, 0.0, 1.0]])), float).reshape(-1)
    w, h = model.image_size
    return (float(o[0]), float(o[1])) if np.all(np.isfinite(o)) and 0 <= o[0] < w and 0 <= o[1] < h else None


def angle_residuals_to_px(model: PolyAngle, pixels: np.ndarray, dangle: np.ndarray) -> np.ndarray:
    """Pixel equivalents ``(N, 2)`` of angle errors ``(N, 2)`` (d azimuth, d inclination) at pixels."""
    _, d_px, _ = model.angles_jacobian(pixels, param_jacobian=False)
    return np.einsum("nij,nj->ni", np.linalg.inv(d_px), dangle)


def fit_polyangle(data: CalibData, order: int, start, origin="centre") -> Fitted:
    """Fit a polynomial angle model of ``order`` jointly with the view poses.

    Parameters
    ----------
    data : CalibData
    order : int
        Total polynomial degree (1: angle per pixel, 3: Mfitvid).
    start : (CameraModel, (V, 6) ndarray)
        A fitted central model (usually Heikkilä's) and its poses: the polynomial is seeded by a
        linear fit to that model's rays at the observed pixels.
    origin : "centre", "principal" or (float, float)
        The polynomial's origin pixel: the image centre (Mfitvid's usual choice), the start
        model's principal point (the pixel on its optical axis), or given.

    References
    ----------
    - Hobbs, S. E. (2003). Cranfield College of Aeronautics Report 208.

    Examples
    --------
    See the module docstring.
    """
    model0, poses0 = start
    if isinstance(origin, str):
        if origin not in ("centre", "principal"):
            raise ValueError(f"origin must be 'centre', 'principal' or (col, row), got {origin!r}")
        origin = principal_origin(model0) if origin == "principal" else None
    seed = poly_from_model(model0, order, np.concatenate([data.pixels, model0.pixel_grid(24)]), origin)
    # A roll of the camera frame about the optical axis is absorbed by the poses; fix the gauge
    # by holding the inclination's column term el_10 at 0 (rows through the origin are level).
    free = np.ones(seed.params.size, bool)
    free[seed.n_terms] = False
    p = seed.params.copy()
    p[seed.n_terms] = 0.0
    model, poses, info = fit_bundle(seed.with_params(p), poses0, data, "angle", free)
    return Fitted(model, poses, data, free=free, extra={"order": int(order), "solver": info,
                                                      "gauge": "el_10 = 0 (roll fixed)",
                                                      "origin": list(model.origin)})
