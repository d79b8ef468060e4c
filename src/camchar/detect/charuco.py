"""ChArUco corners via OpenCV's ArUco detector, searched where the board is; partial boards kept.

Views near the image edge, which pin down distortion, often show only part of the board;
ChArUco's markers identify every corner, so those views are usable. A view with fewer
than ``min_corners`` corners (default 6, enough for a homography with some redundancy) is
``not-found``; with some but not all corners it is ``partial``.

Where the markers are searched
------------------------------
Marker detection (adaptive thresholds at three window sizes, contours, decoding) is nearly
all of the cost, and it grows with the area searched and the clutter in it. So:

1. A cheap pass: the image area-averaged to half size (when its long side reaches
   :data:`HALF_SIZE_FROM_PX`), one threshold window (3 px). Nothing found: OpenCV's default
   detection on the whole frame at full resolution (``"full frame"``).
2. Each marker not found yet is predicted from its nearest found markers on the board (their
   own homographies, board metres -> pixels: local, so a fisheye's distortion does not throw
   the prediction far off). The ones predicted inside the image are searched for with
   OpenCV's default detection in a window around their predicted place (one window around all
   of them when those overlap), the marker perimeter limits narrowed to the predicted sizes
   (``"searched"``). The windows are area-averaged by an integer factor when the smallest
   marker keeps :data:`MIN_CELL_PX` pixels per bit cell (``"searched, downscaled"``); what
   that misses is searched for again at full resolution.
3. Markers found make closer predictions for the rest: step 2 repeats (at most
   :data:`MAX_ROUNDS` times) while some missing marker has a nearer found neighbour than at
   its last search.

So the full image is searched at full resolution only when the cheap pass finds nothing.

Marker corners found at a factor ``f`` go to full-resolution pixels by the area-averaging
geometry ``(c + 0.5) f - 0.5`` (a downscaled pixel's centre is the centre of the ``f x f``
pixels it averages), and are refined by ``cv2.cornerSubPix`` at full resolution as OpenCV's
``CORNER_REFINE_SUBPIX`` does. The ChArUco corners are interpolated from the markers and
refined by ``cv2.cornerSubPix`` at full resolution (``CharucoDetector.detectBoard`` given
the markers), then by the point-symmetry refinement of :mod:`camchar.detect.refine`.

Ids are OpenCV's ChArUco corner ids, which equal camchar's feature ids
(``row * cols + col`` over the inner corners), so ``object_points`` come from
:meth:`Board.object_points` (OpenCV's own board frame is shifted by one square).

References
----------
- Garrido-Jurado, S. et al. (2014). Automatic generation and detection of highly reliable
  fiducial markers under occlusion. Pattern Recognition 47(6), 2280-2292.
- Romero-Ramirez, F. J., Munoz-Salinas, R., Medina-Carnicer, R. (2018). Speeded up detection
  of squared fiducial markers. Image and Vision Computing 76, 38-47 (markers searched at a
  reduced resolution, corners brought back to full resolution).
- OpenCV, "Detection of ChArUco Boards" tutorial (objdetect / aruco module).

Examples
--------
>>> from camchar.synth.patterns import charuco_board
>>> b = Board("charuco", 4, 3, 0.02, marker_size_m=0.014)
>>> img = charuco_board(b).generateImage((500, 400), marginSize=40)
>>> det = detect_charuco(img, b)
>>> det.status, det.n_points
('found', 12)
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import cv2
import numpy as np

from camchar.detect.image import to_gray
from camchar.detect.refine import CORNER_REFINERS
from camchar.detect.result import Detection
from camchar.targets import Board

__all__ = ["detect_charuco", "find_markers", "MIN_CELL_PX", "HALF_SIZE_FROM_PX"]

#: Pixels per marker bit cell (border cells included) that a downscaled search must keep.
MIN_CELL_PX = 4.0
#: Images whose long side reaches this many pixels get the cheap pass at half resolution.
HALF_SIZE_FROM_PX = 1000
#: A marker should be seen when its predicted corners are this far inside the image (px);
#: OpenCV's ``minDistanceToBorder`` default is 3.
BORDER_PX = 4.0
#: Search window around a predicted marker: this many marker sides plus SEARCH_PAD_PX.
SEARCH_PAD_SIDES = 1.0
SEARCH_PAD_PX = 12
#: A predicted marker is searched for when it is inside the image but for this many of its
#: sides (the prediction's error), less BORDER_PX.
SEARCH_BORDER_SIDES = 0.25
#: Largest downscaling factor of the searches.
MAX_FACTOR = 4
#: Found markers a missing marker's position is predicted from (the nearest on the board).
NEAREST_MARKERS = 4
#: Search rounds at most: each predicts again from what the rounds before found.
MAX_ROUNDS = 4


@dataclass(frozen=True)
class _Geometry:
    """A board's marker layout in OpenCV's board frame (metres)."""

    board: object            # cv2.aruco.CharucoBoard
    markers_m: np.ndarray    # (M, 4, 2) marker corners, clockwise from top-left
    ids: np.ndarray          # (M,) marker ids, row order of markers_m
    cells: int               # bit cells across a marker, border included
    centres_m: np.ndarray    # (M, 2) marker centres


@functools.cache
def _geometry(cols: int, rows: int, spacing_m: float, marker_m: float, dictionary: str) -> _Geometry:
    from camchar.synth.patterns import charuco_board

    cb = charuco_board(Board("charuco", cols, rows, spacing_m, marker_size_m=marker_m, dictionary=dictionary))
    markers = np.ascontiguousarray(np.asarray(cb.getObjPoints(), np.float32)[:, :, :2])
    return _Geometry(cb, markers, np.asarray(cb.getIds()).ravel(), cb.getDictionary().markerSize + 2,
                     markers.mean(axis=1).astype(np.float64))


def _geo(board: Board) -> _Geometry:
    return _geometry(board.cols, board.rows, float(board.spacing_m), float(board.marker_size), board.dictionary)


def _downscale(gray: np.ndarray, f: int) -> np.ndarray:
    """Area average over ``f x f`` blocks (trailing rows/columns that do not fill one dropped)."""
    if f == 1:
        return gray
    h, w = gray.shape[0] // f, gray.shape[1] // f
    return cv2.resize(gray[:h * f, :w * f], (w, h), interpolation=cv2.INTER_AREA)


def _aruco(image: np.ndarray, geo: _Geometry, f: int, offset=(0, 0), **params) -> dict[int, np.ndarray]:
    """Markers of the board in ``image`` (a crop at ``offset`` of the full image, downscaled by
    ``f``) by ``ArucoDetector.detectMarkers`` with ``params``, as ``{id: (4, 2) full-resolution
    pixels}``."""
    p = cv2.aruco.DetectorParameters()
    for k, v in params.items():
        setattr(p, k, v)
    corners, ids, _ = cv2.aruco.ArucoDetector(geo.board.getDictionary(), p).detectMarkers(image)
    if ids is None or not len(ids):
        return {}
    known = set(geo.ids.tolist())
    off = np.asarray(offset, np.float64)
    return {int(i): (c.reshape(4, 2).astype(np.float64) + 0.5) * f - 0.5 + off
            for i, c in zip(ids.ravel(), corners) if int(i) in known}


def _sides(quads: np.ndarray) -> np.ndarray:
    """(K, 4) side lengths of (K, 4, 2) quadrilaterals."""
    return np.linalg.norm(quads - np.roll(quads, 1, axis=1), axis=2)


def _homographies(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """(K, 3, 3) homographies taking each (K, 4, 2) ``src`` quad exactly onto ``dst`` (the
    8 x 8 linear system of ``cv2.getPerspectiveTransform``, solved for all K at once)."""
    k = len(src)
    x, y = src[..., 0], src[..., 1]
    u, v = dst[..., 0], dst[..., 1]
    one, zero = np.ones_like(x), np.zeros_like(x)
    a = np.empty((k, 8, 8))
    a[:, 0::2] = np.stack([x, y, one, zero, zero, zero, -x * u, -y * u], axis=2)
    a[:, 1::2] = np.stack([zero, zero, zero, x, y, one, -x * v, -y * v], axis=2)
    b = np.empty((k, 8))
    b[:, 0::2], b[:, 1::2] = u, v
    try:
        h = np.linalg.solve(a, b[..., None])[..., 0]
    except np.linalg.LinAlgError:  # a degenerate quad: least squares (its prediction is poor, not fatal)
        h = (np.linalg.pinv(a) @ b[..., None])[..., 0]
    return np.concatenate([h, np.ones((k, 1))], axis=1).reshape(k, 3, 3)


def _predict(geo: _Geometry, found: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where each marker not in ``found`` should be: the mean of its projections by the
    homographies of its nearest found markers on the board (each from that marker's own four
    corners; those within 1.5 times the nearest one's distance, at most
    :data:`NEAREST_MARKERS`). Local, so lens distortion does not throw it far off.

    Returns
    -------
    rows : (K,) int
        Rows of :class:`_Geometry` not found.
    quads : (K, 4, 2) ndarray
        Their predicted corners (px).
    reach_m : (K,) ndarray
        Board distance to the nearest found marker (what a later, closer find improves).
    """
    have = np.isin(geo.ids, list(found))
    rows, known = np.flatnonzero(~have), np.flatnonzero(have)
    if not len(rows) or not len(known):
        return rows[:0], np.zeros((0, 4, 2)), np.zeros(0)
    Hs = _homographies(geo.markers_m[known].astype(np.float64), np.stack([found[int(i)] for i in geo.ids[known]]))
    d = np.linalg.norm(geo.centres_m[rows][:, None] - geo.centres_m[known][None], axis=2)
    order = np.argsort(d, axis=1, kind="stable")[:, :NEAREST_MARKERS]
    dn = np.take_along_axis(d, order, axis=1)
    use = dn <= 1.5 * dn[:, :1] + 1e-9                                   # (K, n)
    pts = np.concatenate([geo.markers_m[rows], np.ones((len(rows), 4, 1), np.float32)], axis=2)
    proj = np.einsum("knij,kmj->knmi", Hs[order], pts.astype(np.float64))  # (K, n, 4, 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        xy = proj[..., :2] / proj[..., 2:]
        quads = np.where(use[:, :, None, None], xy, 0.0).sum(1) / use.sum(1)[:, None, None]
    return rows, quads, dn[:, 0]


def _inside(quads: np.ndarray, size: tuple[int, int], border_px: np.ndarray | float) -> np.ndarray:
    """(K,) bool: all four corners of each (K, 4, 2) quad at least ``border_px`` inside the image."""
    w, h = size
    b = np.broadcast_to(np.asarray(border_px, float), (len(quads),))[:, None]
    with np.errstate(invalid="ignore"):
        return np.all((quads[:, :, 0] >= b) & (quads[:, :, 0] <= w - 1 - b)
                      & (quads[:, :, 1] >= b) & (quads[:, :, 1] <= h - 1 - b), axis=1)


def _marker_boxes(quads: np.ndarray, size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each predicted marker's box, grown by :data:`SEARCH_PAD_SIDES` of its side plus
    :data:`SEARCH_PAD_PX` (room for the prediction's error and the widest threshold window)
    and clipped to the image: corners ``lo``, ``hi`` (K, 2) and sides (K, 4)."""
    sides = _sides(quads)
    pad = SEARCH_PAD_SIDES * sides.max(1) + SEARCH_PAD_PX
    lo = np.maximum(np.floor(quads.min(1) - pad[:, None]), 0).astype(int)
    hi = np.minimum(np.ceil(quads.max(1) + pad[:, None]) + 1, size).astype(int)
    return lo, hi, sides


def _boxes(quads: np.ndarray, size: tuple[int, int]) -> list[tuple[tuple[int, int, int, int], float, float]]:
    """Search windows ``((x0, y0, x1, y1), smallest side, largest side)`` around predicted
    markers (:func:`_marker_boxes`); one window around all of them when theirs add up to more."""
    lo, hi, sides = _marker_boxes(quads, size)
    ulo, uhi = lo.min(0), hi.max(0)
    if np.prod(np.maximum(hi - lo, 0), axis=1).sum() >= np.prod(uhi - ulo):
        return [((int(ulo[0]), int(ulo[1]), int(uhi[0]), int(uhi[1])), float(sides.min()), float(sides.max()))]
    return [((int(a[0]), int(a[1]), int(b[0]), int(b[1])), float(s.min()), float(s.max()))
            for a, b, s in zip(lo, hi, sides)]


def _covered(quads: np.ndarray, size: tuple[int, int], done: list) -> np.ndarray:
    """(K,) bool: the marker's box lies inside a window already searched at full resolution
    whose perimeter limits admit its predicted sides (searching it again would see the same)."""
    lo, hi, sides = _marker_boxes(quads, size)
    out = np.zeros(len(quads), bool)
    for (x0, y0, x1, y1), smin, smax in done:
        out |= ((lo[:, 0] >= x0) & (lo[:, 1] >= y0) & (hi[:, 0] <= x1) & (hi[:, 1] <= y1)
                & (sides.min(1) >= smin) & (sides.max(1) <= smax))
    return out


def _search(gray: np.ndarray, geo: _Geometry, box: tuple, f: int, side_px: tuple[float, float],
            done: list | None = None) -> dict:
    """OpenCV's default marker detection in ``box``, downscaled by ``f``, with the perimeter
    limits at half the smallest and twice the largest predicted marker side (within OpenCV's
    defaults for the whole image); a full-resolution search is noted in ``done`` as
    ``(box, smallest, largest side admitted)``."""
    x0, y0, x1, y1 = box
    crop = _downscale(gray[y0:y1, x0:x1], f)
    if min(crop.shape) < 16:
        return {}
    # perimeter limits (full-resolution px), never wider than OpenCV's defaults on the whole image
    p, frame = cv2.aruco.DetectorParameters(), max(gray.shape)
    lo = max(0.5 * 4 * side_px[0], p.minMarkerPerimeterRate * frame)
    hi = min(2.0 * 4 * side_px[1], p.maxMarkerPerimeterRate * frame)
    if done is not None and f == 1:
        done.append((box, lo / 4, hi / 4))
    longest = f * max(crop.shape)
    return _aruco(crop, geo, f, (x0, y0), minMarkerPerimeterRate=lo / longest, maxMarkerPerimeterRate=hi / longest)


def _search_round(gray: np.ndarray, geo: _Geometry, quads: np.ndarray, f: int | None = None,
                  done: list | None = None) -> tuple[dict, int]:
    """Markers found around the predicted ``quads``, downscaled by ``f`` (default: the largest
    integer factor that keeps :data:`MIN_CELL_PX` per bit cell of the smallest). Returns the
    markers and the factor."""
    if f is None:
        f = int(np.clip(_sides(quads).min() // (MIN_CELL_PX * geo.cells), 1, MAX_FACTOR))
    out: dict = {}
    for box, lo, hi in _boxes(quads, (gray.shape[1], gray.shape[0])):
        out.update(_search(gray, geo, box, f, (lo, hi), done))
    return out, f


def find_markers(gray: np.ndarray, board: Board) -> tuple[dict, dict]:
    """The board's ArUco markers in a grey image, searched where the board is (module docstring).

    Parameters
    ----------
    gray : (H, W) uint8 ndarray
    board : Board
        ``pattern="charuco"``.

    Returns
    -------
    markers : dict
        ``{marker id: (4, 2) ndarray}`` full-resolution pixel corners (unrefined), OpenCV's order.
    meta : dict
        ``path`` (``"cheap pass"``, ``"searched"``, ``"searched, downscaled"`` or
        ``"full frame"``), ``scale`` (the first pass's downscaling factor) and ``searched``
        (marker searches after the first pass).

    References
    ----------
    - Romero-Ramirez, F. J. et al. (2018). Image and Vision Computing 76, 38-47.

    Examples
    --------
    >>> from camchar.synth.patterns import charuco_board
    >>> b = Board("charuco", 4, 3, 0.02, marker_size_m=0.014)
    >>> img = charuco_board(b).generateImage((500, 400), marginSize=40)
    >>> markers, meta = find_markers(img, b)
    >>> len(markers), meta["path"]
    (10, 'cheap pass')
    """
    geo = _geo(board)
    size = (gray.shape[1], gray.shape[0])
    f0 = 2 if max(size) >= HALF_SIZE_FROM_PX else 1
    found = _aruco(_downscale(gray, f0), geo, f0, adaptiveThreshWinSizeMin=3, adaptiveThreshWinSizeMax=3)
    path, done = "cheap pass", []  # done: full-resolution windows searched (see _covered)
    if not found:
        found, f0, path = _aruco(gray, geo, 1), 1, "full frame"
        p = cv2.aruco.DetectorParameters()
        done.append(((0, 0) + size, p.minMarkerPerimeterRate * max(size) / 4, p.maxMarkerPerimeterRate * max(size) / 4))
    searched: dict[int, float] = {}  # row -> reach of the prediction it was last searched with
    scales = []
    for _ in range(MAX_ROUNDS):
        rows, quads, reach = _predict(geo, found)
        tol = SEARCH_BORDER_SIDES * _sides(np.nan_to_num(quads)).max(1) if len(rows) else 0.0
        want = _inside(quads, size, BORDER_PX - tol) & np.array(
            [reach[k] < searched.get(int(r), np.inf) - 1e-9 for k, r in enumerate(rows)], bool)
        searched.update({int(r): float(reach[k]) for k, r in zip(np.flatnonzero(want), rows[want])})
        if want.any():
            want[want] = ~_covered(quads[want], size, done)
        if not want.any():
            break
        new, f = _search_round(gray, geo, quads[want], done=done)
        scales.append(f)
        if f > 1:
            again = want & ~np.isin(geo.ids[rows], list(new))
            if again.any():
                new.update(_search_round(gray, geo, quads[again], 1, done)[0])
        found.update(new)
    if scales and path != "full frame":
        path = "searched, downscaled" if max(scales) > 1 else "searched"
    return found, {"path": path, "scale": f0, "searched": len(searched)}


@functools.cache
def _interpolator(cols: int, rows: int, spacing_m: float, marker_m: float, dictionary: str):
    return cv2.aruco.CharucoDetector(_geometry(cols, rows, spacing_m, marker_m, dictionary).board)


def _refine_marker_corners(gray: np.ndarray, quads: np.ndarray, cells: int) -> np.ndarray:
    """``cv2.cornerSubPix`` of (K, 4, 2) marker corners at full resolution, as OpenCV's
    ``CORNER_REFINE_SUBPIX`` does it: half-window ``0.3`` bit cells (at most 5 px), 30
    iterations or 0.1 px. The ChArUco corners are interpolated from these, and their own
    ``cornerSubPix`` can settle on a marker's edge when that start is a pixel off."""
    out = quads.astype(np.float32).copy()
    win = np.clip(np.rint(0.3 * _sides(quads).mean(1) / cells), 1, 5).astype(int)
    crit = (cv2.TERM_CRITERIA_MAX_ITER | cv2.TERM_CRITERIA_EPS, 30, 0.1)
    for w in sorted(set(win.tolist())):  # not np.unique: its first call imports numpy.ma
        pts = out[win == w].reshape(-1, 1, 2)
        out[win == w] = cv2.cornerSubPix(gray, pts, (w, w), (-1, -1), crit).reshape(-1, 4, 2)
    return out


def _charuco_corners(gray: np.ndarray, board: Board, markers: dict) -> tuple[np.ndarray, np.ndarray]:
    """ChArUco ids and full-resolution corners interpolated from the markers, ``cornerSubPix``-ed."""
    if not markers:
        return np.zeros(0, int), np.zeros((0, 2))
    det = _interpolator(board.cols, board.rows, float(board.spacing_m), float(board.marker_size), board.dictionary)
    quads = _refine_marker_corners(gray, np.stack(list(markers.values())), _geo(board).cells)
    mc = list(quads.reshape(-1, 1, 4, 2))
    mi = np.array(list(markers), np.int32).reshape(-1, 1)
    corners, ids, _, _ = det.detectBoard(gray, markerCorners=mc, markerIds=mi)
    if ids is None or not len(ids):
        return np.zeros(0, int), np.zeros((0, 2))
    return ids.ravel().astype(int), corners.reshape(-1, 2).astype(float)


def detect_charuco(image: np.ndarray, board: Board, min_corners: int = 6,
                   refine: str | None = "symmetric") -> Detection:
    """Find the inner corners of a ChArUco board, keeping partial views.

    Parameters
    ----------
    image : (H, W) or (H, W, 3) ndarray
    board : Board
        ``pattern="charuco"``; ``cols x rows`` inner corners, ``marker_size_m``, ``dictionary``.
    min_corners : int
    refine : {"symmetric", None}
        Point-symmetry refinement of the corners (window radius 0.18 squares, inside the
        white margin around the markers, which are not symmetric); None keeps OpenCV's
        ``cornerSubPix`` corners.

    Returns
    -------
    detection : Detection
        ``found`` (all corners), ``partial`` or ``not-found``; ids sorted. ``meta``: the
        marker search's ``path`` and ``scale`` (:func:`find_markers`), ``markers`` found.

    References
    ----------
    - Garrido-Jurado, S. et al. (2014). Pattern Recognition 47(6).
    """
    gray = to_gray(image)
    size = (gray.shape[1], gray.shape[0])
    markers, how = find_markers(gray, board)
    ids, px = _charuco_corners(gray, board, markers)
    meta = {"detector": "CharucoDetector", "markers": len(markers), "path": how["path"], "scale": how["scale"]}
    if len(ids) < min_corners:
        return Detection("", "not-found", f"{len(ids)} ChArUco corners ({len(markers)} markers) found, need "
                         f"{min_corners} (check --cols/--rows/--dictionary)", image_size=size,
                         meta={**meta, "corners": len(ids)})
    keep = ids < board.n_points
    order = np.argsort(ids[keep])
    ids, px = ids[keep][order], px[keep][order]
    if refine and len(px) >= 2:
        # All pairs, not a k-d tree: a board has at most a few hundred corners, and SciPy's
        # import would cost every forked detection worker half a second.
        gap = px[:, None, :] - px[None, :, :]
        d = np.hypot(gap[..., 0], gap[..., 1])
        np.fill_diagonal(d, np.inf)
        nn = d.min(axis=1)
        rad = np.clip(0.18 * nn, 1.5, 5.0)
        px = CORNER_REFINERS[refine](gray, px, rad)
    status = "found" if len(ids) == board.n_points else "partial"
    reason = "" if status == "found" else f"{len(ids)} of {board.n_points} corners"
    return Detection("", status, reason, image_size=size, ids=ids, pixels=px,
                     object_points=board.object_points()[ids], meta={**meta, "refine": refine or "none"})
