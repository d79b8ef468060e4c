"""Overlay images that show what a detector found in a view.

Examples
--------
>>> import numpy as np
>>> from camchar.detect.result import Detection
>>> det = Detection("a.png", "found", image_size=(64, 48), ids=[0, 1], pixels=[[10, 10], [30, 20]],
...                 object_points=[[0, 0, 0], [0.01, 0, 0]])
>>> draw_detection(np.zeros((48, 64), np.uint8), det).shape
(48, 64, 3)
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from camchar.detect.result import Detection
from camchar.io.atomic import atomic_write_bytes
from camchar.targets import Board

__all__ = ["draw_detection", "write_overlay", "overlay_name"]

_COLOURS = {"found": (0, 200, 0), "partial": (0, 200, 255), "not-found": (0, 0, 255), "wrong-size": (255, 0, 255)}


def draw_detection(image: np.ndarray, det: Detection, board: Board | None = None) -> np.ndarray:
    """A BGR copy of ``image`` with the features, their ids and the status drawn.

    Parameters
    ----------
    image : (H, W) or (H, W, 3) ndarray
    det : Detection
    board : Board, optional
        For a complete chessboard, OpenCV's ``drawChessboardCorners`` is used.

    Returns
    -------
    overlay : (H, W, 3) uint8 ndarray
    """
    img = np.asarray(image)
    if img.dtype != np.uint8:
        from camchar.detect.image import to_gray

        img = to_gray(img)
    out = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR) if img.ndim == 2 else img[..., :3].copy()
    h = out.shape[0]
    scale = max(0.35, h / 1200)
    px = det.pixels
    if board is not None and board.pattern == "chessboard" and det.n_points == board.n_points:
        cv2.drawChessboardCorners(out, (board.cols, board.rows), px.astype(np.float32).reshape(-1, 1, 2), True)
    else:
        for p in px:
            cv2.circle(out, (int(round(p[0] * 16)), int(round(p[1] * 16))), 4 * 16, (0, 200, 0), 1, cv2.LINE_AA, 4)
    step = 1 if det.n_points <= 60 else 5
    for i, p in zip(det.ids[::step], px[::step]):
        cv2.putText(out, str(int(i)), (int(p[0]) + 3, int(p[1]) - 3), cv2.FONT_HERSHEY_SIMPLEX, scale, (255, 80, 0), 1,
                    cv2.LINE_AA)
    label = f"{det.status} {det.n_points} pts" + (f": {det.reason}" if det.reason else "")
    cv2.putText(out, label, (5, int(20 * scale / 0.35 * 0.6) + 10), cv2.FONT_HERSHEY_SIMPLEX, scale * 1.2,
                _COLOURS.get(det.status, (0, 0, 255)), 1, cv2.LINE_AA)
    return out


def overlay_name(index: int, source: str) -> str:
    """``0001_left01.png`` (the index keeps names unique; ``#frame=N`` becomes ``_f000N``)."""
    s = str(source)
    if "#frame=" in s:
        base, frame = s.rsplit("#frame=", 1)
        stem = f"{Path(base).stem}_f{int(frame):06d}"
    else:
        stem = Path(s).stem
    return f"{index + 1:04d}_{stem}.png"


def write_overlay(path: str | Path, image: np.ndarray, det: Detection, board: Board | None = None) -> Path:
    """Draw and write one overlay PNG atomically."""
    ok, buf = cv2.imencode(".png", draw_detection(image, det, board))
    return atomic_write_bytes(path, buf.tobytes(), force=True)
