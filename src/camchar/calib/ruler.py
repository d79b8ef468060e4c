"""The study's "ruler" method: angle per pixel from one chessboard square at a measured distance.

SYNOPSIS
--------
>>> r = ruler_ifov(0.026, 74, 78, 0.15)
>>> round(r["x"]["ifov_mrad"], 4), round(r["y"]["ifov_mrad"], 4)
(2.3423, 2.2222)
>>> [round(v, 4) for v in r["x"]["study_extremes_mrad"]], [round(v, 4) for v in r["y"]["study_extremes_mrad"]]
([2.294, 2.393], [2.1793, 2.2671])

A chessboard of known square size, held flat and square-on to the camera at a measured
distance ``L`` from the lens; the pixels across the complete square nearest the image centre
are counted and ``ifov = (square / pixels) / L`` radians per pixel.

Error bounds: the study combined the tolerances in two ways, all at their plus limits
(``L + tape``, ``square + ruler``, ``pixels + err``) and all at their minus limits; these
"study extremes" are reproduced exactly. Because the tolerances of ``L`` and ``pixels`` pull the
other way from that of the square, those two are *not* the widest bounds: the worst case over
all eight combinations is reported beside them (``worst_case_mrad``), and so is the
first-order (root-sum-square) relative uncertainty.

Why the result is biased for a wide lens close up: ``L`` is measured to the front of the lens,
but the pinhole sits at the entrance pupil, some millimetres behind (at 0.15 m, 3 mm is 2 %);
the lens is not a pinhole (distortion changes the angle per pixel across the field, and a
square 74 px wide already spans several degrees); and a single square reads a local scale
only. The study's close and far measurements of one camera disagreed by about 12 %.
``camchar calibrate`` fits a full lens model with uncertainties instead.

References
----------
- 2008 Cranfield University MSc thesis (College of Aeronautics), Experiment 1.
- Hobbs, S. E. (2003). Cranfield College of Aeronautics Report 208 ("angle per pixel").
"""

from __future__ import annotations

import itertools

import numpy as np

from camchar.errors import InputError

__all__ = ["ifov_from_counts", "ifov_bounds", "ruler_ifov", "measure_centre_square", "BIAS_NOTE"]

BIAS_NOTE = (
    "The ruler method is biased for a wide lens close up: the distance is measured to the lens front, "
    "not to its entrance pupil (a few mm at 0.15 m is a few %); the lens is not a pinhole, so distortion "
    "makes the angle per pixel vary across the field and one square gives only a local scale; and a "
    "tilt of the board changes the count. The study's close (0.16 m) and far (0.57 m) results for one "
    "camera differ by about 12 %. Use `camchar calibrate` for a full lens model with uncertainties."
)


def ifov_from_counts(square_m, pixels, distance_m):
    """Angle per pixel (rad): ``square / pixels / distance``.

    Parameters
    ----------
    square_m : float or array_like
        Square size (m).
    pixels : float or array_like
        Pixels across the square.
    distance_m : float or array_like
        Distance from the lens to the board (m).

    References
    ----------
    - 2008 Cranfield University MSc thesis (College of Aeronautics), Experiment 1.

    Examples
    --------
    >>> round(ifov_from_counts(0.026, 24, 0.57) * 1e3, 4), round(ifov_from_counts(0.026, 84, 0.16) * 1e3, 4)
    (1.9006, 1.9345)
    """
    s, p, d = (np.asarray(v, dtype=float) for v in (square_m, pixels, distance_m))
    if not all(np.all(np.isfinite(v)) for v in (s, p, d)):
        raise InputError("square size, pixel count and distance must be finite numbers")
    if np.any(s <= 0) or np.any(p <= 0) or np.any(d <= 0):
        raise InputError("square size, pixel count and distance must be positive")
    out = s / p / d
    return float(out) if out.ndim == 0 else out


def ifov_bounds(square_m, pixels, distance_m, tape_m=0.002, ruler_m=0.0005, pixel_err=2.0) -> dict:
    """Nominal angle per pixel and its bounds from the measurement tolerances.

    Returns
    -------
    dict
        ``ifov_mrad``; ``study_extremes_mrad`` (all tolerances +, all -) with their
        ``study_extremes_percent``; ``worst_case_mrad`` (min, max over the 8 combinations) with
        ``worst_case_percent``; ``rss_percent`` (root-sum-square of the relative tolerances);
        ``combinations`` (each sign triple with its value).

    Examples
    --------
    >>> b = ifov_bounds(0.026, 74, 0.15)
    >>> [round(v, 2) for v in b["study_extremes_percent"]], [round(v, 2) for v in b["worst_case_percent"]]
    ([-2.06, 2.16], [-5.76, 6.17])
    """
    nom = ifov_from_counts(square_m, pixels, distance_m)
    combos = []
    for sL, sS, sP in itertools.product((1, -1), repeat=3):
        v = ifov_from_counts(square_m + sS * ruler_m, pixels + sP * pixel_err, distance_m + sL * tape_m)
        combos.append({"distance": sL, "square": sS, "pixels": sP, "ifov_mrad": v * 1e3,
                       "percent": (v / nom - 1) * 100})
    plus = ifov_from_counts(square_m + ruler_m, pixels + pixel_err, distance_m + tape_m)
    minus = ifov_from_counts(square_m - ruler_m, pixels - pixel_err, distance_m - tape_m)
    vals = np.array([c["ifov_mrad"] for c in combos])
    rss = np.sqrt((tape_m / distance_m) ** 2 + (ruler_m / square_m) ** 2 + (pixel_err / pixels) ** 2)
    return {
        "ifov_mrad": nom * 1e3,
        "study_extremes_mrad": [plus * 1e3, minus * 1e3],
        "study_extremes_percent": [(plus / nom - 1) * 100, (minus / nom - 1) * 100],
        "worst_case_mrad": [float(vals.min()), float(vals.max())],
        "worst_case_percent": [float(vals.min() / (nom * 1e3) - 1) * 100, float(vals.max() / (nom * 1e3) - 1) * 100],
        "rss_percent": float(rss * 100),
        "combinations": combos,
    }


def ruler_ifov(square_m, pixels_x, pixels_y, distance_m, tape_m=0.002, ruler_m=0.0005, pixel_err=2.0) -> dict:
    """The study's ruler method in x and y, with bounds (see :func:`ifov_bounds`) and the bias note."""
    return {
        "square_m": float(square_m), "distance_m": float(distance_m),
        "tolerances": {"tape_m": tape_m, "ruler_m": ruler_m, "pixel_err": pixel_err},
        "x": dict(pixels=float(pixels_x), **ifov_bounds(square_m, pixels_x, distance_m, tape_m, ruler_m, pixel_err)),
        "y": dict(pixels=float(pixels_y), **ifov_bounds(square_m, pixels_y, distance_m, tape_m, ruler_m, pixel_err)),
        "note": BIAS_NOTE,
    }


def _find_board(gray: np.ndarray, cols: int | None, rows: int | None) -> np.ndarray:
    """``(R, C, 2)`` corner grid of the chessboard in ``gray`` (any size when cols/rows are None)."""
    import cv2

    try:  # the detection module's detector (known board size), when it provides one
        from camchar.detect.chessboard import detect_chessboard
    except ImportError:
        detect_chessboard = None
    if detect_chessboard is not None and cols and rows:
        det = detect_chessboard(gray, cols, rows)
        if getattr(det, "status", "") == "found":
            return np.asarray(det.pixels, dtype=float).reshape(rows, cols, 2)
        raise InputError(det.reason or f"no {cols}x{rows} chessboard found")
    size = (cols, rows) if cols and rows else (3, 3)
    flags = cv2.CALIB_CB_EXHAUSTIVE | cv2.CALIB_CB_ACCURACY | cv2.CALIB_CB_LARGER
    ok, corners, meta = cv2.findChessboardCornersSBWithMeta(gray, size, flags)
    if not ok or corners is None:
        raise InputError("no chessboard found in the image")
    R, C = meta.shape
    pts = corners.reshape(-1, 2).astype(float)
    if pts.shape[0] != R * C:
        raise InputError("chessboard found but its corner grid is incomplete")
    return pts.reshape(R, C, 2)


def measure_centre_square(image: np.ndarray, cols: int | None = None, rows: int | None = None) -> dict:
    """Width and height (px) of the complete chessboard square nearest the image centre.

    Parameters
    ----------
    image : (H, W[, 3]) ndarray
        The photo of the board, square-on.
    cols, rows : int, optional
        Inner corners of the board; default: any size (OpenCV's ``CALIB_CB_LARGER``).

    Returns
    -------
    dict
        ``width_px`` and ``height_px`` (means of the square's two horizontal and two vertical
        edges), ``corners_px`` (4, 2), ``centre_px`` and ``offset_from_centre_px``.
    """
    import cv2

    img = np.asarray(image)
    gray = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY) if img.ndim == 3 else img
    if gray.dtype != np.uint8:
        gray = np.clip(gray, 0, 255).astype(np.uint8)
    G = _find_board(gray, cols, rows)
    h, w = gray.shape[:2]
    c = np.array([(w - 1) / 2, (h - 1) / 2])
    cells = (G[:-1, :-1] + G[1:, :-1] + G[:-1, 1:] + G[1:, 1:]) / 4
    i, j = np.unravel_index(np.argmin(np.linalg.norm(cells - c, axis=-1)), cells.shape[:2])
    a = (np.linalg.norm(G[i, j + 1] - G[i, j]) + np.linalg.norm(G[i + 1, j + 1] - G[i + 1, j])) / 2
    b = (np.linalg.norm(G[i + 1, j] - G[i, j]) + np.linalg.norm(G[i + 1, j + 1] - G[i, j + 1])) / 2
    along = G[i, j + 1] - G[i, j]
    width, height = (a, b) if abs(along[0]) >= abs(along[1]) else (b, a)
    quad = np.array([G[i, j], G[i, j + 1], G[i + 1, j + 1], G[i + 1, j]])
    return {"width_px": float(width), "height_px": float(height), "corners_px": quad,
            "centre_px": cells[i, j], "offset_from_centre_px": float(np.linalg.norm(cells[i, j] - c)),
            "board_corners": G.shape[:2][::-1]}
