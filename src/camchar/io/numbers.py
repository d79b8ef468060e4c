"""Finite-number parsing and range checks at the edge: options and every number read from a file.

One helper for every reader and command, so that ``nan``, ``inf``, ``1e300`` where a pixel is
meant, or a negative distance are refused with one message naming the file and line (or the
option) instead of travelling on to a ``nan`` result.

Examples
--------
>>> parse_number("2.5", "x_m")
2.5
>>> parse_number("nan", "col", "pts.csv", 3)
Traceback (most recent call last):
...
camchar.errors.InputError: pts.csv:3: col is not a finite number ('nan')
>>> check_number(-1.0, "--distance", low=0, low_open=True)
Traceback (most recent call last):
...
camchar.errors.InputError: --distance must be > 0, got -1
"""

from __future__ import annotations

import math
from typing import Any

from camchar.errors import InputError

__all__ = ["parse_number", "check_number", "parse_int", "check_int", "check_image_size", "LIMIT", "MAX_SIDE_PX"]

#: Largest magnitude accepted where no tighter bound applies: beyond it products of two
#: values overflow double precision (1e154 squared is 1e308).
LIMIT = 1e150
#: Largest image side accepted from a file (pixels).
MAX_SIDE_PX = 100_000


def _text(v: Any) -> str:
    """``repr`` of a value for a message, long strings cut."""
    return repr(v[:40] + ("..." if len(v) > 40 else "")) if isinstance(v, str) else repr(v)[:60]


def _bounds(v: float, what: str, path, line, low, high, low_open, high_open) -> float:
    def shown(x):
        return f"{x:g}"

    if low is not None and (v < low or (low_open and v == low)):
        op = ">" if low_open else ">="
        raise InputError(f"{what} must be {op} {shown(low)}, got {shown(v)}", path, line)
    if high is not None and (v > high or (high_open and v == high)):
        op = "<" if high_open else "<="
        raise InputError(f"{what} must be {op} {shown(high)}, got {shown(v)}", path, line)
    return v


def check_number(value: Any, what: str, path=None, line: int | None = None, *, low: float | None = None,
                 high: float | None = None, low_open: bool = False, high_open: bool = False,
                 limit: float = LIMIT) -> float:
    """``float(value)`` when it is a finite number within the bounds, else :class:`InputError`.

    Parameters
    ----------
    value : number (``bool`` and strings are refused: see :func:`parse_number` for text)
    what : str
        The field or option named in the message (``"fx"``, ``"--distance"``).
    path, line : optional
        Where the value came from.
    low, high : float, optional
        Bounds; ``low_open`` / ``high_open`` make them strict.
    limit : float
        Largest magnitude accepted (default :data:`LIMIT`).

    Examples
    --------
    >>> check_number(3, "cols", low=1)
    3.0
    >>> check_number(True, "fx")
    Traceback (most recent call last):
    ...
    camchar.errors.InputError: fx must be a number, got True
    """
    if value is None or isinstance(value, (bool, str, bytes)):
        raise InputError(f"{what} must be a number, got {_text(value)}", path, line)
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{what} must be a number, got {_text(value)}", path, line) from None
    if not math.isfinite(v):
        raise InputError(f"{what} must be a finite number, got {v}", path, line)
    if abs(v) > limit:
        raise InputError(f"{what} is out of range ({v:g}; the largest magnitude accepted is {limit:g})", path, line)
    return _bounds(v, what, path, line, low, high, low_open, high_open)


def parse_number(text: Any, what: str, path=None, line: int | None = None, **bounds) -> float:
    """Parse the text of one number read from a file (see :func:`check_number` for ``bounds``).

    Examples
    --------
    >>> parse_number(" 1e300 ", "coefficient 1", "cam.imagecal.txt", 12)
    Traceback (most recent call last):
    ...
    camchar.errors.InputError: cam.imagecal.txt:12: coefficient 1 is out of range (1e+300; the largest magnitude
    accepted is 1e+150)
    """
    if not isinstance(text, str):
        return check_number(text, what, path, line, **bounds)
    try:
        v = float(text)
    except ValueError:
        raise InputError(f"{what} is not a number ({_text(text.strip())})", path, line) from None
    if not math.isfinite(v):
        raise InputError(f"{what} is not a finite number ({_text(text.strip())})", path, line)
    return check_number(v, what, path, line, **bounds)


def check_int(value: Any, what: str, path=None, line: int | None = None, *, low: int | None = None,
              high: int | None = None) -> int:
    """``int(value)`` for an integral number (``3`` or ``3.0``, not ``3.5`` or ``True``) within bounds.

    Examples
    --------
    >>> check_int(-1, "--workers", low=1)
    Traceback (most recent call last):
    ...
    camchar.errors.InputError: --workers must be >= 1, got -1
    """
    v = check_number(value, what, path, line, limit=2.0 ** 53)
    if v != int(v):
        raise InputError(f"{what} must be a whole number, got {v:g}", path, line)
    return int(_bounds(int(v), what, path, line, low, high, False, False))


def parse_int(text: Any, what: str, path=None, line: int | None = None, **bounds) -> int:
    """Parse the text of one whole number read from a file (see :func:`check_int`)."""
    if not isinstance(text, str):
        return check_int(text, what, path, line, **bounds)
    s = text.strip()
    try:
        v = int(s)
    except ValueError:
        try:
            v = float(s)
        except ValueError:
            raise InputError(f"{what} is not a whole number ({_text(s)})", path, line) from None
    return check_int(v, what, path, line, **bounds)


def check_image_size(size: Any, path=None, line: int | None = None, what: str = "image size") -> tuple[int, int]:
    """``(width, height)`` as two whole numbers in ``1..MAX_SIDE_PX``, else :class:`InputError`.

    Examples
    --------
    >>> check_image_size([768, 576.0])
    (768, 576)
    >>> check_image_size([0, 0], "det.json")
    Traceback (most recent call last):
    ...
    camchar.errors.InputError: det.json: image size width must be >= 1, got 0
    """
    if isinstance(size, (str, bytes, dict)) or not hasattr(size, "__len__") or len(size) != 2:
        raise InputError(f"{what} must be [width, height], got {_text(size)}", path, line)
    return (check_int(size[0], f"{what} width", path, line, low=1, high=MAX_SIDE_PX),
            check_int(size[1], f"{what} height", path, line, low=1, high=MAX_SIDE_PX))
