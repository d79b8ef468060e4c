"""Chessboard corners: OpenCV's detectors on the board's region first, then on the whole image.

``detect_chessboard`` (with camchar's refinement, the default) first looks for the board's
region (:func:`camchar.detect.locate.board_regions`: saddle points linked into a lattice,
which also gives the square size in pixels) and runs the detectors on the crop, cheapest
first (:data:`_REGION_STEPS`): the classic ``cv2.findChessboardCorners`` on its histogram
threshold alone, which finds a clean board at little cost and gives up quickly;
``cv2.findChessboardCornersSB``; both again at full resolution (SB with
``CALIB_CB_NORMALIZE_IMAGE``); and the classic detector's adaptive-threshold search
(normalised image), which finds small, steep boards in the crop that it misses in the full
frame but is slow to give up. Where the lattice
shows large squares, the first two run on the crop downscaled (area averaging) to
:data:`CLASSIC_SQUARE_PX` and :data:`SB_SQUARE_PX` pixels per square; their corners are
brought back to full resolution and there put right by ``cv2.cornerSubPix`` (a window of a
quarter square), so the downscaling costs no accuracy. A corner that the final refinement
cannot take from where a downscaled detector put it sends the image through the search again
at full resolution. A classic grid whose rows or columns do not step on smoothly
(:func:`grid_is_regular`: misplaced border corners on steep views) is refused. A region too
large to crop (a board filling the frame) gets the downscaled steps only
(:data:`_LARGE_REGION_STEPS`) before the full frame. When every region found was searched in
vain the image is given up (the saddle points found no other board-like group), unless the
classic detector saw an irregular grid or more regions were found than are searched
(:data:`MAX_REGIONS`); with no region, or one too large to crop, SB runs on the whole image
with ``CALIB_CB_NORMALIZE_IMAGE`` (and ``CALIB_CB_EXHAUSTIVE`` when no region could be
searched or a classic grid was refused, after SB's default pass when nothing board-like was
located; the classic detector on the whole image when no region could be searched). A refused
classic grid within a wide-angle lens's limits (:data:`GRID_WIDE_STEP_RATIO`) is the last
resort when SB finds nothing. SB's costly ``CALIB_CB_ACCURACY`` stage is left out: the
symmetry refinement that follows (:func:`camchar.detect.refine.refine_corners_symmetric`)
makes it redundant (0.034 px median error against rendered truth). The corners are then put
into the canonical order of :mod:`camchar.detect.ordering`; ``meta["detector"]`` says which
path found them and ``meta["detector_scale"]`` at what scale. With ``refine=None`` (OpenCV's
corners as they come) no region is searched: SB runs on the whole image with
``CALIB_CB_EXHAUSTIVE | CALIB_CB_ACCURACY | CALIB_CB_NORMALIZE_IMAGE``, then the classic
detector.

References
----------
- Duda, A. and Frese, U. (2018). Accurate detection and localization of checkerboard
  corners for calibration. BMVC 2018 (``findChessboardCornersSB``).
- Bradski, G. and Kaehler, A. (2008). Learning OpenCV, ch. 11 (``findChessboardCorners``,
  ``cornerSubPix``).
- Placht, S. et al. (2014). ROCHADE. ECCV 2014 (symmetry refinement).

Examples
--------
>>> import numpy as np, cv2
>>> img = np.full((240, 320), 220, np.uint8)
>>> for r in range(5):
...     for c in range(6):
...         if (r + c) % 2 == 0:
...             img[40 + 30 * r:70 + 30 * r, 50 + 30 * c:80 + 30 * c] = 30
>>> det = detect_chessboard(cv2.GaussianBlur(img, (0, 0), 1.0), 5, 4)
>>> det.status, det.n_points, det.pixels[0].round(1).tolist()
('found', 20, [79.5, 69.5])
"""

from __future__ import annotations

from typing import NamedTuple

import cv2
import numpy as np

from camchar.detect.image import to_gray
from camchar.detect.locate import board_regions
from camchar.detect.ordering import order_with_info
from camchar.detect.quantiles import median
from camchar.detect.refine import CORNER_REFINERS, neighbour_spacing_px
from camchar.detect.result import Detection
from camchar.targets import Board

__all__ = ["detect_chessboard", "grid_is_regular", "SB_FLAGS", "SB_QUICK_FLAGS", "CLASSIC_FLAGS"]

SB_FLAGS = cv2.CALIB_CB_EXHAUSTIVE | cv2.CALIB_CB_ACCURACY | cv2.CALIB_CB_NORMALIZE_IMAGE
#: SB passes when corners are refined afterwards anyway: cheap first, exhaustive second
#: (ACCURACY adds nothing after the refinement but costs time).
SB_QUICK_FLAGS = (cv2.CALIB_CB_NORMALIZE_IMAGE, cv2.CALIB_CB_EXHAUSTIVE)
# No FAST_CHECK: it rejects boards the full search finds.
CLASSIC_FLAGS = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
_SUBPIX_CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 40, 1e-3)


#: Limits of :func:`grid_is_regular` for the classic detector's corners: neighbouring grid
#: steps differ in length by at most this factor and turn by at most this angle. Measured on
#: the real sets: good grids reach 1.2 / 4 deg (ordinary lenses) and 1.64 / 14 deg (a 180 deg
#: fisheye); the classic detector's misplaced border corners (half a square inside, on steep
#: views) give 1.8-3.7 / 18-34 deg. A grid refused here goes on to SB, so the limits are tight.
GRID_MAX_STEP_RATIO = 1.5
GRID_MAX_TURN_DEG = 12.0
#: Wider limits, between the good fisheye grids and the misplaced corners above: a refused
#: grid within them is kept and used when SB finds nothing.
GRID_WIDE_STEP_RATIO = 1.75
GRID_WIDE_TURN_DEG = 16.0


def grid_is_regular(pixels: np.ndarray, cols: int, rows: int, max_ratio: float = GRID_MAX_STEP_RATIO,
                    max_turn_deg: float = GRID_MAX_TURN_DEG) -> bool:
    """True when every row and column of the corner grid steps on smoothly.

    Perspective and lens distortion change the step from one corner to the next slowly; a
    corner put half a square off (the classic detector's border corners on steep views) makes
    one step much shorter than the next, or turns the line.

    Examples
    --------
    >>> g = np.stack(np.meshgrid(np.arange(6.0), np.arange(4.0)), -1).reshape(-1, 2) * 20
    >>> grid_is_regular(g, 6, 4)
    True
    >>> g[5] += (-9, 3)   # last corner of the first row, half a square in
    >>> grid_is_regular(g, 6, 4)
    False
    """
    g = np.asarray(pixels, float).reshape(rows, cols, 2)
    cos_max = np.cos(np.radians(max_turn_deg))
    for lines in (g, g.transpose(1, 0, 2)):
        if lines.shape[1] < 3:
            continue
        v = np.diff(lines, axis=1)
        n = np.linalg.norm(v, axis=-1)
        if np.any(n <= 0):
            return False
        ratio = n[:, 1:] / n[:, :-1]
        cos = np.sum(v[:, 1:] * v[:, :-1], axis=-1) / (n[:, 1:] * n[:, :-1])
        if np.any(np.maximum(ratio, 1 / ratio) > max_ratio) or np.any(cos < cos_max):
            return False
    return True


class _Crop(NamedTuple):
    """A board region cut from the grey image, possibly downscaled for the detectors."""

    image: np.ndarray
    offset: np.ndarray  # full-resolution pixel of the region's origin (x, y)
    factor: np.ndarray  # full-resolution pixels per crop pixel (x, y); 1 at full resolution

    @property
    def scale(self) -> float:
        return float(1.0 / self.factor.max())

    def to_full(self, c: np.ndarray) -> np.ndarray:
        """Crop pixels (centres at integers) to full-resolution pixels."""
        return (c + 0.5) * self.factor - 0.5 + self.offset


def _crop(gray, box, spacing_px=0.0, min_square_px=None) -> _Crop:
    """The region ``box`` of ``gray``, downscaled (area averaging) so that a square of
    ``spacing_px`` keeps ``min_square_px`` pixels; at full resolution when ``min_square_px`` is
    ``None``, the spacing is unknown or the reduction would be small (:data:`MIN_REDUCTION`)."""
    x0, y0, x1, y1 = box
    region = gray[y0:y1, x0:x1]
    off = np.array([x0, y0], float)
    scale = min_square_px / spacing_px if min_square_px and spacing_px > 0 else 1.0
    if scale > 1.0 - MIN_REDUCTION:
        return _Crop(np.ascontiguousarray(region), off, np.ones(2))
    h, w = region.shape[:2]
    sw, sh = max(int(round(w * scale)), 1), max(int(round(h * scale)), 1)
    small = cv2.resize(region, (sw, sh), interpolation=cv2.INTER_AREA)
    return _Crop(small, off, np.array([w / sw, h / sh]))


def _subpix(gray, c, cols, rows):
    """``cv2.cornerSubPix`` at full resolution, its window a quarter of the median corner spacing."""
    spacing = float(median(neighbour_spacing_px(Board("chessboard", cols, rows, 1.0), c)))
    win = int(np.clip(round(spacing / 4), 2, 11))
    c = cv2.cornerSubPix(gray, c.astype(np.float32).reshape(-1, 1, 2), (win, win), (-1, -1), _SUBPIX_CRITERIA)
    return c.reshape(-1, 2).astype(float)


def _classic(crop, cols, rows, whole, flags=CLASSIC_FLAGS):
    """``(corners or None, irregular, wide)`` of the classic detector on ``crop`` (a
    :class:`_Crop`), corners in ``whole``'s pixels: ``irregular`` when the detector returned a
    grid that :func:`grid_is_regular` refused (a board is there, its corners are not all right);
    ``wide``: such a grid's corners when they pass the limits of a wide-angle lens
    (:data:`GRID_WIDE_STEP_RATIO`), kept as the last resort."""
    ok, corners = cv2.findChessboardCorners(crop.image, (cols, rows), flags=flags)
    if not (ok and corners is not None and len(corners) == cols * rows):
        return None, False, None
    c = corners.reshape(-1, 2).astype(float)
    if not grid_is_regular(c, cols, rows, GRID_WIDE_STEP_RATIO, GRID_WIDE_TURN_DEG):
        return None, True, None  # misplaced corners: let SB try
    regular = grid_is_regular(c, cols, rows)
    c = _subpix(whole, crop.to_full(c), cols, rows)
    if regular and grid_is_regular(c, cols, rows):
        return c, False, None
    # refused (or a corner pulled onto another feature): SB next; a wide lens's grid may be right
    return None, True, (c if grid_is_regular(c, cols, rows, GRID_WIDE_STEP_RATIO, GRID_WIDE_TURN_DEG) else None)


def _sb(gray, cols, rows, flags):
    ok, corners = cv2.findChessboardCornersSB(gray, (cols, rows), flags=flags)
    if ok and corners is not None and len(corners) == cols * rows:
        return corners.reshape(-1, 2).astype(float)
    return None


def _sb_region(crop, cols, rows, whole, flags):
    """SB's corners on ``crop`` in ``whole``'s pixels; from a downscaled crop, brought to the
    full-resolution corners by ``cornerSubPix`` (SB's corners there are up to a few pixels off,
    beyond the symmetric refinement's reach) unless that bends the grid."""
    c = _sb(crop.image, cols, rows, flags)
    if c is None:
        return None
    c = crop.to_full(c)
    if crop.scale == 1.0:
        return c
    sub = _subpix(whole, c, cols, rows)
    return sub if grid_is_regular(sub, cols, rows) else c


#: A board region larger than this fraction of the image is searched as the full frame.
CROP_MAX_AREA = 0.7


#: Board regions searched per image, best first; when there are more, the full frame stays open.
MAX_REGIONS = 3

#: Pixels per square the detectors keep on a downscaled region (its square size from the region
#: search's lattice spacing, :attr:`camchar.detect.locate.Region.spacing_px`). SB fails on some
#: views below about 16 px per square; the classic detector's histogram pass, whose corners go
#: to ``cornerSubPix`` at full resolution, finds boards down to about 12 px.
SB_SQUARE_PX = 16.0
CLASSIC_SQUARE_PX = 20.0
#: A region is downscaled only when that removes at least this fraction of its side.
MIN_REDUCTION = 0.15

#: The detectors tried on a board region, in order: ``(step, detector, flags, square_px)``, with
#: ``square_px`` the pixels per square the region is downscaled to (``None``: full resolution).
#: Cheapest first: the classic histogram pass, which finds a clean board at little cost and gives
#: up quickly (at full resolution too, at once, when that pass was strongly reduced:
#: :data:`EARLY_FULL_SCALE`); SB downscaled; the classic histogram pass at full resolution (when it ran
#: downscaled: a few boards need the full resolution, and it costs less than SB's pass there);
#: SB at full resolution with ``CALIB_CB_NORMALIZE_IMAGE`` (boards SB misses at the lower
#: resolution or without normalising); the classic adaptive-threshold search, which finds small,
#: steep boards in the crop that it misses in the full frame but is slow to give up.
_REGION_STEPS = (
    ("classic-histogram", "classic", 0, CLASSIC_SQUARE_PX),
    ("classic-histogram-full-early", "classic", 0, None),  # only after a strong reduction (:data:`EARLY_FULL_SCALE`)
    ("sb-downscaled", "sb", 0, SB_SQUARE_PX),  # without NORMALIZE_IMAGE: with it, 2 fewer views on the real sets
    ("classic-histogram-full", "classic", 0, None),
    ("sb", "sb", cv2.CALIB_CB_NORMALIZE_IMAGE, None),  # ... but it finds some that the plain pass misses
    ("classic-adaptive", "classic", CLASSIC_FLAGS, None),
)


#: The steps tried on a region too large to crop (a board filling the frame) before the
#: full-frame passes: the classic histogram pass, and SB only downscaled and only when the
#: classic pass saw no irregular grid (strong distortion: the full frame's exhaustive SB pass
#: finds those).
_LARGE_REGION_STEPS = ("classic-histogram", "classic-histogram-full-early", "sb-downscaled")
#: ... and SB there only when downscaled at least this much (a failed SB pass on a region that
#: size costs several times a found one, and the full frame's passes follow anyway).
LARGE_SB_MAX_SCALE = 0.7
#: The classic histogram pass runs at full resolution before SB when its downscaled pass was
#: reduced below this (large squares: strongly distorted wide-angle views, whose grids it finds at
#: full resolution and SB often does not, at a fraction of SB's cost).
EARLY_FULL_SCALE = 0.7


_NO_CROP = _Crop(np.zeros((0, 0), np.uint8), np.zeros(2), np.full(2, np.inf))


def _search_region(gray, region, cols, rows, classic, downscale=True):
    """``(corners or None, how, irregular, wide, scale)`` of the region steps on one board region."""
    crops, ran, irregular, wide = {}, set(), False, None
    for step, detector, flags, square_px in _REGION_STEPS:
        if step == "classic-histogram-full-early" and not (0.0 < crops.get(CLASSIC_SQUARE_PX, _NO_CROP).scale
                                                           < EARLY_FULL_SCALE):
            continue
        if detector == "classic" and not classic:
            continue
        if region.large and (step not in _LARGE_REGION_STEPS or irregular):
            continue
        square_px = square_px if downscale else None
        key = square_px if square_px is not None else 0.0
        if key not in crops:
            crops[key] = _crop(gray, region.box, region.spacing_px, square_px)
        crop = crops[key]
        if (detector, flags, crop.scale) in ran:
            continue  # the downscaled step already ran at full resolution
        if region.large and detector == "sb" and crop.scale > LARGE_SB_MAX_SCALE:
            continue  # SB on the full frame follows
        ran.add((detector, flags, crop.scale))
        where = " (board region)" if crop.scale == 1.0 else " (board region, downscaled)"
        if detector == "sb":
            px = _sb_region(crop, cols, rows, gray, flags)
            if px is not None:
                return px, _HOW["sb"] + where, irregular, wide, crop.scale
            continue
        px, bad, w = _classic(crop, cols, rows, gray, flags=flags)
        irregular |= bad
        wide = wide if wide is not None else w
        if px is not None:
            return px, _HOW["classic"] + where, irregular, wide, crop.scale
    return None, "", irregular, wide, 1.0


def _find(gray, cols, rows, classic, quick_first=False, downscale=True):
    """``(corners or None, how, scale)``: the board regions first, then the full frame."""
    regions = (board_regions(gray, cols * rows, max_area_fraction=CROP_MAX_AREA, max_regions=MAX_REGIONS + 1)
               if quick_first else [])
    small = [r for r in regions if not r.large]
    more = len(small) > MAX_REGIONS  # candidates left unsearched: the board may be among them
    small = small[:MAX_REGIONS]
    large = [r for r in regions if r.large][:1]
    irregular, wide = False, None
    for region in small + large:
        # The board's region first: the detectors search less image there (see the module docstring).
        px, how, bad, w, scale = _search_region(gray, region, cols, rows, classic, downscale)
        irregular |= bad and not region.large
        wide = wide if wide is not None else w
        if px is not None:
            return px, how, scale
    if small and not more and len(small) == len(regions) and not irregular:
        # Every linked group of corners was searched and none is the board (too steep or
        # small for the detectors): the full frame holds nothing else that looks like one.
        return None, "", 1.0
    # The full frame: no region, one too large to crop, or regions left unsearched. SB's
    # exhaustive pass and the classic search (0.3 s and up to 1 s when they fail) only when
    # no region was searched, or a classic grid was refused.
    exhaustive = not small or irregular
    passes = SB_QUICK_FLAGS if exhaustive else SB_QUICK_FLAGS[:1]
    if not small:
        # A board that fills the frame (or was not located): the exhaustive pass first. On
        # such views it finds boards that the normalised pass takes long to miss; boards in a
        # searched region that SB missed there are the normalised pass's own.
        passes = passes[::-1]
    if not regions:
        # nothing board-like located (glare, overlays): SB's own default pass first
        passes = (0, *passes)
    for flags in (passes if quick_first else (SB_FLAGS,)):
        px = _sb(gray, cols, rows, flags)
        if px is not None:
            return px, _HOW["sb"], 1.0
    if classic and not small:
        px, _, w = _classic(_crop(gray, (0, 0, gray.shape[1], gray.shape[0])), cols, rows, gray)
        if px is not None:
            return px, _HOW["classic"], 1.0
        wide = wide if wide is not None else w
    if wide is not None:
        # the last resort: a classic grid within a wide-angle lens's limits, where SB saw none
        return wide, _HOW["classic"] + " (wide-angle grid)", 1.0
    return None, "", 1.0


_HOW = {"sb": "findChessboardCornersSB", "classic": "findChessboardCorners+cornerSubPix"}


def _refine(gray, board, px, refine):
    rad = np.clip(0.3 * neighbour_spacing_px(board, px), 1.5, 5.0)
    return CORNER_REFINERS[refine](gray, px, rad)


def detect_chessboard(image: np.ndarray, cols: int, rows: int, spacing_m: float = 1.0,
                      refine: str | None = "symmetric", classic_fallback: bool = True) -> Detection:
    """Find the ``cols x rows`` inner corners of a chessboard.

    Parameters
    ----------
    image : (H, W) or (H, W, 3) ndarray
    cols, rows : int
        Inner corners per row and per column (OpenCV ``patternSize``).
    spacing_m : float
        Square size, for ``object_points``.
    refine : {"symmetric", None}
        Corner refinement after OpenCV's (see :data:`CORNER_REFINERS`).
    classic_fallback : bool
        Use the classic ``findChessboardCorners`` + ``cornerSubPix`` too: first on each board
        region (before SB), and on the whole image after SB when no region was found.

    Returns
    -------
    detection : Detection
        ``status`` ``"found"`` with all ``cols * rows`` corners in canonical order, or
        ``"not-found"`` with the reason.

    References
    ----------
    - Duda, A. and Frese, U. (2018). BMVC 2018.
    """
    board = Board("chessboard", cols, rows, spacing_m)
    gray = to_gray(image)
    size = (gray.shape[1], gray.shape[0])
    px, how, scale = _find(gray, cols, rows, classic_fallback, quick_first=bool(refine))
    if px is None:
        return Detection("", "not-found", f"no {cols}x{rows} chessboard found (check --cols/--rows: inner corners)",
                         image_size=size)
    if refine:
        refined = _refine(gray, board, px, refine)
        if scale < 1.0 and np.any(np.all(refined == px, axis=1)):
            # a corner the refinement could not take from where the downscaled detector put it
            # (it keeps such a corner's start): the search again, at full resolution
            px, how, scale = _find(gray, cols, rows, classic_fallback, quick_first=True, downscale=False)
            refined = _refine(gray, board, px, refine)
        px = refined
    px, info = order_with_info(board, px, gray)
    meta = {"detector": how, "refine": refine or "none", "detector_scale": round(scale, 4)}
    if info["ambiguous"]:
        meta["ambiguous_orientation"] = info["ambiguous"]
    return Detection("", "found", "", image_size=size, ids=np.arange(board.n_points), pixels=px,
                     object_points=board.object_points(), meta=meta)
