"""ChArUco corners via OpenCV's ``cv2.aruco.CharucoDetector``; partial boards are kept.

Views near the image edge, which pin down distortion, often show only part of the board;
ChArUco's markers identify every corner, so those views are usable. A view with fewer
than ``min_corners`` corners (default 6, enough for a homography with some redundancy) is
``not-found``; with some but not all corners it is ``partial``.

Ids are OpenCV's ChArUco corner ids, which equal camchar's feature ids
(``row * cols + col`` over the inner corners), so ``object_points`` come from
:meth:`Board.object_points` (OpenCV's own board frame is shifted by one square).

References
----------
- Garrido-Jurado, S. et al. (2014). Automatic generation and detection of highly reliable
  fiducial markers under occlusion. Pattern Recognition 47(6), 2280-2292.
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

import cv2
import numpy as np

from camchar.detect.image import to_gray
from camchar.detect.refine import CORNER_REFINERS
from camchar.detect.result import Detection
from camchar.targets import Board

__all__ = ["detect_charuco"]

_DETECTORS: dict = {}


def _detector(board: Board):
    from camchar.synth.patterns import charuco_board

    key = (board.cols, board.rows, board.spacing_m, board.marker_size, board.dictionary)
    if key not in _DETECTORS:
        cb = charuco_board(board)
        params = cv2.aruco.CharucoParameters()
        dparams = cv2.aruco.DetectorParameters()
        dparams.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        _DETECTORS[key] = cv2.aruco.CharucoDetector(cb, params, dparams)
    return _DETECTORS[key]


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
        white margin around the markers, which are not symmetric).

    Returns
    -------
    detection : Detection
        ``found`` (all corners), ``partial`` or ``not-found``; ids sorted.

    References
    ----------
    - Garrido-Jurado, S. et al. (2014). Pattern Recognition 47(6).
    """
    gray = to_gray(image)
    size = (gray.shape[1], gray.shape[0])
    corners, ids, marker_corners, marker_ids = _detector(board).detectBoard(gray)
    n_markers = 0 if marker_ids is None else len(marker_ids)
    if ids is None or len(ids) < min_corners:
        n = 0 if ids is None else len(ids)
        return Detection("", "not-found", f"{n} ChArUco corners ({n_markers} markers) found, need {min_corners} "
                         f"(check --cols/--rows/--dictionary)", image_size=size, meta={"markers": n_markers})
    ids = ids.ravel().astype(int)
    px = corners.reshape(-1, 2).astype(float)
    keep = ids < board.n_points
    order = np.argsort(ids[keep])
    ids, px = ids[keep][order], px[keep][order]
    if refine and len(px) >= 2:
        from scipy.spatial import cKDTree

        nn = cKDTree(px).query(px, k=2)[0][:, 1]
        rad = np.clip(0.18 * nn, 1.5, 5.0)
        px = CORNER_REFINERS[refine](gray, px, rad)
    status = "found" if len(ids) == board.n_points else "partial"
    reason = "" if status == "found" else f"{len(ids)} of {board.n_points} corners"
    return Detection("", status, reason, image_size=size, ids=ids, pixels=px,
                     object_points=board.object_points()[ids],
                     meta={"detector": "CharucoDetector", "markers": n_markers, "refine": refine or "none"})
