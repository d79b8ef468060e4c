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

Rule 4 cannot be decided from one image when board +x runs nearly vertically in the image
(a roll near +/- 90 degrees): the candidates' x components are then nearly equal and
opposite. :func:`order_with_info` reports that case (``ambiguous`` with a reason) so
detectors can flag the view ("ambiguous orientation") instead of silently returning an order
that may be the other one. For calibrating intrinsics either labelling is self-consistent
(it is the same board seen in a pose turned 180 degrees about its normal).

Detectors of symmetric grids (``cv2.findCirclesGrid``) can also return a corrupt grid on
strongly foreshortened views (duplicated centres, a sheared labelling); no relabelling
fixes that, so :func:`grid_inconsistency` checks the grid's geometry first.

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

from functools import lru_cache

import numpy as np

from camchar.targets import Board

__all__ = ["symmetry_permutations", "canonical_order", "order_with_info", "affine_axes",
           "grid_inconsistency", "AMBIGUOUS_ALONG_X"]

#: Rule 4 is called ambiguous when the chosen labelling's board +x has an image-x component
#: (cosine to image +x) below this: within ~10 degrees of vertical.
AMBIGUOUS_ALONG_X = 0.17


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
        Always starts with the identity (read-only arrays, shared between calls).
    """
    return list(_permutations(board.pattern, int(board.cols), int(board.rows)))


@lru_cache(maxsize=32)
def _permutations(pattern: str, cols: int, rows: int) -> tuple[np.ndarray, ...]:
    board = Board(pattern, cols, rows, 1.0)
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
            p.setflags(write=False)
            out.append(p)
    return tuple(out)


@lru_cache(maxsize=32)
def _affine_solver(pattern: str, cols: int, rows: int, spacing_m: float) -> np.ndarray:
    """``(3, N)`` pseudo-inverse of the design matrix ``[x, y, 1]`` of the board's features."""
    obj = Board(pattern, cols, rows, spacing_m).object_points()[:, :2]
    pinv = np.linalg.pinv(np.column_stack([obj, np.ones(len(obj))]))
    pinv.setflags(write=False)
    return pinv


def affine_axes(board: Board, pixels: np.ndarray) -> np.ndarray:
    """``(2, 2)`` linear part of the least-squares affine map board (x, y) -> pixels."""
    coef = _affine_solver(board.pattern, int(board.cols), int(board.rows), float(board.spacing_m)) @ pixels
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


def _lines(board: Board, g: np.ndarray) -> list[np.ndarray]:
    """Triples of equally spaced, collinear board features as ``(3, K, 2)`` arrays of ``g``."""
    # acircles: a column zigzags, rows two apart line up
    k = 2 if board.pattern == "acircles" else 1
    out = []
    if board.cols >= 3:
        out.append(np.stack([g[:, :-2], g[:, 1:-1], g[:, 2:]]).reshape(3, -1, g.shape[-1]))
    if board.rows >= 2 * k + 1:
        out.append(np.stack([g[:-2 * k], g[k:-k], g[2 * k:]]).reshape(3, -1, g.shape[-1]))
    return out


def grid_inconsistency(board: Board, pixels: np.ndarray, max_turn_deg: float = 35.0,
                       max_step_ratio: float = 2.5) -> str:
    """Why ``pixels`` cannot be an image of the board's grid, or ``""`` when it can.

    Along every row and column of the board, consecutive steps between neighbouring
    features must keep their direction (turn below ``max_turn_deg``) and length (ratio
    below ``max_step_ratio``): perspective and lens distortion change them gradually.
    Duplicated or swapped features break this.

    Parameters
    ----------
    board : Board
    pixels : (N, 2) ndarray
        Features in the board's row-major order.

    Returns
    -------
    reason : str

    Examples
    --------
    >>> b = Board("dots", 3, 3, 0.01)
    >>> px = b.object_points()[:, :2] * 1000
    >>> grid_inconsistency(b, px)
    ''
    >>> px[4] = px[5]                   # a centre reported twice
    >>> grid_inconsistency(b, px)
    'grid features repeated or out of order (step turns or changes length along a row or column)'
    """
    g = np.asarray(pixels, dtype=float).reshape(board.rows, board.cols, 2)
    cos_min = np.cos(np.radians(max_turn_deg))
    for p0, p1, p2 in _lines(board, g):
        a, b = p1 - p0, p2 - p1
        la, lb = np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1)
        if np.any(la < 1e-6) or np.any(lb < 1e-6):
            return "grid features repeated or out of order (step turns or changes length along a row or column)"
        ratio = np.maximum(la / lb, lb / la)
        cos = np.einsum("ij,ij->i", a, b) / (la * lb)
        if np.any(ratio > max_step_ratio) or np.any(cos < cos_min):
            return "grid features repeated or out of order (step turns or changes length along a row or column)"
    return ""


def canonical_order(board: Board, pixels: np.ndarray, image: np.ndarray | None = None) -> np.ndarray:
    """Reorder a full-grid detection into the canonical labelling (see module docstring).

    As :func:`order_with_info`, without the information.
    """
    return order_with_info(board, pixels, image)[0]


def order_with_info(board: Board, pixels: np.ndarray,
                    image: np.ndarray | None = None) -> tuple[np.ndarray, dict]:
    """Reorder a full-grid detection into the canonical labelling, saying how it was decided.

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
    info : dict
        ``rule`` (``"unique"``, ``"mirror"``, ``"colour"`` or ``"along-x"``), ``along_x``
        (cosine between the chosen board +x and image +x, rule 4 only) and ``ambiguous``:
        a reason string when rule 4 could not tell the candidates apart, else ``""``.

    Examples
    --------
    >>> b = Board("dots", 3, 2, 0.01)
    >>> px = b.object_points()[:, :2] @ [[0, 1], [-1, 0]] * 1000 + 50   # +x along image +y
    >>> order_with_info(b, px)[1]["ambiguous"]
    'ambiguous orientation: board +x within 10 degrees of image vertical (|cos| = 0.00)'
    """
    pixels = np.asarray(pixels, dtype=float).reshape(-1, 2)
    cands = []
    for p in symmetry_permutations(board):
        q = pixels[p]
        A = affine_axes(board, q)
        if np.linalg.det(A) > 0:
            cands.append(q)
    if not cands:  # a mirror-image view (board seen from behind): keep the detector's order
        return pixels, {"rule": "mirror", "ambiguous": ""}
    if len(cands) == 1:
        return cands[0], {"rule": "unique", "ambiguous": ""}
    if board.pattern == "chessboard" and (board.cols + board.rows) % 2 == 1 and image is not None:
        dark = [_corner_square_darkness(image, board, q) for q in cands]
        if np.all(np.isfinite(dark)):
            return cands[int(np.argmin(dark))], {"rule": "colour", "ambiguous": ""}

    def along_x(q):
        a = affine_axes(board, q)[:, 0]
        return a[0] / (np.linalg.norm(a) + 1e-300)

    scores = [along_x(q) for q in cands]
    best = int(np.argmax(scores))
    ambiguous = ""
    if scores[best] < AMBIGUOUS_ALONG_X:
        ambiguous = (f"ambiguous orientation: board +x within 10 degrees of image vertical "
                     f"(|cos| = {abs(scores[best]):.2f})")
    return cands[best], {"rule": "along-x", "along_x": float(scores[best]), "ambiguous": ambiguous}
