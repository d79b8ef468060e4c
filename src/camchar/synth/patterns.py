"""Board patterns as reflectance functions of board-plane coordinates.

Each shader maps board-frame points ``(x, y)`` in metres (z = 0 plane of
:class:`camchar.targets.Board`, feature 0 at the origin) to reflectance in ``[0, 1]``
(0 = black ink, 1 = white paper), NaN off the printed sheet. The renderer averages the
shader over supersamples of each pixel, which antialiases the edges.

* chessboard: squares of ``spacing_m`` around the ``cols x rows`` inner corners, the
  square beyond feature 0 black (as OpenCV's ``pattern.png``), one white square of margin.
* dots / acircles: black discs of ``dot_diameter`` at :meth:`Board.object_points`, one pitch
  of white margin.
* charuco: OpenCV's own board image (``cv2.aruco.CharucoBoard.generateImage``) sampled
  bilinearly; feature 0 (ChArUco corner 0) at the board origin.

References
----------
- OpenCV, ``cv2.aruco.CharucoBoard`` and the calibration pattern generator
  (``doc/pattern_tools/gen_pattern.py``): pattern layouts.

Examples
--------
>>> import numpy as np
>>> from camchar.targets import Board
>>> b = Board("chessboard", 3, 2, 0.01)
>>> shade(b, np.array([-0.005, 0.005, 0.035, 0.05]), np.array([-0.005, -0.005, 0.025, 0.0])).tolist()
[0.0, 1.0, 1.0, nan]
"""

from __future__ import annotations

import functools

import cv2
import numpy as np

from camchar.targets import Board

__all__ = ["SHADERS", "shade", "sheet_bounds", "charuco_board"]

#: White margin around the pattern, in units of ``spacing_m``.
MARGIN_SPACINGS = 1.0


def sheet_bounds(board: Board) -> tuple[float, float, float, float]:
    """``(x0, x1, y0, y1)`` of the printed sheet in board metres."""
    s = float(board.spacing_m)
    pts = board.object_points()
    x1, y1 = pts[:, 0].max(), pts[:, 1].max()
    if board.pattern in ("chessboard", "charuco"):
        m = s * (1 + MARGIN_SPACINGS)  # one square, then the white margin
    else:
        m = s * MARGIN_SPACINGS
    return -m, x1 + m, -m, y1 + m


def _off_sheet(board, x, y):
    x0, x1, y0, y1 = sheet_bounds(board)
    return ~((x >= x0) & (x <= x1) & (y >= y0) & (y <= y1))


def _chessboard(board: Board, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    s = float(board.spacing_m)
    i = np.floor(x / s) + 1  # square index; 0 = the column of squares left of feature 0
    j = np.floor(y / s) + 1
    inside = (i >= 0) & (i <= board.cols) & (j >= 0) & (j <= board.rows)
    black = inside & (((i + j) % 2) == 0)
    return np.where(black, 0.0, 1.0).astype(np.float32)


def _dots(board: Board, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    s = float(board.spacing_m)
    r = board.dot_diameter / 2
    # Nearest dot: row by rounding y, then column within the row (acircles rows are offset).
    j = np.clip(np.rint(y / s), 0, board.rows - 1)
    if board.pattern == "acircles":
        off = j % 2
        c = np.clip(np.rint((x / s - off) / 2), 0, board.cols - 1)
        cx = (2 * c + off) * s
    else:
        c = np.clip(np.rint(x / s), 0, board.cols - 1)
        cx = c * s
    d2 = (x - cx) ** 2 + (y - j * s) ** 2
    return np.where(d2 <= r * r, 0.0, 1.0).astype(np.float32)


@functools.cache
def _charuco_image(cols, rows, spacing_m, marker_m, dictionary, ppm):
    board = charuco_board(Board("charuco", cols, rows, spacing_m, marker_size_m=marker_m, dictionary=dictionary))
    img = board.generateImage(((cols + 1) * ppm, (rows + 1) * ppm), marginSize=0, borderBits=1)
    return img.astype(np.float32) / 255.0


def charuco_board(board: Board):
    """The ``cv2.aruco.CharucoBoard`` of a camchar ChArUco :class:`Board`.

    ``board.cols x board.rows`` are the inner corners, so OpenCV gets
    ``(cols + 1, rows + 1)`` squares.
    """
    name = board.dictionary
    if not hasattr(cv2.aruco, name):
        from camchar.errors import InputError

        raise InputError(f"unknown ArUco dictionary {name!r} (e.g. DICT_6X6_250, DICT_4X4_50)")
    d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))
    return cv2.aruco.CharucoBoard((board.cols + 1, board.rows + 1), float(board.spacing_m),
                                  float(board.marker_size), d)


def _charuco(board: Board, x: np.ndarray, y: np.ndarray, ppm: int = 64) -> np.ndarray:
    s = float(board.spacing_m)
    img = _charuco_image(board.cols, board.rows, s, board.marker_size, board.dictionary, ppm)
    # OpenCV's corner 0 is at (s, s) of the generated image; image pixel k covers [k, k+1).
    u = ((x + s) * (ppm / s) - 0.5).astype(np.float32)
    v = ((y + s) * (ppm / s) - 0.5).astype(np.float32)
    out = cv2.remap(img, u, v, interpolation=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=1.0)
    return out


#: pattern name -> shader(board, x, y) -> reflectance (same shape as x).
SHADERS = {"chessboard": _chessboard, "dots": _dots, "acircles": _dots, "charuco": _charuco}


def shade(board: Board, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Reflectance of ``board`` at board points ``(x, y)`` (metres); NaN off the sheet.

    Parameters
    ----------
    board : Board
    x, y : ndarray
        Board-plane coordinates, any (equal) shape; NaN entries give NaN.

    Returns
    -------
    reflectance : ndarray, float32, same shape as ``x``
    """
    x = np.asarray(x)
    y = np.asarray(y)
    shape = x.shape
    if board.pattern == "charuco" and x.ndim != 2:
        x2, y2 = x.reshape(1, -1), y.reshape(1, -1)
    else:
        x2, y2 = x, y
    with np.errstate(invalid="ignore"):
        out = SHADERS[board.pattern](board, np.nan_to_num(x2, nan=1e9), np.nan_to_num(y2, nan=1e9)).reshape(shape)
        out = np.where(_off_sheet(board, x, y), np.float32(np.nan), out)
    return out.astype(np.float32)
