"""One reader (and writer) for camchar's commented CSV files (tables, manifests, control points, markers).

Lines starting with ``#`` and blank lines are skipped (provenance headers); the first other
line is the header. The reader is BOM-tolerant and binary-safe (:mod:`camchar.io.textfile`),
and every row keeps its file line number for messages.

Examples
--------
>>> t = parse_csv("# made by hand\\nlabel,x_m\\nA,1.5\\nB,2\\n", "m.csv", required=("label", "x_m"))
>>> t.header, t.header_line, [(n, r["label"]) for n, r in t.rows]
(['label', 'x_m'], 2, [(3, 'A'), (4, 'B')])
>>> parse_csv("label,x_m\\nA\\n", "m.csv")
Traceback (most recent call last):
...
camchar.errors.InputError: m.csv:2: 1 fields, the header has 2 (label,x_m)
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from typing import Iterable

from camchar.errors import InputError
from camchar.io.textfile import decode_text, read_text

__all__ = ["CsvTable", "parse_csv", "read_csv", "csv_text"]


@dataclass
class CsvTable:
    """A parsed CSV file: ``header`` names, the header's line, ``rows`` as ``(line, {name: text})``."""

    header: list[str]
    header_line: int
    rows: list[tuple[int, dict[str, str]]] = field(default_factory=list)
    comments: list[str] = field(default_factory=list)
    path: str | None = None


def parse_csv(text: str, path=None, required: Iterable[str] = (), allow_short: bool = False,
              need_rows: bool = True, what: str = "CSV") -> CsvTable:
    """Parse commented CSV text.

    Parameters
    ----------
    text : str
        File content (a leading byte-order mark is dropped).
    path : optional
        Named in messages.
    required : iterable of str
        Columns the header must have.
    allow_short : bool
        Accept rows with fewer fields than the header (missing ones read as ``""``); longer
        rows are always an error.
    need_rows : bool
        A header with no rows is an error.
    """
    if isinstance(text, bytes):
        text = decode_text(text, path, what)
    text = text.lstrip("\ufeff")
    numbered, comments = [], []
    for i, ln in enumerate(text.splitlines(), 1):
        s = ln.strip()
        if s.startswith("#"):
            comments.append(s)
        elif s:
            numbered.append((i, ln))
    if not numbered:
        raise InputError(f"no header line (the {what} file is empty or all comments)", path)
    try:
        parsed = list(csv.reader([ln for _, ln in numbered], strict=True))
    except csv.Error as e:
        raise InputError(f"malformed {what} ({e})", path) from None
    header = [h.strip() for h in parsed[0]]
    hl = numbered[0][0]
    missing = [c for c in required if c not in header]
    if missing:
        raise InputError(f"header lacks {', '.join(missing)}; need the columns {','.join(required)}", path, hl)
    dup = sorted({h for h in header if h and header.count(h) > 1})
    if dup:
        raise InputError(f"header names column(s) {', '.join(dup)} twice", path, hl)
    rows = []
    for (n, _), r in zip(numbered[1:], parsed[1:]):
        if len(r) > len(header) or (len(r) < len(header) and not allow_short):
            raise InputError(f"{len(r)} fields, the header has {len(header)} ({','.join(header)})", path, n)
        rows.append((n, {h: (r[k].strip() if k < len(r) else "") for k, h in enumerate(header)}))
    if need_rows and not rows:
        raise InputError(f"the {what} file has a header but no data rows", path, hl)
    return CsvTable(header, hl, rows, comments, None if path is None else str(path))


def read_csv(path, required: Iterable[str] = (), **kw) -> CsvTable:
    """Read and parse a commented CSV file (see :func:`parse_csv`)."""
    return parse_csv(read_text(path, kw.get("what", "CSV")), path, required, **kw)


def csv_text(header: Iterable[str], rows: Iterable[Iterable], comments: Iterable[str] = ()) -> str:
    """CSV text that :func:`parse_csv` reads back: ``# comment`` lines, the header, the rows.

    Examples
    --------
    >>> text = csv_text(["label", "x_m"], [["A", 1.5], ["B", 2]], comments=["made by hand"])
    >>> text
    '# made by hand\\nlabel,x_m\\nA,1.5\\nB,2\\n'
    >>> [r["x_m"] for _, r in parse_csv(text).rows]
    ['1.5', '2']
    """
    out = io.StringIO()
    for c in comments:
        out.write(f"# {c}\n")
    w = csv.writer(out, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return out.getvalue()
