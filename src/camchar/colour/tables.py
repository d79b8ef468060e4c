"""Tables like the study's Experiment 2: per-LED rows, "Av.LED" per image, a summary per camera.

A table is a list of :class:`Row` (long format, one channel per row), the same columns as
the ``--from-table`` CSV::

    camera,image,distance_m,lighting,led,channel,mean,sigma,median

``led`` is a label ("top", "bottom", ...) for measured rows, ``"Av.LED"`` for the mean of an
image's LED rows, ``"summary"`` for a camera's mean of its Av.LED rows over all positions.
``channel`` is R, G, B (or V for grey) or ``avg`` for the study's "average sum RGB" (the mean
of the three channels). Means, sigmas and medians are all averaged alike, as the study did.

:func:`check_table` recomputes every aggregate from the LED rows of a table typed from a
paper and flags printed aggregates that disagree by more than their printing precision,
plus per-row slips (a non-integer GIMP median, a median far from its mean, rows repeating
another row's values).

Examples
--------
>>> rows = [Row("cam", "0", 1.0, "room", "top", "R", 200.0, 2.0, 200.0),
...         Row("cam", "0", 1.0, "room", "bottom", "R", 210.0, 4.0, 211.0)]
>>> [(r.led, r.mean, r.sigma, r.median) for r in aggregate_rows(rows) if r.channel == "R"]
[('Av.LED', 205.0, 3.0, 205.5), ('summary', 205.0, 3.0, 205.5)]
"""

from __future__ import annotations

import math
import re
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from camchar.errors import InputError
from camchar.io.csvfile import csv_text, parse_csv
from camchar.io.numbers import parse_number
from camchar.io.textfile import read_text

__all__ = [
    "Row", "Flag", "TableCheck", "COLUMNS", "AGGREGATE_LABELS", "read_table", "parse_table_csv",
    "write_table_csv", "table_csv", "table_markdown", "parse_table_markdown", "aggregate_rows",
    "check_table", "row_slips", "load_study_table", "replace_value",
]

COLUMNS = ("camera", "image", "distance_m", "lighting", "led", "channel", "mean", "sigma", "median")
AV_LED, SUMMARY, AVG = "Av.LED", "summary", "avg"
AGGREGATE_LABELS = (AV_LED, SUMMARY)
_CHANNELS = ("R", "G", "B", "V", AVG)
_STATS = ("mean", "sigma", "median")


@dataclass(frozen=True)
class Row:
    """One table row: statistics of one channel of one LED (or an aggregate)."""

    camera: str
    image: str
    distance_m: float | None
    lighting: str
    led: str
    channel: str
    mean: float
    sigma: float
    median: float
    #: Decimal places as printed (mean, sigma, median); None for computed rows.
    decimals: tuple[int, int, int] | None = field(default=None, compare=False)
    line: int | None = field(default=None, compare=False)

    @property
    def is_aggregate(self) -> bool:
        return self.led in AGGREGATE_LABELS or self.channel == AVG

    def key(self) -> tuple:
        return (self.camera, self.image, self.led, self.channel)

    def to_dict(self) -> dict:
        d = asdict(self)
        d.pop("decimals"), d.pop("line")
        return d


@dataclass(frozen=True)
class Flag:
    """A disagreement or slip found in a table."""

    kind: str          # "aggregate-mismatch", "median-not-integer", "median-far-from-mean", "repeats-row"
    camera: str
    image: str
    led: str
    channel: str
    message: str
    printed: float | None = None
    recomputed: float | None = None
    stat: str | None = None
    line: int | None = None

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass
class TableCheck:
    """Result of :func:`check_table`: the recomputed table and what disagrees."""

    rows: list[Row]           # the LED rows as given
    recomputed: list[Row]     # Av.LED, summary and avg rows recomputed from ``rows``
    printed: list[Row]        # aggregate rows found in the input
    flags: list[Flag]

    @property
    def ok(self) -> bool:
        return not self.flags

    def to_dict(self) -> dict:
        return {
            "rows": [r.to_dict() for r in self.rows],
            "recomputed": [r.to_dict() for r in self.recomputed],
            "printed": [r.to_dict() for r in self.printed],
            "flags": [f.to_dict() for f in self.flags],
        }


# ----------------------------------------------------------------------------- reading
def _decimals(text: str) -> int:
    text = text.strip().lower()
    if "e" in text:
        return 6
    return len(text.split(".")[1]) if "." in text else 0


#: Largest digital number of an 8-bit table (GIMP's histogram); ``# bit_depth: 16`` in the
#: header comments raises it to 65535.
MAX_DN = {8: 255.0, 16: 65535.0}


def _number(text: str, what: str, path, line, **bounds) -> float:
    return parse_number(text, what, path, line, **bounds)


def _check_stats(row: Row, max_dn: float, path, line) -> None:
    """A mean and median inside ``0..max_dn``, a sigma of at most half the range (the largest a
    population of values in that range can have), a positive distance."""
    for stat in ("mean", "median"):
        v = getattr(row, stat)
        if not 0 <= v <= max_dn:
            raise InputError(f"{stat} {v:g} DN is outside 0-{max_dn:g} (an 8-bit table; write "
                             "'# bit_depth: 16' above the header for 16-bit values)" if max_dn == 255 else
                             f"{stat} {v:g} DN is outside 0-{max_dn:g}", path, line)
    if not 0 <= row.sigma <= max_dn / 2:
        raise InputError(f"sigma {row.sigma:g} DN is outside 0-{max_dn / 2:g}", path, line)
    if row.distance_m is not None and not 0 < row.distance_m <= 1e4:
        raise InputError(f"distance_m {row.distance_m:g} must be a positive distance (at most 10 km)", path, line)


def _check_unique(rows: list[Row], path) -> None:
    seen: dict = {}
    for r in rows:
        k = r.key() + ((r.distance_m, r.lighting) if r.led == SUMMARY else ())
        if k in seen:
            raise InputError(f"row {', '.join(str(x) for x in r.key())} appears twice (first on line {seen[k]})",
                             path, r.line)
        seen[k] = r.line


def _row_from_fields(d: dict, path, line) -> Row:
    missing = [c for c in COLUMNS if c not in d]
    if missing:
        raise InputError(f"missing column(s) {', '.join(missing)}; need {','.join(COLUMNS)}", path, line)
    ch = str(d["channel"]).strip()
    if ch not in _CHANNELS:
        raise InputError(f"channel {ch!r} is not one of R, G, B, V, avg", path, line)
    dist = str(d["distance_m"] or "").strip()
    vals = {s: str(d[s] or "").strip() for s in _STATS}
    return Row(
        camera=str(d["camera"]).strip(), image=str(d["image"]).strip(),
        distance_m=None if dist in ("", "-", "nan") else _number(dist, "distance_m", path, line),
        lighting=str(d["lighting"] or "").strip(), led=str(d["led"]).strip(), channel=ch,
        mean=_number(vals["mean"], "mean", path, line), sigma=_number(vals["sigma"], "sigma", path, line),
        median=_number(vals["median"], "median", path, line),
        decimals=tuple(_decimals(vals[s]) for s in _STATS), line=line,
    )


def _bit_depth(comments: list[str], path) -> int:
    for c in comments:
        m = re.match(r"#\s*bit_depth\s*[:=]\s*(\S+)", c)
        if m:
            if m.group(1) not in ("8", "16"):
                raise InputError(f"bit_depth must be 8 or 16, got {m.group(1)!r}", path)
            return int(m.group(1))
    return 8


def parse_table_csv(text: str, path=None) -> list[Row]:
    """Parse a table CSV (lines starting with ``#`` are provenance comments; ``# bit_depth: 16``
    allows 16-bit values).

    Every value is checked: finite, a mean and median within the bit depth's range, a sigma
    within half of it, a positive distance, and no row given twice.
    """
    table = parse_csv(text, path, required=COLUMNS, what="table CSV")
    max_dn = MAX_DN[_bit_depth(table.comments, path)]
    rows = []
    for lineno, fields in table.rows:
        row = _row_from_fields(fields, path, lineno)
        _check_stats(row, max_dn, path, lineno)
        rows.append(row)
    _check_unique(rows, path)
    return rows


def parse_table_markdown(text: str, path=None) -> list[Row]:
    """Parse the Markdown written by :func:`table_markdown` (long format) back into rows."""
    rows, header = [], None
    for i, ln in enumerate(text.splitlines(), 1):
        s = ln.strip()
        if not s.startswith("|"):
            continue
        cells = [c.strip() for c in s.strip("|").split("|")]
        if header is None:
            header = cells
            continue
        if all(set(c) <= set("-: ") for c in cells):
            continue
        if len(cells) != len(header):
            raise InputError(f"{len(cells)} cells, header has {len(header)}", path, i)
        rows.append(_row_from_fields(dict(zip(header, cells)), path, i))
        _check_stats(rows[-1], MAX_DN[16] if rows[-1].mean > 255 else MAX_DN[8], path, i)
    if not rows:
        raise InputError("no Markdown table rows found", path)
    _check_unique(rows, path)
    return rows


def read_table(path: str | Path) -> list[Row]:
    """Read a table from CSV (``.csv``) or Markdown (``.md``)."""
    path = Path(path)
    text = read_text(path, "table")
    if path.suffix.lower() in (".md", ".markdown"):
        return parse_table_markdown(text, path)
    return parse_table_csv(text, path)


def load_study_table() -> list[Row]:
    """The study's Yellow-dot Experiment-2 table, as printed (package data, with provenance).

    Examples
    --------
    >>> rows = load_study_table()
    >>> len([r for r in rows if not r.is_aggregate]), [r.mean for r in rows if r.led == "summary"]
    (36, [228.8, 222.5, 219.4])
    """
    from importlib.resources import files

    res = files("camchar.colour") / "data" / "yellowdot_experiment2.csv"
    return parse_table_csv(res.read_text(encoding="utf-8"), "camchar/colour/data/yellowdot_experiment2.csv")


# ----------------------------------------------------------------------------- writing
def _fmt(v, nd=None):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    if isinstance(v, float):
        return f"{v:.{nd}f}" if nd is not None else repr(round(v, 6))
    return str(v)


def _cells(r: Row, nd=None) -> list[str]:
    d = r.to_dict()
    return [_fmt(d[c], nd if c in _STATS else None) for c in COLUMNS]


def table_csv(rows: list[Row], header_comments: list[str] = ()) -> str:
    """The rows as ``--from-table`` CSV text (6 decimals), with ``#`` comment lines first."""
    return csv_text(COLUMNS, (_cells(r) for r in rows), header_comments)


def write_table_csv(path: str | Path, rows: list[Row], header_comments: list[str] = (), force=True) -> Path:
    """Write :func:`table_csv` atomically."""
    from camchar.io.atomic import atomic_write_text

    return atomic_write_text(path, table_csv(rows, header_comments), force=force)


def table_markdown(rows: list[Row], decimals: int = 1, wide: bool = False) -> str:
    """A Markdown table: long format (readable back), or ``wide`` like the study's layout.

    The wide layout has one line per LED or aggregate with ``mean, sigma, median`` per channel
    and the "average sum RGB" column.
    """
    if not wide:
        lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
        lines += ["| " + " | ".join(_cells(r, decimals)) + " |" for r in rows]
        return "\n".join(lines) + "\n"
    groups: dict[tuple, dict[str, Row]] = {}
    for r in rows:
        groups.setdefault((r.camera, r.image, r.distance_m, r.lighting, r.led), {})[r.channel] = r
    chans = [c for c in ("R", "G", "B", "V", AVG) if any(c in g for g in groups.values())]
    head = ["camera", "image", "distance_m", "lighting", "LED"] + [
        "average sum RGB" if c == AVG else c for c in chans]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for (cam, img, dist, light, led), g in groups.items():
        cells = [cam, img, _fmt(dist), light, led]
        for c in chans:
            r = g.get(c)
            cells.append("" if r is None else ", ".join(f"{getattr(r, s):.{decimals}f}" for s in _STATS))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------- aggregates
def _mean_row(rows: list[Row], **fields) -> Row:
    return Row(**fields, mean=float(np.mean([r.mean for r in rows])),
               sigma=float(np.mean([r.sigma for r in rows])),
               median=float(np.mean([r.median for r in rows])))


def _with_avg(rows: list[Row]) -> list[Row]:
    """Append an ``avg`` ("average sum RGB") row after each R, G, B triple."""
    out, groups = [], {}
    for r in rows:
        groups.setdefault((r.camera, r.image, r.distance_m, r.lighting, r.led), []).append(r)
    for (cam, img, dist, light, led), g in groups.items():
        out += g
        rgb = [r for r in g if r.channel in ("R", "G", "B")]
        if len(rgb) == 3:
            out.append(_mean_row(rgb, camera=cam, image=img, distance_m=dist, lighting=light, led=led, channel=AVG))
    return out


def aggregate_rows(rows: list[Row], with_avg: bool = True) -> list[Row]:
    """Recompute the Av.LED rows (per camera, image, channel) and the summary (per camera, channel).

    Parameters
    ----------
    rows : list of Row
        Table rows; aggregate rows among them (Av.LED, summary, avg) are ignored.
    with_avg : bool
        Also add the "average sum RGB" (``avg``) rows.

    Returns
    -------
    list of Row
        The Av.LED rows of each image followed by each camera's summary rows.
    """
    leds = [r for r in rows if not r.is_aggregate]
    av: dict[tuple, list[Row]] = {}
    for r in leds:
        av.setdefault((r.camera, r.image, r.channel), []).append(r)
    av_rows = []
    for (cam, img, ch), g in av.items():
        av_rows.append(_mean_row(g, camera=cam, image=img, distance_m=g[0].distance_m,
                                 lighting=g[0].lighting, led=AV_LED, channel=ch))
    summ: dict[tuple, list[Row]] = {}
    for r in av_rows:
        summ.setdefault((r.camera, r.channel), []).append(r)
    sum_rows = [_mean_row(g, camera=cam, image="all", distance_m=None, lighting="", led=SUMMARY, channel=ch)
                for (cam, ch), g in summ.items()]
    out = av_rows + sum_rows
    return _with_avg(out) if with_avg else out


def with_led_avg(rows: list[Row]) -> list[Row]:
    """LED rows with their "average sum RGB" rows added."""
    return _with_avg([r for r in rows if not r.is_aggregate])


# ----------------------------------------------------------------------------- checks
def row_slips(rows: list[Row], far_sigmas: float = 3.0) -> list[Flag]:
    """Slips visible in the LED rows themselves.

    * ``median-not-integer``: a GIMP median is an integer level.
    * ``median-far-from-mean``: ``|median - mean| > max(far_sigmas * sigma, 1)``.
    * ``repeats-row``: two rows of different LEDs or images with identical (mean, sigma, median)
      in two or more channels (a copying slip is likelier than a coincidence).
    """
    flags = []
    leds = [r for r in rows if not r.is_aggregate]
    for r in leds:
        if abs(r.median - round(r.median)) > 1e-9:
            flags.append(Flag("median-not-integer", r.camera, r.image, r.led, r.channel,
                              f"median {r.median:g} is not an integer level (mean {r.mean:g}): "
                              "a GIMP median is an integer", printed=r.median, stat="median", line=r.line))
        if abs(r.median - r.mean) > max(far_sigmas * r.sigma, 1.0):
            flags.append(Flag("median-far-from-mean", r.camera, r.image, r.led, r.channel,
                              f"median {r.median:g} is {abs(r.median - r.mean):.1f} from mean {r.mean:g} "
                              f"with sigma {r.sigma:g}", printed=r.median, stat="median", line=r.line))
    by_led: dict[tuple, dict[str, tuple]] = {}
    for r in leds:
        by_led.setdefault((r.camera, r.image, r.led), {})[r.channel] = (r.mean, r.sigma, r.median)
    keys = list(by_led)
    for i, a in enumerate(keys):
        for b in keys[i + 1:]:
            common = [c for c in by_led[a] if c in by_led[b]]
            same = [c for c in common if by_led[a][c] == by_led[b][c]]
            if len(same) >= 2:
                n_same = sum(x == y for c in common for x, y in zip(by_led[a][c], by_led[b][c]))
                flags.append(Flag("repeats-row", b[0], b[1], b[2], "".join(same),
                                  f"image {b[1]} {b[2]} repeats image {a[1]} {a[2]} exactly in channels "
                                  f"{', '.join(same)} ({n_same} of {3 * len(common)} values identical)"))
    return flags


def check_table(rows: list[Row], far_sigmas: float = 3.0) -> TableCheck:
    """Recompute the aggregates of a table and flag printed aggregates that disagree.

    A printed value disagrees when it differs from the recomputed one by more than half a unit
    of its last printed digit (e.g. 0.05 for "228.8").

    Examples
    --------
    >>> chk = check_table(load_study_table())
    >>> [(r.channel, round(r.mean, 2)) for r in chk.recomputed if r.led == "summary"]
    [('R', 228.81), ('G', 222.52), ('B', 219.37), ('avg', 223.56)]
    >>> sorted({f.kind for f in chk.flags})
    ['median-far-from-mean', 'median-not-integer', 'repeats-row']
    """
    leds = [r for r in rows if not r.is_aggregate]
    if not leds:
        raise InputError("table has no LED rows (only aggregates) to recompute from")
    printed = [r for r in rows if r.is_aggregate]
    recomputed = aggregate_rows(leds)
    index = {r.key(): r for r in recomputed}
    flags = []
    for p in printed:
        key = p.key()
        if p.led == SUMMARY:  # a printed summary may carry any image label ("all", "", ...)
            key = (p.camera, "all", SUMMARY, p.channel)
        q = index.get(key)
        if q is None:
            flags.append(Flag("aggregate-mismatch", p.camera, p.image, p.led, p.channel,
                              "printed aggregate has no LED rows to recompute it from", line=p.line))
            continue
        for k, s in enumerate(_STATS):
            nd = p.decimals[k] if p.decimals else 6
            tol = 0.5 * 10.0 ** (-nd) + 1e-6
            a, b = getattr(p, s), getattr(q, s)
            if abs(a - b) > tol:
                flags.append(Flag("aggregate-mismatch", p.camera, p.image, p.led, p.channel,
                                  f"printed {s} {a:g} but the rows give {b:.3f} (difference {a - b:+.3f})",
                                  printed=a, recomputed=b, stat=s, line=p.line))
    flags += row_slips(leds, far_sigmas)
    return TableCheck(rows=leds, recomputed=recomputed, printed=printed, flags=flags)


def replace_value(rows: list[Row], image: str, led: str, channel: str, stat: str, value: float) -> list[Row]:
    """A copy of ``rows`` with one value changed (to test what a slip would do to the summary).

    Examples
    --------
    >>> alt = replace_value(load_study_table(), "0001", "bottom", "R", "mean", 227.8)
    >>> [round(r.mean, 2) for r in aggregate_rows(alt) if r.led == "summary" and r.channel == "R"]
    [228.4]
    """
    hits = [i for i, r in enumerate(rows) if (r.image, r.led, r.channel) == (image, led, channel)]
    if not hits:
        raise InputError(f"no row for image {image!r} LED {led!r} channel {channel!r}")
    out = list(rows)
    for i in hits:
        out[i] = replace(out[i], **{stat: float(value)})
    return out
