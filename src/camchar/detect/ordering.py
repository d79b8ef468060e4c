"""One labelling of board features for every view.

OpenCV's grid detectors return the features of a symmetric pattern in any of the orders the
pattern's symmetry allows (a 9 x 6 dot grid looks the same turned by 180 degrees), so that
feature 0 can be at either end of the board from one view to the next. This module puts
every detection into one canonical order, by these rules:

1. Only relabellings that are symmetries of the board's feature layout are considered
   (a 180-degree turn for rectangular grids, also 90-degree turns for square grids,
   none for an asymmetric circle grid with an odd number of rows).
2. The labelling must be right-handed as seen by the camera: going from board +x to
   board +y turns clockwise in the image (x right, y down), as when the printed side of
   the board faces the camera (board z pointing away from it). Mirror-image labellings
   are never chosen.
3. Chessboards whose corner squares differ in colour (``cols + rows`` odd, e.g. OpenCV's
   9 x 6 ``pattern.png``): feature 0 is the inner corner diagonally next to a **black**
   corner square. This is fixed to the board, so it holds for any roll.
4. Otherwise: the labelling whose board +x axis points most nearly along image +x
   (rows run left to right; feature 0 is then near the top-left for a roll within
   +/- 90 degrees).

Examples
--------
>>> import numpy as np
>>> from camchar.targets import Board
>>> b = Board("dots", 3, 2, 0.01)
>>> px = b.object_points()[:, :2] * 1000 + 50       # right-handed, +x along image +x
>>> bool(np.array_equal(canonical_order(b, px[::-1]), px))   # a 180-degree relabelling is undone
True
"""

from __future__ import annotations

import numpy as np

from camchar.targets import Board

__all__ = ["symmetry_permutations", "canonical_order", "affine_axes"]


def _is_isometry(a: np.ndarray, b: np.ndarray) -> bool:
    """True when ``b`` is ``a`` moved by a rotation or reflection (plus translation)."""
    a = a - a.mean(0)
    b = b - b.mean(0)
    u, _, vt = np.linalg.svd(a.T @ b)
    q = u @ vt
    scale = max(np.abs(a).max(), 1e-12)
    return bool(np.abs(a @ q - b).max() < 1e-9 * scale)


def symmetry_permutations(board: Board) -> list[np.ndarray]:
    """Index permutations ``P`` such that ``object_points[P]`` is congruent to ``object_points``.

    Returns
    -------
    perms : list of (N,) int ndarrays
        Always starts with the identity.
    """
    idx = np.arange(board.n_points).reshape(board.rows, board.cols)
    cands = [idx, idx[::-1, ::-1], idx[:, ::-1], idx[::-1, :]]
    if board.rows == board.cols:
        t = idx.T
        cands += [t, t[::-1, :], t[:, ::-1], t[::-1, ::-1]]
    obj = board.object_points()[:, :2]
    out = []
    for c in cands:
        p = c.ravel()
        if _is_isometry(obj, obj[p]) and not any(np.array_equal(p, q) for q in out):
            out.append(p)
    return out


def affine_axes(board: Board, pixels: np.ndarray) -> np.ndarray:
    """``(2, 2)`` linear part of the least-squares affine map board (x, y) -> pixels."""
    obj = board.object_points()[:, :2]
    X = np.column_stack([obj, np.ones(len(obj))])
    coef, *_ = np.linalg.lstsq(X, pixels, rcond=None)
    return coef[:2].T  # columns: image direction of board +x, of board +y


def _corner_square_darkness(image: np.ndarray, board: Board, px: np.ndarray) -> float:
    """Mean grey level at the centre of the corner square diagonally outside feature 0."""
    g = px.reshape(board.rows, board.cols, 2)
    p = g[0, 0] - 0.5 * (g[1, 1] - g[0, 0])
    h, w = image.shape[:2]
    c, r = int(round(p[0])), int(round(p[1]))
    if not (1 <= c < w - 1 and 1 <= r < h - 1):
        return np.nan
    return float(image[r - 1:r + 2, c - 1:c + 2].mean())


def canonical_order(board: Board, pixels: np.ndarray, image: np.ndarray | None = None) -> np.ndarray:
    """Reorder a full-grid detection into the canonical labelling (see module docstring).

    Parameters
    ----------
    board : Board
    pixels : (N, 2) ndarray
        Features of a complete grid in some row-major order of the detector.
    image : (H, W) ndarray, optional
        The grey image; needed for the colour rule of chessboards.

    Returns
    -------
    pixels : (N, 2) ndarray
        ``pixels[i]`` is feature ``i`` of ``board.object_points()``.
    """
    pixels = np.asarray(pixels, dtype=float).reshape(-1, 2)
    cands = []
    for p in symmetry_permutations(board):
        q = pixels[p]
        A = affine_axes(board, q)
        if np.linalg.det(A) > 0:
            cands.append(q)
    if not cands:  # a mirror-image view (board seen from behind): keep the detector's order
        return pixels
    if len(cands) == 1:
        return cands[0]
    if board.pattern == "chessboard" and (board.cols + board.rows) % 2 == 1 and image is not None:
        dark = [_corner_square_darkness(image, board, q) for q in cands]
        if np.all(np.isfinite(dark)):
            return cands[int(np.argmin(dark))]

    def along_x(q):
        a = affine_axes(board, q)[:, 0]
        return a[0] / (np.linalg.norm(a) + 1e-300)

    return max(cands, key=along_x)
