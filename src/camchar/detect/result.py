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
from camchar.io.numbers import check_image_size, check_int, check_number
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
    def from_dict(cls, d: dict[str, Any], source: str | None = None, index: int | None = None) -> "Detection":
        """A view from its :meth:`to_dict` form, every field checked (types, shapes, finite values).

        Raises
        ------
        InputError
            Naming ``source`` and the view (its index and image) for a missing key, a value of the
            wrong type, null or non-finite numbers, or pixels far outside the image.
        """
        where = f"view {index + 1}" if index is not None else "a view"
        if not isinstance(d, dict):
            raise InputError(f"{where} must be an object, got {type(d).__name__}", source)
        for k in ("image", "status"):
            if not isinstance(d.get(k), str):
                raise InputError(f"{where} lacks {k!r} (a string)" if k not in d else
                                 f"{where}: {k!r} must be a string", source)
        where = f"{where} ({d['image'][:80]!r})"
        size = d.get("image_size")
        if size is not None:
            size = _check_size(size, f"{where}: image_size", source)
        status = d["status"]
        if status not in STATUSES:
            raise InputError(f"{where}: unknown detection status {status!r}; known: {', '.join(STATUSES)}", source)
        usable = status in ("found", "partial")
        arrays = {}
        for name, width in (("ids", 1), ("pixels", 2), ("object_points", 3)):
            if name not in d and usable:
                raise InputError(f"{where} lacks {name!r}", source)
            arrays[name] = _number_array(d.get(name, []), width, f"{where}: {name}", source)
        ids = arrays["ids"].reshape(-1)
        lengths = (ids.size, len(arrays["pixels"]), len(arrays["object_points"]))
        if len(set(lengths)) > 1:
            raise InputError(f"{where}: ids, pixels and object_points differ in length {lengths}", source)
        if ids.size and (np.any(ids != np.round(ids)) or np.any(ids < 0)):
            raise InputError(f"{where}: ids must be whole numbers >= 0", source)
        if size is not None and arrays["pixels"].size:
            px, (w, h) = arrays["pixels"], size
            if np.any(px < -0.5 * w) or np.any(px[:, 0] > 1.5 * w) or np.any(px[:, 1] > 1.5 * h):
                raise InputError(f"{where}: pixels lie far outside the {w} x {h} image", source)
        meta = d.get("meta", {})
        reason = d.get("reason", "")
        return cls(image=d["image"], status=status, reason=str(reason) if reason is not None else "",
                   image_size=size, ids=ids.astype(int), pixels=arrays["pixels"],
                   object_points=arrays["object_points"], meta=meta if isinstance(meta, dict) else {})


def _check_size(size, what: str, source) -> tuple[int, int]:
    return check_image_size(size, source, what=what)


def _number_array(value, width: int, what: str, source) -> np.ndarray:
    """``(N, width)`` float array of a JSON list (of numbers, or of ``width``-lists), all finite."""
    if not isinstance(value, list):
        raise InputError(f"{what} must be a list, got {type(value).__name__ if value is not None else 'null'}", source)
    try:  # the common case at array speed; the loop below finds what is wrong otherwise
        a = np.array(value)
        if a.dtype.kind in "iuf" and (a.shape == (len(value), width) or width == 1 and a.ndim == 1) and \
                np.all(np.abs(a) <= 1e7):
            return a.astype(float).reshape(-1, width)
    except (ValueError, TypeError, OverflowError):
        pass
    rows = value if width > 1 else [[v] for v in value]
    for k, r in enumerate(rows):
        if not isinstance(r, list) or len(r) != width:
            raise InputError(f"{what}: item {k + 1} must be {width} numbers, got {str(r)[:40]}", source)
        for v in r:
            check_number(v, f"{what}: item {k + 1}", source, limit=1e7)
    return np.array(rows, dtype=float).reshape(-1, width)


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
        board = _board(d.get("board"), source)
        views = d.get("views", [])
        if not isinstance(views, list):
            raise InputError("'views' must be a list of views", source)
        views = [Detection.from_dict(v, source, k) for k, v in enumerate(views)]
        size = d.get("image_size")
        if size is not None:
            size = _check_size(size, "image_size", source)
        meta = d.get("meta", {})
        return cls(board, views, image_size=size, meta=meta if isinstance(meta, dict) else {})


def _board(d, source) -> Board:
    """The board of a detections file, each field checked."""
    if not isinstance(d, dict):
        raise InputError("lacks the 'board' description" if d is None else "'board' must be an object", source)
    for k in ("pattern", "cols", "rows", "spacing_m"):
        if k not in d:
            raise InputError(f"the board description lacks {k!r}", source)
    if not isinstance(d["pattern"], str):
        raise InputError("board pattern must be a name", source)
    fields = dict(d, cols=check_int(d["cols"], "board cols", source, low=2, high=10_000),
                  rows=check_int(d["rows"], "board rows", source, low=2, high=10_000),
                  spacing_m=check_number(d["spacing_m"], "board spacing_m", source, low=0, low_open=True, high=100))
    for k in ("dot_diameter_m", "marker_size_m"):
        if fields.get(k) is not None:
            fields[k] = check_number(fields[k], f"board {k}", source, low=0, low_open=True, high=100)
    if fields.get("dictionary") is not None and not isinstance(fields["dictionary"], str):
        raise InputError("board dictionary must be a name", source)
    try:
        return Board.from_dict(fields)
    except InputError as e:
        raise InputError(e.message, source) from None
    except (TypeError, ValueError):
        raise InputError("malformed board description", source) from None


def save_detections(path: str | Path, detections: DetectionSet, force: bool = False) -> Path:
    """Write ``detections`` atomically as JSON; refuse to overwrite unless ``force``."""
    return atomic_write_json(path, detections.to_dict(), force=force)


def load_detections(path: str | Path) -> DetectionSet:
    """Read a detections file, with a clear error naming the file when it is not one."""
    return DetectionSet.from_dict(read_json(path), str(path))
