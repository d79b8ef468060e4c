"""One entry point for every pattern: ``detect_board(image, board)``.

Examples
--------
>>> sorted(DETECTORS)
['acircles', 'charuco', 'chessboard', 'dots']
"""

from __future__ import annotations

import numpy as np

from camchar.detect.charuco import detect_charuco
from camchar.detect.chessboard import detect_chessboard
from camchar.detect.dots import detect_dots
from camchar.detect.result import Detection
from camchar.targets import Board

__all__ = ["DETECTORS", "detect_board"]


def _chessboard(image, board, **kw):
    return detect_chessboard(image, board.cols, board.rows, board.spacing_m, **kw)


#: pattern -> detector(image, board, **options) -> Detection
DETECTORS = {"chessboard": _chessboard, "charuco": detect_charuco, "dots": detect_dots, "acircles": detect_dots}


def detect_board(image: np.ndarray, board: Board, **options) -> Detection:
    """Detect ``board`` in ``image`` with the detector registered for its pattern."""
    return DETECTORS[board.pattern](image, board, **options)
