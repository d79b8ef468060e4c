"""Dot grids (symmetric and asymmetric) via ``cv2.findCirclesGrid``, with subpixel centres.

OpenCV's blob centres are refined per dot (:mod:`camchar.detect.refine`): by default the
darkness-weighted centroid (``"centroid"``), or an ellipse fit (``"ellipse"``). Both
measure the centre of the *imaged* dot, which under perspective and distortion is not the
image of the dot's centre (Heikkilä and Silvén 1997); calibration that needs the latter
must correct for it. Dark dots on a light board are expected (OpenCV's default blob
detector); light dots are found by inverting the image first (``dark_dots=False``).

References
----------
- Heikkilä, J. and Silvén, O. (1997). A four-step camera calibration procedure with implicit
  image correction. CVPR 1997.
- OpenCV, ``findCirclesGrid`` (calib3d).

Examples
--------
>>> import numpy as np, cv2
>>> img = np.full((200, 260), 220, np.uint8)
>>> for r in range(4):
...     for c in range(5):
...         _ = cv2.circle(img, (50 + 40 * c, 40 + 40 * r), 10, 30, -1, lineType=cv2.LINE_AA)
>>> det = detect_dots(cv2.GaussianBlur(img, (0, 0), 0.8), Board("dots", 5, 4, 0.02))
>>> det.status, det.pixels[0].round(1).tolist(), det.pixels[6].round(1).tolist()
('found', [50.0, 40.0], [90.0, 80.0])
"""

from __future__ import annotations

import cv2
import numpy as np

from camchar.detect.image import to_gray
from camchar.detect.ordering import grid_inconsistency, order_with_info
from camchar.detect.refine import DOT_REFINERS
from camchar.detect.result import Detection
from camchar.errors import InputError
from camchar.targets import Board

__all__ = ["detect_dots"]


def _blob_detector(min_area: float = 8.0):
    p = cv2.SimpleBlobDetector_Params()
    p.minArea = min_area
    p.maxArea = 1e6
    p.filterByConvexity = False
    p.minInertiaRatio = 0.05
    return cv2.SimpleBlobDetector_create(p)


def detect_dots(image: np.ndarray, board: Board, refine: str | None = "centroid", dark_dots: bool = True) -> Detection:
    """Find a symmetric (``dots``) or asymmetric (``acircles``) grid of dots.

    Parameters
    ----------
    image : (H, W) or (H, W, 3) ndarray
    board : Board
        ``pattern`` ``"dots"`` or ``"acircles"``.
    refine : {"centroid", "ellipse", None}
    dark_dots : bool

    Returns
    -------
    detection : Detection

    References
    ----------
    - Heikkilä, J. and Silvén, O. (1997). CVPR 1997.
    """
    if board.pattern not in ("dots", "acircles"):
        raise InputError(f"detect_dots needs a dots or acircles board, got {board.pattern!r}")
    gray = to_gray(image)
    if not dark_dots:
        gray = 255 - gray
    size = (gray.shape[1], gray.shape[0])
    flags = cv2.CALIB_CB_ASYMMETRIC_GRID if board.pattern == "acircles" else cv2.CALIB_CB_SYMMETRIC_GRID
    px, how, rejected = None, "", []
    # plain grid search first; clustering copes better with strong perspective and
    # distortion; relaxed blob filters last (small or very foreshortened dots). A grid that
    # findCirclesGrid reports found but whose geometry is impossible (it can return
    # duplicated centres on strongly foreshortened views) is rejected and the next tried.
    for how, extra, kw in (("findCirclesGrid", 0, {}),
                           ("findCirclesGrid(clustering)", cv2.CALIB_CB_CLUSTERING, {}),
                           ("findCirclesGrid(relaxed blobs)", 0, {"blobDetector": _blob_detector()})):
        ok, centres = cv2.findCirclesGrid(gray, (board.cols, board.rows), flags=flags | extra, **kw)
        if not ok or centres is None or len(centres) != board.n_points:
            continue
        why = grid_inconsistency(board, centres.reshape(-1, 2))
        if why:
            rejected.append(f"{how}: {why}")
            continue
        px = centres.reshape(-1, 2).astype(float)
        break
    if px is None:
        reason = (f"no {board.cols}x{board.rows} {board.pattern} grid found (check --cols/--rows)"
                  if not rejected else "; ".join(rejected))
        return Detection("", "not-found", reason, image_size=size)
    px, info = order_with_info(board, px)
    if refine:
        px = DOT_REFINERS[refine](gray, board, px)
    meta = {"detector": how, "refine": refine or "none"}
    if rejected:
        meta["rejected"] = rejected
    if info["ambiguous"]:
        meta["ambiguous_orientation"] = info["ambiguous"]
    return Detection("", "found", "", image_size=size, ids=np.arange(board.n_points), pixels=px,
                     object_points=board.object_points(), meta=meta)
