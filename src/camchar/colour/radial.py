"""Subpixel centre of a clipped round spot: least-squares fit of a free radial profile.

An LED seen face-on is a rotationally symmetric spot: a disc blurred by the lens PSF. Every
step the camera applies afterwards -- exposure, a soft knee, the transfer (gamma) curve, the
clip at the white level -- is a function of the pixel value alone, so the recorded spot is
still ``g(|x - c|)`` for *some* radial profile ``g``, whatever the tone curve and however
much of the spot is clipped. :func:`radial_profile_centre` therefore fits the centre ``c``
together with an unknown profile ``g`` (a cubic B-spline in radius whose coefficients are
solved by linear least squares for every trial centre -- variable projection, Golub and
Pereyra 1973), minimising the pixel residuals over a disc window. No PSF, knee or
saturation level is assumed; the clipped plateau is simply a flat part of ``g``, and the
subpixel information comes from where the unclipped skirt pixels lie relative to the fitted
profile (the same information an edge-based circle fit uses, Heikkilä 2000 ch. 4 / Mulleti
and Seelamantula's ellipse fitting to edge points, but from all skirt pixels at once and
without a threshold or an interpolation of the edge crossing between pixels -- the linear
interpolation that biases half-level contours of small spots towards the pixel grid).

It is the radial-symmetry idea of Parthasarathy (2012) (the centre is the point about which
the image is most nearly radially symmetric) cast as a fit to the pixel values rather than
to gradient lines, so that flat, saturated pixels do no harm.

References
----------
- Golub, G. H. and Pereyra, V. (1973). The differentiation of pseudo-inverses and nonlinear
  least squares problems whose variables separate. SIAM J. Numer. Anal. 10(2), 413-432.
- Parthasarathy, R. (2012). Rapid, accurate particle tracking by calculation of radial
  symmetry centers. Nature Methods 9, 724-726.
- Heikkilä, J. (2000). Geometric camera calibration using circular control points. IEEE
  TPAMI 22(10), 1066-1077.
- Virtanen, P. et al. (2020). SciPy 1.0. Nature Methods 17, 261-272
  (``scipy.optimize.least_squares``, ``scipy.interpolate.BSpline.design_matrix``).

Examples
--------
A clipped Gaussian spot at (row 10.3, col 9.77) -- its pixel centroid is pulled to the grid:

>>> import numpy as np
>>> rr, cc = np.mgrid[0:21, 0:21]
>>> spot = np.minimum(1.0, 3.0 * np.exp(-((rr - 10.3) ** 2 + (cc - 9.77) ** 2) / (2 * 1.1**2)))
>>> row, col = radial_profile_centre(spot, (10.0, 10.0), 5.0)
>>> round(row, 2), round(col, 2)
(10.3, 9.77)
"""

from __future__ import annotations

import numpy as np

__all__ = ["radial_profile_centre"]


def _spline_knots(r_max: float, knot_px: float, k: int = 3) -> np.ndarray:
    n = max(2, int(np.ceil(r_max / knot_px)))
    inner = np.linspace(0.0, r_max, n + 1)
    return np.concatenate([np.full(k, inner[0]), inner, np.full(k, inner[-1])])


def radial_profile_centre(image: np.ndarray, start_rc, radius_px: float, valid: np.ndarray | None = None,
                          knot_px: float = 0.5, refits: int = 1) -> tuple[float, float]:
    """Centre ``(row, col)`` about which ``image`` is best described by a radial profile.

    Parameters
    ----------
    image : (M, N) ndarray of float
        Brightness (any monotonic or clipped tone curve).
    start_rc : (2,) sequence of float
        Initial centre (row, col), e.g. an intensity-weighted centroid; within about a pixel.
    radius_px : float
        Radius of the disc window (pixels) over which the profile is fitted: the spot's
        radius plus its PSF skirt.
    valid : (M, N) bool ndarray, optional
        Pixels that may enter the fit (e.g. excluding neighbouring spots).
    knot_px : float
        Knot spacing (pixels) of the cubic B-spline profile in radius.
    refits : int
        Times the window is re-centred on the estimate and the fit repeated.

    Returns
    -------
    (row, col) : tuple of float
        Pixel convention: the centre of ``image[0, 0]`` is (0, 0). The start is returned
        unchanged if the window holds too few pixels for the profile.

    References
    ----------
    Golub and Pereyra (1973); Parthasarathy (2012) -- see the module docstring.

    Examples
    --------
    >>> import numpy as np
    >>> rr, cc = np.mgrid[0:15, 0:15]
    >>> disc = ((rr - 7.25) ** 2 + (cc - 6.6) ** 2 <= 9).astype(float)   # a hard-edged disc
    >>> [round(v, 1) for v in radial_profile_centre(disc, (7, 7), 5.0)]
    [7.2, 6.6]
    """
    from scipy.interpolate import BSpline
    from scipy.optimize import least_squares

    img = np.asarray(image, float)
    ok = np.ones(img.shape, bool) if valid is None else np.asarray(valid, bool)
    rr, cc = np.mgrid[0:img.shape[0], 0:img.shape[1]]
    knots = _spline_knots(radius_px, knot_px)
    n_coef = len(knots) - 4
    centre = np.asarray(start_rc, float)

    for _ in range(refits + 1):
        sel = ok & (((rr - centre[0]) ** 2 + (cc - centre[1]) ** 2) <= radius_px**2)
        if sel.sum() < 2 * n_coef:
            return float(centre[0]), float(centre[1])
        y, r_px, c_px = img[sel], rr[sel].astype(float), cc[sel].astype(float)

        def residual(p):
            r = np.minimum(np.hypot(r_px - p[0], c_px - p[1]), radius_px)
            basis = BSpline.design_matrix(r, knots, 3).toarray()
            coef = np.linalg.lstsq(basis, y, rcond=None)[0]
            return basis @ coef - y

        fit = least_squares(residual, centre, diff_step=1e-4, x_scale=0.1, xtol=1e-6)
        if np.hypot(*(fit.x - centre)) > radius_px:   # ran off: keep the start
            return float(start_rc[0]), float(start_rc[1])
        centre = fit.x
    return float(centre[0]), float(centre[1])
