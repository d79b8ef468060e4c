"""Where in the image is the chessboard? A cheap region of interest for the corner detectors.

OpenCV's chessboard detectors spend their time on the whole image, and most of it when they
fail: both take longer to give up than to find a board, the classic ``findChessboardCorners``
far longer. On a crop around the board both have less image to search, and
the classic detector finds small, steep boards there that it misses in the full frame.

:func:`locate_chessboard` finds the X-junctions of a chessboard as saddle points of the
image: where the Hessian determinant ``Ixx Iyy - Ixy^2`` is strongly negative (an edge has
a rank-one Hessian, a blob a positive determinant; only a junction of four alternating
quadrants gives a large negative one, and its strength does not depend on the square size).
The response is computed at half resolution, its local maxima are linked to neighbours
no farther than 1.8 times their own fourth-nearest-neighbour distance (a lattice point's four
neighbours, not its diagonals twice over), and the linked group whose size is nearest the
board's corner count gives the box. A scene with no such group (no board, or a busy
background) returns ``None``, and the caller searches the whole image as before.

References
----------
- Lucchese, L. and Mitra, S. K. (2002). Using saddle points for subpixel feature detection in
  camera calibration targets. APCCAS 2002.
- Bennett, S. and Lasenby, J. (2014). ChESS - Quick and robust detection of chess-board
  features. Computer Vision and Image Understanding 118, 197-210.

Examples
--------
>>> import numpy as np, cv2
>>> img = np.full((480, 640), 200, np.uint8)
>>> for r in range(7):
...     for c in range(10):
...         if (r + c) % 2 == 0:
...             img[250 + 18 * r:268 + 18 * r, 330 + 18 * c:348 + 18 * c] = 40
>>> box = locate_chessboard(cv2.GaussianBlur(img, (0, 0), 1.0), 9 * 6)
>>> x0, y0, x1, y1 = box
>>> bool(x0 <= 348 and y0 <= 268 and x1 >= 492 and y1 >= 358), bool((x1 - x0) * (y1 - y0) < 0.2 * 640 * 480)
(True, True)
"""

from __future__ import annotations

from typing import NamedTuple

import cv2
import numpy as np

from camchar.detect.quantiles import median

__all__ = ["Region", "board_regions", "chessboard_regions", "locate_chessboard", "saddle_points"]


def saddle_points(gray: np.ndarray, max_points: int, sigma_px: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Strongest saddle points of ``gray`` at half resolution.

    Parameters
    ----------
    gray : (H, W) uint8 ndarray
    max_points : int
        Keep at most this many, strongest first.
    sigma_px : float
        Gaussian smoothing at half resolution before the second derivatives.

    Returns
    -------
    points : (K, 2) ndarray
        Full-resolution pixel positions (x, y) of the local maxima of ``Ixy^2 - Ixx Iyy``.
    strength : (K,) ndarray
    """
    h = cv2.GaussianBlur(cv2.pyrDown(gray).astype(np.float32), (0, 0), sigma_px)
    ixx = cv2.Sobel(h, cv2.CV_32F, 2, 0, ksize=3)
    iyy = cv2.Sobel(h, cv2.CV_32F, 0, 2, ksize=3)
    r = cv2.Sobel(h, cv2.CV_32F, 1, 1, ksize=3)
    # r = Ixy^2 - Ixx Iyy, in place (images the size of the frame: no temporaries)
    np.multiply(r, r, out=r)
    np.multiply(ixx, iyy, out=ixx)
    np.subtract(r, ixx, out=r)
    peak = cv2.bitwise_and(cv2.compare(r, cv2.dilate(r, np.ones((5, 5), np.uint8)), cv2.CMP_EQ),
                           cv2.compare(r, 0.0, cv2.CMP_GT))
    nz = cv2.findNonZero(peak)  # row-major, as np.nonzero
    if nz is None:
        return np.zeros((0, 2)), np.zeros(0, np.float32)
    xs, ys = nz.reshape(-1, 2).T
    v = r[ys, xs]
    keep = np.argsort(v)[::-1][:max_points]
    return np.stack([2.0 * xs[keep] + 0.5, 2.0 * ys[keep] + 0.5], axis=1), v[keep]


def _overlap(a, b) -> float:
    """Fraction of box ``a`` inside box ``b``."""
    w = min(a[2], b[2]) - max(a[0], b[0])
    h = min(a[3], b[3]) - max(a[1], b[1])
    return max(w, 0) * max(h, 0) / max((a[2] - a[0]) * (a[3] - a[1]), 1)


def _components(adj: np.ndarray) -> np.ndarray:
    """Connected components of a symmetric boolean adjacency matrix, labelled 0, 1, ... in the
    order of each component's lowest index (see :func:`_components_of_edges`)."""
    return _components_of_edges(len(adj), *np.nonzero(adj))


def _components_of_edges(n: int, ei: np.ndarray, ej: np.ndarray) -> np.ndarray:
    """Connected components of ``n`` nodes joined by the edges ``ei[k] - ej[k]`` (both
    directions listed), labelled 0, 1, ... in the order of each component's lowest index.

    Tree hooking with pointer jumping (Shiloach and Vishkin 1982, J. Algorithms 3, 57-67):
    each edge between two trees hooks the higher root under the lower, then every node jumps
    to its root; a handful of vectorised rounds instead of a search from every node."""
    parent = np.arange(n)
    while True:
        li, lj = parent[ei], parent[ej]
        m = li > lj
        if not m.any():
            break
        np.minimum.at(parent, li[m], lj[m])
        while True:  # pointer jumping until every node points at its root
            up = parent[parent]
            if np.array_equal(up, parent):
                break
            parent = up
    return np.unique(parent, return_inverse=True)[1].reshape(-1)


def _distances(pts: np.ndarray) -> np.ndarray:
    """Distances between all pairs of points ``(N, N)``, infinite on the diagonal (the few
    hundred saddle points of a search; a k-d tree would cost SciPy's import in every process)."""
    f = np.asarray(pts, np.float32)
    d = np.sqrt(np.maximum((f * f).sum(1)[:, None] + (f * f).sum(1)[None, :] - 2 * f @ f.T, 0))
    np.fill_diagonal(d, np.inf)
    return d


def _linked_groups(pts: np.ndarray) -> np.ndarray:
    """Component labels of the points linked to neighbours no farther than 1.8 times the
    fourth-nearest-neighbour distance of both."""
    d = _distances(pts)
    k = min(4, len(pts) - 1)
    reach = 1.8 * np.partition(d, k - 1, axis=1)[:, k - 1]
    return _components(d < np.minimum(reach[:, None], reach[None, :]))


def _median_nearest_px(pts: np.ndarray) -> float:
    """Median distance from each point to its nearest other point."""
    return median(_distances(pts).min(axis=1))


class Region(NamedTuple):
    """A linked group of saddle points: its box ``(x0, y0, x1, y1)`` (pixels, ``x1``/``y1``
    exclusive), the median distance from each point to its nearest neighbour in the group
    (``spacing_px``, about the board's smaller square side in the image, rarely above it; from
    the strong points alone when the group was linked at the low threshold) and whether the box
    is larger than the cropping limit (``large``)."""

    box: tuple[int, int, int, int]
    spacing_px: float
    large: bool


def board_regions(gray: np.ndarray, n_corners: int, margin_spacings: float = 0.8,
                  max_area_fraction: float = 0.7, max_regions: int = 3) -> list[Region]:
    """Groups of linked saddle points likely to be the board, with their boxes and spacings.

    Parameters
    ----------
    gray : (H, W) uint8 ndarray
    n_corners : int
        Inner corners of the board (``cols * rows``).
    margin_spacings : float
        Margin around the linked saddle points, in corner spacings (plus 6 px). The linked
        group already reaches the board's outer squares (their corners on the white border
        respond too), so less than a spacing suffices.
    max_area_fraction : float
        A box larger than this fraction of the image is marked ``large`` (not worth cropping).
    max_regions : int
        At most this many regions of each kind (croppable, large).

    Returns
    -------
    regions : list of Region
        The croppable regions first, then the large ones; within each, the low threshold's
        groups first, then the high threshold's new ones (a board that stands alone only
        there), each best first (the groups of at least ``n_corners`` points, nearest that count
        first, then the smaller ones); empty when no group of linked saddle points looks like
        the board.

    Examples
    --------
    >>> img = np.full((480, 640), 200, np.uint8)
    >>> for r in range(7):
    ...     for c in range(10):
    ...         if (r + c) % 2 == 0:
    ...             img[100 + 30 * r:130 + 30 * r, 150 + 30 * c:180 + 30 * c] = 40
    >>> (reg,) = board_regions(cv2.GaussianBlur(img, (0, 0), 1.0), 9 * 6)
    >>> round(reg.spacing_px), reg.large
    (30, False)
    """
    pts0, val0 = saddle_points(gray, 3 * n_corners)
    if len(pts0) < n_corners // 2:
        return []
    H, W = gray.shape[:2]
    small, large = [], []
    # Weak maxima (texture, clutter) below a fraction of the typical strong response go; a
    # board in a busy scene links to clutter at the low threshold and stands alone at the high.
    typical = median(val0[: max(n_corners // 2, 1)])
    for frac in (0.15, 0.4):
        keep = val0 > frac * typical
        pts, strong = pts0[keep], val0[keep] > 0.4 * typical
        if len(pts) < n_corners // 2:
            break
        lab = _linked_groups(pts)
        counts = np.bincount(lab)
        ok = np.flatnonzero((counts >= 0.6 * n_corners) & (counts <= 2.5 * n_corners))
        # groups that can hold every corner (the detectors need them all) first, nearest the
        # board's count first; then the smaller ones (overlay text, a patch of the background)
        for g in ok[np.lexsort((np.abs(counts[ok] - n_corners), counts[ok] < n_corners))]:
            sel = lab == g
            spacing = _median_nearest_px(pts[sel])  # nearest in the group
            square = spacing
            if frac < 0.4 and np.count_nonzero(sel & strong) >= n_corners // 2:
                # the square size from the strong saddle points alone: weak ones between the
                # corners (overlays, glare, printing flaws) shorten the nearest distances
                ps = pts[sel & strong]
                square = max(spacing, _median_nearest_px(ps))
            m = margin_spacings * spacing + 6.0
            x0, y0 = np.floor(pts[sel].min(axis=0) - m).astype(int)
            x1, y1 = np.ceil(pts[sel].max(axis=0) + m).astype(int)
            box = (int(max(x0, 0)), int(max(y0, 0)), int(min(x1, W)), int(min(y1, H)))
            is_large = (box[2] - box[0]) * (box[3] - box[1]) > max_area_fraction * W * H
            kind = large if is_large else small
            if not any(_overlap(box, r.box) > 0.7 for r in kind):  # the same group again, at the other threshold
                kind.append(Region(box, square, is_large))
    return small[:max_regions] + large[:max_regions]


def chessboard_regions(gray: np.ndarray, n_corners: int, margin_spacings: float = 0.8,
                       max_area_fraction: float = 0.7, max_regions: int = 3,
                       include_large: bool = False) -> list[tuple[int, int, int, int]]:
    """Bounding boxes ``(x0, y0, x1, y1)`` of :func:`board_regions` (pixels, ``x1``/``y1`` exclusive).

    ``include_large``: append the boxes too large to crop after the others (a sign of a board
    filling the frame: the caller searches the whole image); otherwise they are left out.
    """
    regions = board_regions(gray, n_corners, margin_spacings, max_area_fraction, max_regions)
    return [r.box for r in regions if include_large or not r.large]


def locate_chessboard(gray: np.ndarray, n_corners: int, **kwargs) -> tuple[int, int, int, int] | None:
    """The best box of :func:`chessboard_regions`, or ``None``."""
    boxes = chessboard_regions(gray, n_corners, **kwargs)
    return boxes[0] if boxes else None
