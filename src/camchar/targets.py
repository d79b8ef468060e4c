"""Calibration targets: board geometry in the board's own frame.

A board lies in its z = 0 plane; x runs along the columns, y along the rows (metres).
``cols`` and ``rows`` count *features* (inner corners of a chessboard, dots of a grid,
ChArUco inner corners), as OpenCV's ``patternSize`` does.

Examples
--------
>>> b = Board("chessboard", cols=9, rows=6, spacing_m=0.026)
>>> b.object_points().shape
(54, 3)
>>> b.object_points()[[0, 1, 9]].tolist()
[[0.0, 0.0, 0.0], [0.026, 0.0, 0.0], [0.0, 0.026, 0.0]]
>>> Board("acircles", cols=4, rows=11, spacing_m=0.02).object_points()[:3, :2].round(3).tolist()
[[0.0, 0.0], [0.04, 0.0], [0.08, 0.0]]
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from camchar.errors import InputError

__all__ = ["Board", "PATTERNS"]

#: Pattern names accepted everywhere (``--pattern``).
PATTERNS = ("chessboard", "charuco", "dots", "acircles")


@dataclass(frozen=True)
class Board:
    """A planar calibration target.

    Parameters
    ----------
    pattern : {"chessboard", "charuco", "dots", "acircles"}
    cols, rows : int
        Features per row and per column (OpenCV ``patternSize`` = ``(cols, rows)``).
        For ChArUco, the number of *squares* is ``cols + 1`` by ``rows + 1``.
    spacing_m : float
        Square size (chessboard, ChArUco) or dot pitch (dots); for ``acircles`` the distance
        between neighbouring dots in one row is ``2 * spacing_m`` (OpenCV's convention).
    dot_diameter_m : float, optional
        Dot diameter (dot grids); default ``spacing_m / 2``.
    marker_size_m : float, optional
        ChArUco marker side; default ``0.7 * spacing_m``.
    dictionary : str
        ChArUco dictionary name, e.g. ``"DICT_6X6_250"``.
    """

    pattern: str
    cols: int
    rows: int
    spacing_m: float
    dot_diameter_m: float | None = None
    marker_size_m: float | None = None
    dictionary: str = "DICT_6X6_250"
    extra: dict = field(default_factory=dict, compare=False)

    def __post_init__(self):
        if self.pattern not in PATTERNS:
            raise InputError(f"unknown pattern {self.pattern!r}; use one of {', '.join(PATTERNS)}")
        if int(self.cols) < 2 or int(self.rows) < 2:
            raise InputError(f"a board needs at least 2 x 2 features, got {self.cols} x {self.rows}")
        if not (self.spacing_m > 0 and np.isfinite(self.spacing_m)):
            raise InputError(f"spacing must be a positive length in metres, got {self.spacing_m}")

    @property
    def n_points(self) -> int:
        return int(self.cols) * int(self.rows)

    @property
    def dot_diameter(self) -> float:
        return float(self.dot_diameter_m if self.dot_diameter_m is not None else self.spacing_m / 2)

    @property
    def marker_size(self) -> float:
        return float(self.marker_size_m if self.marker_size_m is not None else 0.7 * self.spacing_m)

    def object_points(self) -> np.ndarray:
        """``(rows * cols, 3)`` feature positions, row-major (id = row * cols + col)."""
        c, r = np.meshgrid(np.arange(self.cols), np.arange(self.rows))
        c = c.ravel().astype(float)
        r = r.ravel().astype(float)
        s = float(self.spacing_m)
        if self.pattern == "acircles":
            # OpenCV's asymmetric grid: row r is shifted by one pitch on odd rows.
            x = (2 * c + (r % 2)) * s
            y = r * s
        else:
            x, y = c * s, r * s
        return np.column_stack([x, y, np.zeros_like(x)])

    def size_m(self) -> tuple[float, float]:
        """Extent of the feature grid ``(width, height)`` in metres."""
        p = self.object_points()
        return float(np.ptp(p[:, 0])), float(np.ptp(p[:, 1]))

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d.pop("extra")
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "Board":
        keys = {"pattern", "cols", "rows", "spacing_m", "dot_diameter_m", "marker_size_m", "dictionary"}
        missing = {"pattern", "cols", "rows", "spacing_m"} - set(d)
        if missing:
            raise InputError(f"board description lacks {', '.join(sorted(missing))}")
        return cls(**{k: v for k, v in d.items() if k in keys})
