"""Atomic file writes: write to a temporary file beside the target, then rename.

A reader never sees a half-written result, and an interrupted run leaves the old file intact.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from camchar.errors import InputError, OutputExistsError

__all__ = ["atomic_write_bytes", "atomic_write_text", "atomic_write_json", "check_writable", "check_folder_writable",
           "dumps_json", "json_default", "RawJSON", "raw_json"]


def _umask() -> int:
    """The process's umask, read without changing it where the system tells (Linux)."""
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    old = os.umask(0o022)
    os.umask(old)
    return old


def check_writable(path: str | Path, force: bool = False) -> Path:
    """Check that a file can be written at ``path`` before any work is done.

    Raises
    ------
    OutputExistsError
        ``path`` exists and ``force`` is false.
    InputError
        ``path`` is a folder, a part of it is a file, or its folder cannot be written.
    """
    path = Path(path)
    if path.is_dir():
        raise InputError("is a folder; give a file name", path)
    if path.exists() and not force:
        raise OutputExistsError("exists; pass --force to overwrite it", path)
    check_folder_writable(path.parent)
    return path


def check_folder_writable(folder: str | Path) -> Path:
    """Check that files can be created in ``folder`` (made when missing): its nearest existing
    ancestor must be a writable folder."""
    folder = Path(folder)
    p = folder
    while not p.exists() and p != p.parent:
        p = p.parent
    if p.exists() and not p.is_dir():
        raise InputError("is a file, not a folder", p)
    if not os.access(p, os.W_OK | os.X_OK):
        raise InputError("cannot write into this folder (permission denied)", p)
    return folder


def atomic_write_bytes(path: str | Path, data: bytes, force: bool = True) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file in the same folder, then rename).

    The file gets the mode ``open()`` would give it (``0o666`` less the umask), not the
    temporary file's ``0o600``. An OS error is :class:`InputError` naming ``path`` (never the
    hidden temporary file).
    """
    from camchar.io.textfile import os_error_message

    path = check_writable(path, force)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as e:
        raise InputError(f"cannot write: {os_error_message(e)}", path) from None
    try:
        with os.fdopen(fd, "wb") as f:
            os.fchmod(f.fileno(), 0o666 & ~_umask())
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException as e:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if isinstance(e, OSError):
            raise InputError(f"cannot write: {os_error_message(e)}", path) from None
        raise
    return path


def atomic_write_text(path: str | Path, text: str, force: bool = True) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"), force=force)


def json_default(obj: Any) -> Any:
    """JSON encoder hook for numpy scalars and arrays and paths."""
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"cannot write {type(obj).__name__} as JSON")


def _plain(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def _encode_line(obj: Any) -> str:
    """``obj`` as one line of JSON by the C encoder (numpy values converted, NaN allowed)."""
    return json.JSONEncoder(default=json_default, allow_nan=True).encode(obj)


class RawJSON(str):
    """JSON text that :func:`dumps_json` writes as it is: a large array encoded ahead of time
    (in a worker process, say, so the encoding is off the serial path)."""


def raw_json(obj: Any) -> RawJSON:
    """``obj`` (numbers, lists, arrays; non-finite numbers as ``NaN``) encoded on one line, as
    :func:`dumps_json` would write it.

    Examples
    --------
    >>> print(dumps_json({"a": raw_json(np.array([[1.5, 2.0]]))}))
    {
      "a": [[1.5, 2.0]]
    }
    """
    return RawJSON(_encode_line(_plain(obj)))


def dumps_json(obj: Any, indent: int = 2) -> str:
    """JSON text with objects indented and arrays of numbers kept on one line.

    ``json.dumps(indent=...)`` puts every number of a residual array on its own line and runs
    in pure Python (seconds for a calibration's per-point residuals); here only the nesting of
    objects is indented and each array that holds no object is written by the C encoder.

    Examples
    --------
    >>> print(dumps_json({"a": [[1, 2], [3, 4]], "b": {"c": [1.5, None]}, "d": [{"e": 1}]}))
    {
      "a": [[1, 2], [3, 4]],
      "b": {
        "c": [1.5, null]
      },
      "d": [
        {
          "e": 1
        }
      ]
    }
    """
    line = _encode_line
    text = json.encoder.encode_basestring_ascii

    def enc(o, level):
        o = _plain(o)
        t = type(o)
        if t is str:  # the common leaves, without the encoder's set-up
            return text(o)
        if t is RawJSON:
            return o
        if t is int or t is float and math.isfinite(o):
            return repr(o)
        pad, inner = " " * (indent * level), " " * (indent * (level + 1))
        if isinstance(o, dict):
            if not o:
                return "{}"
            items = (f"{inner}{text(str(k))}: {enc(v, level + 1)}" for k, v in o.items())
            return "{\n" + ",\n".join(items) + "\n" + pad + "}"
        # an array of numbers (its first item a number) is one line; a list holding objects is indented
        if isinstance(o, (list, tuple)) and o and not isinstance(o[0], (int, float)) and \
                any(isinstance(v, dict) for v in o):
            return "[\n" + ",\n".join(inner + enc(v, level + 1) for v in o) + "\n" + pad + "]"
        return line(o)

    return enc(obj, 0)


def atomic_write_json(path: str | Path, obj: Any, force: bool = True) -> Path:
    """Write ``obj`` as indented JSON atomically (numpy values converted; see :func:`dumps_json`)."""
    return atomic_write_text(path, dumps_json(obj) + "\n", force=force)
