"""AVI1 position-calibration files: marker labels, target coordinates and pixels of one image.

SYNOPSIS
--------
>>> from importlib.resources import files
>>> from camchar.calib.formats.avi1 import read_avi1, format_avi1
>>> src = files("camchar.pose") / "data" / "avi1_17jul_0000.txt"
>>> f = read_avi1(src)
>>> f.labels, f.pixels[1].tolist()
(['A', 'B', 'C', 'D'], [498.0, 230.0])
>>> format_avi1(f) == src.read_text()
True

Layout (Hobbs 2003; the 2008 Cranfield MSc thesis's AVI1 files)::

    9 comment lines (a leading '%' is optional)
    N
    label x y z col row          (N lines, single spaces; label <= 19 characters)

``x y z`` are metres in the target's axes, ``col row`` pixels.

References
----------
- Hobbs, S. E. (2003). Target position and trajectory measurements by videogrammetry.
  Cranfield College of Aeronautics Report 208 (program AVI1).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from camchar.errors import InputError
from camchar.io.atomic import atomic_write_text, check_writable
from camchar.io.numbers import parse_number
from camchar.io.textfile import read_text

__all__ = ["Avi1File", "parse_avi1", "read_avi1", "format_avi1", "write_avi1", "COMMENT_LINES", "MAX_LABEL"]

COMMENT_LINES = 9
MAX_LABEL = 19
#: Largest |x|, |y|, |z| (m) and |col|, |row| (px) accepted: a marker 10000 km away or a pixel
#: a million columns out is a typing slip.
_LIMITS = {False: 1e7, True: 1e6}


@dataclass
class Avi1File:
    """One AVI1 file: ``labels`` (N,), ``xyz`` (N, 3) metres, ``pixels`` (N, 2) ``(col, row)``."""

    labels: list[str]
    xyz: np.ndarray
    pixels: np.ndarray
    comments: list[str] = field(default_factory=lambda: ["%"] * COMMENT_LINES)
    tokens: dict = field(default_factory=dict)
    path: str | None = None


def _is_int(s: str) -> bool:
    try:
        int(s)
        return True
    except ValueError:
        return False


def _looks_like_point(s: str) -> bool:
    f = s.split()
    if len(f) != 6:
        return False
    try:
        [float(x) for x in f[1:]]
        return True
    except ValueError:
        return False


def parse_avi1(text: str, path=None) -> Avi1File:
    """Parse AVI1 text; every error names ``path`` and the line.

    Examples
    --------
    >>> t = "\\n".join(["%"] * 9 + ["3", "A 0 0 0 1 2", "B 1 0 0 3 4", "C 0 1 0 5 6"])
    >>> parse_avi1(t).xyz.shape
    (3, 3)
    >>> parse_avi1("\\n".join(["%"] * 8 + ["1", "A 0 0 0 1 2"]))
    Traceback (most recent call last):
    ...
    camchar.errors.InputError: found 8 comment line(s) before the point count; AVI1 files have exactly 9
    """
    lines = text.splitlines()
    comments = lines[:COMMENT_LINES]
    # A file with '%' comments shows where they end: catch too few or too many.
    pct = [ln.lstrip().startswith("%") for ln in lines]
    if any(pct[:COMMENT_LINES]):
        for k in range(min(COMMENT_LINES, len(lines))):
            if not pct[k] and _is_int(lines[k].strip()) and k + 1 < len(lines) and _looks_like_point(lines[k + 1]):
                raise InputError(f"found {k} comment line(s) before the point count; "
                                 f"AVI1 files have exactly {COMMENT_LINES}", path, k + 1)
    if len(lines) <= COMMENT_LINES:
        raise InputError(f"file ends before the point count (expected {COMMENT_LINES} comment lines, then the count)",
                         path, len(lines) or None)
    n_line = COMMENT_LINES + 1
    s = lines[COMMENT_LINES].strip()
    if s.startswith("%"):
        k = COMMENT_LINES
        while k < len(lines) and lines[k].lstrip().startswith("%"):
            k += 1
        raise InputError(f"found {k} comment lines; AVI1 files have exactly {COMMENT_LINES} before the point count",
                         path, n_line)
    try:
        n = int(s)
    except ValueError:
        raise InputError(f"expected the number of points after {COMMENT_LINES} comment lines, got {s[:40]!r}",
                         path, n_line) from None
    if n < 1:
        raise InputError(f"number of points must be positive, got {n}", path, n_line)
    body = [(COMMENT_LINES + 2 + k, ln) for k, ln in enumerate(lines[COMMENT_LINES + 1 :])]
    while body and not body[-1][1].strip():
        body.pop()
    if len(body) != n:
        where = body[-1][0] if body else n_line
        raise InputError(f"the count line says {n} points, found {len(body)} point line(s)", path, where)
    labels, vals, tokens = [], np.zeros((n, 5)), {}
    for i, (ln_no, ln) in enumerate(body):
        f = ln.split()
        if len(f) != 6:
            raise InputError(f"a point line needs 6 fields 'label x y z col row', found {len(f)}", path, ln_no)
        if len(f[0]) > MAX_LABEL:
            raise InputError(f"label {f[0]!r} is longer than {MAX_LABEL} characters", path, ln_no)
        if f[0] in labels:
            raise InputError(f"label {f[0]!r} appears twice", path, ln_no)
        for j, (name, t) in enumerate(zip(("x", "y", "z", "col", "row"), f[1:])):
            vals[i, j] = parse_number(t, f"{name} of point {f[0]!r}", path, ln_no, limit=_LIMITS[j >= 3])
            tokens[(i, j)] = t
        labels.append(f[0])
    return Avi1File(labels, vals[:, :3].copy(), vals[:, 3:].copy(), comments, tokens,
                    None if path is None else str(path))


def read_avi1(path) -> Avi1File:
    """Read an AVI1 file (see :func:`parse_avi1`)."""
    return parse_avi1(read_text(path, "AVI1"), path)


def _fmt(v: float, integral_plain: bool) -> str:
    if integral_plain and float(v).is_integer():
        return str(int(v))
    return repr(float(v))


def format_avi1(f: Avi1File) -> str:
    """Text of an AVI1 file; values read from a file keep their original spelling."""
    labels = list(f.labels)
    xyz = np.asarray(f.xyz, dtype=float).reshape(-1, 3)
    px = np.asarray(f.pixels, dtype=float).reshape(-1, 2)
    if not (len(labels) == xyz.shape[0] == px.shape[0]) or not labels:
        raise InputError(f"AVI1 needs matching labels, xyz and pixels, "
                         f"got {len(labels)}, {xyz.shape[0]}, {px.shape[0]}")
    comments = list(f.comments)[:COMMENT_LINES]
    comments += ["%"] * (COMMENT_LINES - len(comments))
    for c in comments:
        if _is_int(c.strip()) or _looks_like_point(c):
            raise InputError(f"AVI1 comment line {c!r} would read as data; start it with '%'")
    out = comments + [str(len(labels))]
    for i, lab in enumerate(labels):
        if not lab or len(lab) > MAX_LABEL or any(ch.isspace() for ch in lab):
            raise InputError(f"AVI1 label {lab!r} must be 1 to {MAX_LABEL} characters without spaces")
        vals = list(xyz[i]) + list(px[i])
        fields = []
        for j, v in enumerate(vals):
            t = f.tokens.get((i, j))
            if t is not None and float(t) == v and np.signbit(float(t)) == np.signbit(v):
                fields.append(t)
            else:
                fields.append(_fmt(v, integral_plain=j >= 3))
        out.append(" ".join([lab] + fields))
    return "\n".join(out) + "\n"


def write_avi1(path, f: Avi1File, force: bool = False) -> Path:
    """Write an AVI1 file atomically; refuses to overwrite unless ``force``."""
    check_writable(path, force)
    return atomic_write_text(path, format_avi1(f), force=force)
