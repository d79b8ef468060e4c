"""Chessboard corners: OpenCV's sector-based detector, the classic one as fallback.

``detect_chessboard`` tries ``cv2.findChessboardCornersSB`` with
``CALIB_CB_EXHAUSTIVE | CALIB_CB_ACCURACY | CALIB_CB_NORMALIZE_IMAGE``. When camchar's own
symmetry refinement follows (the default), SB runs with ``CALIB_CB_NORMALIZE_IMAGE`` alone,
then with ``CALIB_CB_EXHAUSTIVE`` when that finds nothing: the refinement makes SB's costly
``ACCURACY`` stage redundant (same corner error against rendered truth, 0.036 px median, at
less than half the time). When SB finds nothing it runs the classic ``cv2.findChessboardCorners`` (adaptive threshold, normalised
image) followed by ``cv2.cornerSubPix``. The corners are then refined by point symmetry
(:func:`camchar.detect.refine.refine_corners_symmetric`) and put into the canonical order
of :mod:`camchar.detect.ordering`.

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

import cv2
import numpy as np

from camchar.detect.image import to_gray
from camchar.detect.ordering import order_with_info
from camchar.detect.refine import CORNER_REFINERS, neighbour_spacing_px
from camchar.detect.result import Detection
from camchar.targets import Board

__all__ = ["detect_chessboard", "SB_FLAGS", "SB_QUICK_FLAGS", "CLASSIC_FLAGS"]

SB_FLAGS = cv2.CALIB_CB_EXHAUSTIVE | cv2.CALIB_CB_ACCURACY | cv2.CALIB_CB_NORMALIZE_IMAGE
#: SB passes when corners are refined afterwards anyway: cheap first, exhaustive second
#: (ACCURACY adds nothing after the refinement but doubles the time).
SB_QUICK_FLAGS = (cv2.CALIB_CB_NORMALIZE_IMAGE, cv2.CALIB_CB_EXHAUSTIVE)
CLASSIC_FLAGS = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE  # no FAST_CHECK: it rejects boards the full search finds
_SUBPIX_CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 40, 1e-3)


def _find(gray, cols, rows, classic, quick_first=False):
    for flags in (SB_QUICK_FLAGS if quick_first else (SB_FLAGS,)):
        ok, corners = cv2.findChessboardCornersSB(gray, (cols, rows), flags=flags)
        if ok and corners is not None and len(corners) == cols * rows:
            return corners.reshape(-1, 2).astype(float), "findChessboardCornersSB"
    if not classic:
        return None, ""
    ok, corners = cv2.findChessboardCorners(gray, (cols, rows), flags=CLASSIC_FLAGS)
    if ok and corners is not None and len(corners) == cols * rows:
        c = corners.reshape(-1, 2).astype(float)
        spacing = float(np.median(neighbour_spacing_px(Board("chessboard", cols, rows, 1.0), c)))
        win = int(np.clip(round(spacing / 4), 2, 11))
        c = cv2.cornerSubPix(gray, c.astype(np.float32).reshape(-1, 1, 2), (win, win), (-1, -1), _SUBPIX_CRITERIA)
        return c.reshape(-1, 2).astype(float), "findChessboardCorners+cornerSubPix"
    return None, ""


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
        Try ``findChessboardCorners`` + ``cornerSubPix`` when the SB detector fails.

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
    px, how = _find(gray, cols, rows, classic_fallback, quick_first=bool(refine))
    if px is None:
        return Detection("", "not-found", f"no {cols}x{rows} chessboard found (check --cols/--rows: inner corners)",
                         image_size=size)
    if refine:
        rad = np.clip(0.3 * neighbour_spacing_px(board, px), 1.5, 5.0)
        px = CORNER_REFINERS[refine](gray, px, rad)
    px, info = order_with_info(board, px, gray)
    meta = {"detector": how, "refine": refine or "none"}
    if info["ambiguous"]:
        meta["ambiguous_orientation"] = info["ambiguous"]
    return Detection("", "found", "", image_size=size, ids=np.arange(board.n_points), pixels=px,
                     object_points=board.object_points(), meta=meta)
