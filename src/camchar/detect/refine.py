"""Subpixel refinement of chessboard corners and dot centres.

* Corners - ``"symmetric"``: an X-junction of a chessboard is point-symmetric about the
  corner, ``I(c + d) = I(c - d)``, to first order even under perspective and lens
  distortion (locally affine). The corner ``c`` minimises the weighted sum of
  ``(I(c + d) - I(c - d))^2`` over a small disc of offsets ``d``, with ``I`` the
  cubic-spline interpolant of the image (exact derivatives); solved by Gauss-Newton for
  all corners at once. On synthetic eyecam images it brings OpenCV's corners from about
  0.08-0.1 px to about 0.035 px median error (see ``benchmarks/bench_detect.py``).
* Dots - ``"centroid"``: intensity-weighted centroid of the dot's darkness
  ``clip((1 - I / B) / (1 - ink / B), 0, 1)`` (``B``: a plane fitted to the background
  ring, so vignetting does not pull the centroid) in a window that is a disc of
  0.48 feature spacings *on the board*, mapped into the image by the local affine map of
  the grid (so tilted, foreshortened dots stay inside their window); iterated with the
  window re-centred. This measures the centroid of the imaged dot, which is not the image
  of the dot's centre (Heikkilä and Silvén): compare it with ``centroid_pixels`` of
  synthetic truth. ``"ellipse"``: centre of ``cv2.fitEllipse`` on the half-level contour of
  the 4x-upsampled window.

References
----------
- Heikkilä, J. and Silvén, O. (1997). A four-step camera calibration procedure with implicit
  image correction. CVPR 1997 (circular control points: centroid of the projected ellipse).
- Heikkilä, J. (2000). Geometric camera calibration using circular control points.
  IEEE TPAMI 22(10), 1066-1077.
- Placht, S. et al. (2014). ROCHADE: robust checkerboard advanced detection for camera
  calibration. ECCV 2014 (point symmetry of X-corners for subpixel refinement).
- Förstner, W. and Gülch, E. (1987). A fast operator for detection and precise location of
  distinct points, corners and centres of circular features (OpenCV's ``cornerSubPix``).
- Unser, M. (1999). Splines: a perfect fit for signal and image processing. IEEE Signal
  Processing Magazine 16(6), 22-38 (cubic B-spline prefilter and interpolation).

Examples
--------
>>> import numpy as np
>>> yy, xx = np.mgrid[0:40, 0:40].astype(float)
>>> c0 = np.array([20.3, 18.6])
>>> img = 120 + 80 * np.tanh(xx - c0[0]) * np.tanh(yy - c0[1])   # a smooth X-corner
>>> r = refine_corners_symmetric(img, np.array([[20.0, 19.0]]), radius_px=np.array([5.0]))
>>> bool(np.abs(r[0] - c0).max() < 0.01)
True
"""

from __future__ import annotations

import cv2
import numpy as np

from camchar.detect.quantiles import quantile
from camchar.targets import Board

__all__ = ["refine_corners_symmetric", "refine_dots_centroid", "refine_dots_ellipse", "CORNER_REFINERS",
           "DOT_REFINERS", "neighbour_spacing_px"]


def neighbour_spacing_px(board: Board, pixels: np.ndarray) -> np.ndarray:
    """``(N,)`` smallest image distance from each grid feature to a grid neighbour."""
    g = np.asarray(pixels, dtype=float).reshape(board.rows, board.cols, 2)
    d = np.full((board.rows, board.cols), np.inf)
    dx = np.linalg.norm(np.diff(g, axis=1), axis=-1)
    dy = np.linalg.norm(np.diff(g, axis=0), axis=-1)
    d[:, :-1] = np.minimum(d[:, :-1], dx)
    d[:, 1:] = np.minimum(d[:, 1:], dx)
    d[:-1, :] = np.minimum(d[:-1, :], dy)
    d[1:, :] = np.minimum(d[1:, :], dy)
    return d.ravel()


#: Cubic B-spline prefilter as a symmetric FIR filter: the inverse of the sampled B-spline
#: ``(1, 4, 1) / 6`` is ``sqrt(3) z^|k|`` with ``z = sqrt(3) - 2`` (Unser 1999); cut at
#: ``|k| = 10`` (``|z|^11 < 6e-7``).
_Z = np.sqrt(3.0) - 2.0
_PREFILTER = np.sqrt(3.0) * _Z ** np.abs(np.arange(-10, 11))


def _spline_coefficients(img: np.ndarray) -> np.ndarray:
    """Cubic B-spline coefficients of ``img`` (mirror boundary), by OpenCV's separable filter.

    In single precision (OpenCV's vectorised path; a relative error of 1e-7 on grey levels
    moves a refined corner by far less than 1e-4 px)."""
    k = _PREFILTER.astype(np.float32)
    return cv2.sepFilter2D(img.astype(np.float32), cv2.CV_32F, k, k, borderType=cv2.BORDER_REFLECT_101)


def _bspline_weights(f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(..., 4)`` cubic B-spline weights of the taps at -1, 0, 1, 2 for the fractional
    position ``f``, and their derivatives with respect to ``f``."""
    f = f[..., None]
    g = 1 - f
    w = np.concatenate([g**3, 3 * f**3 - 6 * f**2 + 4, -3 * f**3 + 3 * f**2 + 3 * f + 1, f**3], -1) / 6
    dw = np.concatenate([-3 * g**2, 9 * f**2 - 12 * f, -9 * f**2 + 6 * f + 3, 3 * f**2], -1) / 6
    return w, dw


def _tap_matrices(w: np.ndarray, r: int) -> np.ndarray:
    """``(N, S, n)`` banded matrices with the 4-tap weights ``w`` ``(N, 4)``: column ``b`` holds
    tap ``i`` in row ``b + i`` (``S = 2r + 4`` samples, ``n = 2r + 1`` outputs)."""
    n, s = 2 * r + 1, 2 * r + 4
    shift = np.zeros((4, s, n), w.dtype)
    for i in range(4):
        shift[i, np.arange(n) + i, np.arange(n)] = 1.0
    return (w @ shift.reshape(4, -1)).reshape(len(w), s, n)


def _symmetric_grid(coef: np.ndarray, c: np.ndarray, r: int):
    """The spline with coefficients ``coef`` at ``c + d`` for every integer offset ``d`` in ``[-r, r]^2``,
    with its derivatives with respect to ``c``: three ``(N, 2r+1, 2r+1)`` arrays.

    All points ``c + d`` (and ``c - d``) share the fractional part of ``c``, so one set of
    separable 4-tap weights per corner serves the whole window: a gather and batched matrix
    products with the taps as banded ``(S, 2r+1)`` matrices (and their derivatives)
    instead of a general interpolation per sample."""
    ic = np.floor(c).astype(int)
    f = c - ic
    k = np.arange(-r - 1, r + 3)
    rows = np.clip(ic[:, 1, None] + k, 0, coef.shape[0] - 1)
    cols = np.clip(ic[:, 0, None] + k, 0, coef.shape[1] - 1)
    patch = coef[rows[:, :, None], cols[:, None, :]]  # (N, S, S), nearest-edge outside
    n, m = 2 * r + 1, len(c)
    w, dw = _bspline_weights(f)  # (N, 2, 4): x then y
    t = _tap_matrices(np.concatenate([w[:, 0], dw[:, 0], w[:, 1], dw[:, 1]]).astype(coef.dtype), r)
    tx = np.concatenate([t[:m], t[m:2 * m]], axis=2)  # (N, S, 2n): [values | d/dx]
    h = patch @ tx
    out = t[2 * m:3 * m].transpose(0, 2, 1) @ h  # (N, n, 2n): [g | dg/dx]
    gdy = t[3 * m:].transpose(0, 2, 1) @ h[:, :, :n]
    return out[:, :, :n], out[:, :, n:], gdy


def refine_corners_symmetric(image: np.ndarray, corners: np.ndarray, radius_px: np.ndarray | float = 4.0,
                             iters: int = 10, tol_px: float = 1e-3) -> np.ndarray:
    """Refine X-corners by point symmetry (see module docstring).

    Parameters
    ----------
    image : (H, W) ndarray
        Grey image.
    corners : (N, 2) ndarray
        Starting positions ``(col, row)``, within about a pixel.
    radius_px : float or (N,) ndarray
        Radius of the symmetric window per corner (about a third of the square size).
    iters : int
        Gauss-Newton iterations at most.
    tol_px : float
        A corner whose step falls below this (in both coordinates) is done: the steps shrink
        about tenfold per iteration, so it is then within about a tenth of ``tol_px`` of the
        optimum, far below the corner's error against truth.

    Returns
    -------
    corners : (N, 2) ndarray
        Refined positions; a corner whose refinement fails or moves by more than 1.5 px
        keeps its starting position.

    References
    ----------
    - Placht, S. et al. (2014). ROCHADE. ECCV 2014.
    """
    c0 = np.asarray(corners, dtype=float).reshape(-1, 2)
    n = len(c0)
    rad = np.broadcast_to(np.asarray(radius_px, dtype=float), (n,))
    rmax = float(np.max(rad)) if n else 0.0
    if n == 0:
        return c0.copy()
    r = int(np.ceil(rmax))
    # spline coefficients of the board's bounding box only
    img = np.asarray(image)
    pad = r + 12
    x0 = int(max(0, np.floor(c0[:, 0].min()) - pad))
    y0 = int(max(0, np.floor(c0[:, 1].min()) - pad))
    x1 = int(min(img.shape[1], np.ceil(c0[:, 0].max()) + pad + 1))
    y1 = int(min(img.shape[0], np.ceil(c0[:, 1].max()) + pad + 1))
    coef = _spline_coefficients(img[y0:y1, x0:x1])
    origin = np.array([x0, y0], dtype=float)
    dy, dx = np.mgrid[-r:r + 1, -r:r + 1]
    half = (dy > 0) | ((dy == 0) & (dx > 0))  # each pair (d, -d) once
    dxh, dyh = dx[half], dy[half]
    dist2 = (dxh**2 + dyh**2).astype(float)
    wgt = np.where(dist2[None, :] <= rad[:, None] ** 2,
                   np.exp(-dist2[None, :] / (2 * (rad[:, None] / 1.5) ** 2)), 0.0)
    plus, minus = (r + dyh, r + dxh), (r - dyh, r - dxh)
    c = c0 - origin
    ok = np.ones(n, bool)
    active = np.arange(n)  # corners still moving: a converged corner is not evaluated again
    for it in range(iters):
        ca, wa = c[active], wgt[active]
        g, gdx, gdy = _symmetric_grid(coef, ca, r)
        res = g[:, plus[0], plus[1]] - g[:, minus[0], minus[1]]
        jx = gdx[:, plus[0], plus[1]] - gdx[:, minus[0], minus[1]]
        jy = gdy[:, plus[0], plus[1]] - gdy[:, minus[0], minus[1]]
        wjx, wjy = wa * jx, wa * jy
        a00, a01, a11 = (wjx * jx).sum(1), (wjx * jy).sum(1), (wjy * jy).sum(1)
        b0, b1 = (wjx * res).sum(1), (wjy * res).sum(1)
        det = a00 * a11 - a01 * a01
        good = np.abs(det) > 1e-12 * np.maximum(1.0, np.maximum(np.abs(a00), np.maximum(np.abs(a01), np.abs(a11)))) ** 2
        safe = np.where(good, det, 1.0)
        step = np.where(good[:, None], np.stack([a11 * b0 - a01 * b1, -a01 * b0 + a00 * b1], axis=1) / safe[:, None],
                        0.0)
        step = np.clip(step, -0.5, 0.5)
        ok[active] &= good
        c[active] = ca - step
        active = active[good & (np.abs(step).max(axis=1) >= tol_px)]
        if not len(active):
            break
    c = c + origin
    bad = ~ok | (np.linalg.norm(c - c0, axis=1) > 1.5) | ~np.all(np.isfinite(c), axis=1)
    c[bad] = c0[bad]
    return c


def _local_affine(board: Board, pixels: np.ndarray) -> np.ndarray:
    """``(N, 2, 2)`` image displacement per board metre around each feature (local fit).

    The least-squares affine map of each feature's 3 x 3 grid neighbourhood (cut at the
    grid's edges), for all features at once by the normal equations."""
    obj = board.object_points()[:, :2]
    g = np.arange(board.n_points).reshape(board.rows, board.cols)
    r, c = np.divmod(np.arange(board.n_points), board.cols)
    dr, dc = np.divmod(np.arange(9), 3)
    rr, cc = r[:, None] + dr - 1, c[:, None] + dc - 1  # (N, 9)
    valid = (rr >= 0) & (rr < board.rows) & (cc >= 0) & (cc < board.cols)
    nb = g[np.clip(rr, 0, board.rows - 1), np.clip(cc, 0, board.cols - 1)]
    X = np.concatenate([obj[nb] - obj[:, None], np.ones(nb.shape + (1,))], axis=-1) * valid[..., None]
    Y = (pixels[nb] - pixels[:, None]) * valid[..., None]
    coef = np.linalg.solve(np.einsum("nki,nkj->nij", X, X), np.einsum("nki,nkj->nij", X, Y))  # (N, 3, 2)
    return coef[:, :2].transpose(0, 2, 1)


def _dot_windows(board: Board, pixels: np.ndarray):
    """Per dot: affine map, window radius (board m), dot radius (board m)."""
    s = float(board.spacing_m)
    d_min = s * (np.sqrt(2) if board.pattern == "acircles" else 1.0)
    return _local_affine(board, pixels), 0.48 * d_min, board.dot_diameter / 2


def refine_dots_centroid(image: np.ndarray, board: Board, pixels: np.ndarray, iters: int = 3) -> np.ndarray:
    """Darkness-weighted centroids of the dots of a full grid (see module docstring).

    All dots at once: each dot's window is cut from a common square patch around it (the
    window's own pixels are those within its disc on the board, wherever the patch extends).

    Parameters
    ----------
    image : (H, W) ndarray
        Grey image, dark dots on a light board.
    board : Board
    pixels : (N, 2) ndarray
        Approximate dot centres in board order.
    iters : int
        Window re-centring passes.

    Returns
    -------
    centroids : (N, 2) ndarray

    References
    ----------
    - Heikkilä, J. and Silvén, O. (1997). CVPR 1997.
    """
    # single precision over the windows (half the memory traffic): every per-pixel quantity is
    # an offset from the dot's centre, so the sums keep far better than 1e-4 px
    img = np.asarray(image, dtype=np.float32)
    H, W = img.shape
    pix = np.asarray(pixels, dtype=float).reshape(-1, 2)
    A, win_m, dot_m = _dot_windows(board, pix)
    det = A[:, 0, 0] * A[:, 1, 1] - A[:, 0, 1] * A[:, 1, 0]
    active = np.flatnonzero(np.isfinite(det) & (np.abs(det) > 0))
    Ainv = np.zeros_like(A)
    Ainv[active] = np.linalg.inv(A[active])
    ext = np.abs(A).sum(axis=2) * win_m  # (N, 2) bounding half-extent in px
    half = int(np.ceil(np.nanmax(ext[active]))) + 2 if len(active) else 0
    k = np.arange(-half, half + 1)
    c = pix.copy()
    for _ in range(iters):
        if not len(active):
            break
        ca, ea = c[active], ext[active]
        lo, hi = np.floor(ca - ea).astype(int), np.ceil(ca + ea).astype(int)
        inside = (lo[:, 0] >= 0) & (lo[:, 1] >= 0) & (hi[:, 0] < W) & (hi[:, 1] < H)
        active, ca = active[inside], ca[inside]
        if not len(active):
            break
        base = np.floor(ca).astype(int)
        xs = base[:, 0, None] + k  # (M, S)
        ys = base[:, 1, None] + k
        patch = img[np.clip(ys, 0, H - 1)[:, :, None], np.clip(xs, 0, W - 1)[:, None, :]]  # (M, S, S)
        ox = (xs - ca[:, 0, None]).astype(np.float32)[:, None, :]  # offsets from the centre, x along the last axis
        oy = (ys - ca[:, 1, None]).astype(np.float32)[:, :, None]
        ai = Ainv[active].astype(np.float32)
        bx = ai[:, 0, 0, None, None] * ox + ai[:, 0, 1, None, None] * oy  # board metres
        by = ai[:, 1, 0, None, None] * ox + ai[:, 1, 1, None, None] * oy
        rb = np.sqrt(bx * bx + by * by)
        win = rb <= win_m
        ring = (rb > 1.35 * dot_m) & win
        core = rb < 0.5 * dot_m
        nring, ncore = ring.sum(axis=(1, 2)), core.sum(axis=(1, 2))
        ok = (nring >= 4) & (ncore >= 1)
        # background as a plane through the ring (vignetting and uneven light), by the normal
        # equations of the least-squares fit, and darkness relative to it
        oxb, oyb = np.broadcast_to(ox, patch.shape), np.broadcast_to(oy, patch.shape)
        rx, ry, rp = ring * oxb, ring * oyb, ring * patch
        sums = [(rx * oxb), (rx * oyb), rx, (ry * oyb), ry, ring, rx * patch, ry * patch, rp]
        sxx, sxy, sx, syy, sy, s1, sxp, syp, sp = (v.sum(axis=(1, 2)) for v in sums)
        G = np.stack([np.stack([sxx, sxy, sx], -1), np.stack([sxy, syy, sy], -1), np.stack([sx, sy, s1], -1)], 1)
        h = np.stack([sxp, syp, sp], -1)
        ok &= np.abs(np.linalg.det(G)) > 1e-9
        plane = np.zeros((len(active), 3))
        plane[ok] = np.linalg.solve(G[ok], h[ok][..., None])[..., 0]
        bgmap = plane[:, 0, None, None] * oxb + plane[:, 1, None, None] * oyb + plane[:, 2, None, None]
        rel = np.where(core, patch / np.where(core, bgmap, 1.0), np.inf).reshape(len(active), -1)
        rel.sort(axis=1)
        q = 0.1 * (np.maximum(ncore, 1) - 1)  # numpy's linear percentile of the core's values
        i0 = np.floor(q).astype(int)
        frac = q - i0
        v0 = rel[np.arange(len(active)), i0]
        v1 = rel[np.arange(len(active)), np.minimum(i0 + 1, rel.shape[1] - 1)]
        ink_rel = np.where(frac > 0, v0 + frac * (v1 - v0), v0)
        ok &= (1 - ink_rel > 0) & ~(plane[:, 2] - ink_rel * plane[:, 2] < 5)
        safe_bg = np.where(win, bgmap, 1.0)
        wgt = np.where(win, np.clip((1 - patch / safe_bg) / np.where(ok, 1 - ink_rel, 1.0)[:, None, None], 0.0, 1.0),
                       0.0)
        tot = wgt.sum(axis=(1, 2))
        ok &= tot > 0
        tot = np.where(ok, tot, 1.0)
        cx = ca[:, 0] + (wgt * oxb).sum(axis=(1, 2), dtype=np.float64) / tot
        cy = ca[:, 1] + (wgt * oyb).sum(axis=(1, 2), dtype=np.float64) / tot
        c[active[ok]] = np.stack([cx, cy], axis=1)[ok]
        active = active[ok]
    out = pix.copy()
    moved = np.linalg.norm(c - pix, axis=1) < 0.5 * dot_m * np.linalg.norm(A, 2, axis=(1, 2))
    out[moved] = c[moved]
    return out


def refine_dots_ellipse(image: np.ndarray, board: Board, pixels: np.ndarray, upsample: int = 4) -> np.ndarray:
    """Centres of ellipses fitted to the half-level contour of each dot.

    References
    ----------
    - Heikkilä, J. (2000). IEEE TPAMI 22(10) (ellipse centres of circular targets).
    """
    img = np.asarray(image, dtype=np.float32)
    H, W = img.shape
    pix = np.asarray(pixels, dtype=float).reshape(-1, 2)
    A, win_m, dot_m = _dot_windows(board, pix)
    out = pix.copy()
    for i in range(len(pix)):
        ext = np.abs(A[i]).sum(axis=1) * win_m
        c0, c1 = int(np.floor(pix[i, 0] - ext[0])), int(np.ceil(pix[i, 0] + ext[0]))
        r0, r1 = int(np.floor(pix[i, 1] - ext[1])), int(np.ceil(pix[i, 1] + ext[1]))
        if c0 < 0 or r0 < 0 or c1 >= W or r1 >= H:
            continue
        patch = img[r0:r1 + 1, c0:c1 + 1].copy()
        yy, xx = np.mgrid[r0:r1 + 1, c0:c1 + 1]
        rb = np.linalg.norm(np.stack([xx - pix[i, 0], yy - pix[i, 1]], -1) @ np.linalg.inv(A[i]).T, axis=-1)
        inside = rb <= win_m
        if inside.sum() < 9:
            continue
        hi, lo = quantile(patch[inside], 0.95), quantile(patch[inside], 0.02)
        patch[~inside] = hi  # neighbouring dots outside the window are not seen
        big = cv2.resize(patch, None, fx=upsample, fy=upsample, interpolation=cv2.INTER_CUBIC)
        mask = (big < 0.5 * (hi + lo)).astype(np.uint8)
        contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        if not contours:
            continue
        cnt = max(contours, key=cv2.contourArea)
        if len(cnt) < 6:
            continue
        (ex, ey), _, _ = cv2.fitEllipse(cnt.astype(np.float32))
        # upsampled pixel k covers original [k/u - 0.5, (k+1)/u - 0.5): centre at (k + 0.5)/u - 0.5
        c = np.array([c0 + (ex + 0.5) / upsample - 0.5, r0 + (ey + 0.5) / upsample - 0.5])
        dot_px = dot_m * np.linalg.norm(A[i], 2)
        if np.linalg.norm(c - pix[i]) < 0.5 * dot_px:
            out[i] = c
    return out


#: name -> refiner(image, corners, radius_px)
CORNER_REFINERS = {"symmetric": refine_corners_symmetric}
#: name -> refiner(image, board, pixels)
DOT_REFINERS = {"centroid": refine_dots_centroid, "ellipse": refine_dots_ellipse}
