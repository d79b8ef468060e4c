"""Detections: what a detector found in each view, and the file that stores them.

The detections file (``camchar.detections/1``, JSON) is what ``camchar detect`` writes and
``camchar calibrate`` reads, so detection is not repeated::

    {
      "schema": "camchar.detections/1",
      "board": {"pattern": "chessboard", "cols": 9, "rows": 6, "spacing_m": 0.026, ...},
      "image_size": [768, 576],            # common size of the usable views (null if none)
      "created": "2026-12-12T20:30:00Z",
      "views": [
        {"image": "img/0001.png", "status": "found", "reason": "",
         "image_size": [768, 576],
         "ids": [0, 1, ...],                # feature ids: row * cols + col on the board
         "pixels": [[col, row], ...],       # subpixel feature positions
         "object_points": [[x, y, z], ...]} # board-frame metres (z = 0 for planar boards)
      ]
    }

``status`` is one of ``found``, ``partial`` (some features, e.g. ChArUco near an edge),
``not-found``, ``unreadable``, ``wrong-size``.

Examples
--------
>>> import numpy as np
>>> from camchar.targets import Board
>>> b = Board("chessboard", 3, 2, 0.01)
>>> v = Detection("a.png", "found", image_size=(64, 48), ids=np.arange(6),
...               pixels=np.zeros((6, 2)), object_points=b.object_points())
>>> s = DetectionSet(b, [v])
>>> DetectionSet.from_dict(s.to_dict()).views[0].n_points
6
"""

from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from camchar.errors import InputError
from camchar.io.atomic import atomic_write_json
from camchar.io.jsonfile import read_json
from camchar.targets import Board

__all__ = ["Detection", "DetectionSet", "STATUSES", "save_detections", "load_detections", "SCHEMA"]

SCHEMA = "camchar.detections/1"
STATUSES = ("found", "partial", "not-found", "unreadable", "wrong-size")


@dataclass
class Detection:
    """Features found in one view (image or video frame)."""

    image: str
    status: str
    reason: str = ""
    image_size: tuple[int, int] | None = None
    ids: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    pixels: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    object_points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.status not in STATUSES:
            raise InputError(f"unknown detection status {self.status!r}", self.image)
        self.ids = np.asarray(self.ids, dtype=int).reshape(-1)
        self.pixels = np.asarray(self.pixels, dtype=float).reshape(-1, 2)
        self.object_points = np.asarray(self.object_points, dtype=float).reshape(-1, 3)
        if not (len(self.ids) == len(self.pixels) == len(self.object_points)):
            raise InputError(
                f"ids, pixels and object_points differ in length "
                f"({len(self.ids)}, {len(self.pixels)}, {len(self.object_points)})", self.image)
        if self.image_size is not None:
            self.image_size = (int(self.image_size[0]), int(self.image_size[1]))

    @property
    def usable(self) -> bool:
        return self.status in ("found", "partial") and self.n_points > 0

    @property
    def n_points(self) -> int:
        return int(self.ids.size)

    def to_dict(self) -> dict[str, Any]:
        d = {
            "image": self.image, "status": self.status, "reason": self.reason,
            "image_size": None if self.image_size is None else list(self.image_size),
            "ids": self.ids.tolist(), "pixels": self.pixels.tolist(),
            "object_points": self.object_points.tolist(),
        }
        if self.meta:
            d["meta"] = self.meta
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any], source: str | None = None) -> "Detection":
        try:
            det = cls(
                image=str(d["image"]), status=str(d["status"]), reason=str(d.get("reason", "")),
                image_size=d.get("image_size"), ids=d.get("ids", []), pixels=d.get("pixels", []),
                object_points=d.get("object_points", []), meta=d.get("meta", {}),
            )
        except KeyError as e:
            raise InputError(f"a view lacks {e.args[0]!r}", source) from None
        for name in ("pixels", "object_points"):
            if not np.all(np.isfinite(getattr(det, name))):
                raise InputError(f"view {det.image!r} has non-finite {name} (NaN or inf)", source)
        return det


@dataclass
class DetectionSet:
    """All views of one board, plus where they came from."""

    board: Board
    views: list[Detection]
    image_size: tuple[int, int] | None = None
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.image_size is None:
            sizes = {v.image_size for v in self.views if v.usable and v.image_size}
            if len(sizes) == 1:
                self.image_size = sizes.pop()
        if self.image_size is not None:
            self.image_size = (int(self.image_size[0]), int(self.image_size[1]))

    @property
    def usable(self) -> list[Detection]:
        return [v for v in self.views if v.usable]

    def counts(self) -> dict[str, int]:
        out = {s: 0 for s in STATUSES}
        for v in self.views:
            out[v.status] += 1
        return out

    def to_dict(self) -> dict[str, Any]:
        return {
            "schema": SCHEMA,
            "board": self.board.to_dict(),
            "image_size": None if self.image_size is None else list(self.image_size),
            "created": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
            "meta": self.meta,
            "views": [v.to_dict() for v in self.views],
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any], source: str | None = None) -> "DetectionSet":
        if not isinstance(d, dict) or d.get("schema") != SCHEMA:
            raise InputError(f"not a camchar detections file (schema {SCHEMA!r} expected)", source)
        board = Board.from_dict(d["board"])
        views = [Detection.from_dict(v, source) for v in d.get("views", [])]
        return cls(board, views, image_size=d.get("image_size"), meta=d.get("meta", {}))


def save_detections(path: str | Path, detections: DetectionSet, force: bool = False) -> Path:
    """Write ``detections`` atomically as JSON; refuse to overwrite unless ``force``."""
    return atomic_write_json(path, detections.to_dict(), force=force)


def load_detections(path: str | Path) -> DetectionSet:
    """Read a detections file, with a clear error naming the file when it is not one."""
    return DetectionSet.from_dict(read_json(path), str(path))
