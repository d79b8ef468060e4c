"""Region manifests: which rectangle of which image is which LED (or colour sample).

A manifest is a CSV or YAML file with one entry per region::

    image,camera,distance_m,lighting,label,x,y,w,h[,kind]
    0000.png,eyecam,0.15,room,top,120,80,14,14,led

``x, y`` are the column and row of the rectangle's top-left pixel, ``w, h`` its size in
pixels; ``kind`` is ``led`` (default; enters the Av.LED rows) or ``sample`` (a non-emitting
colour sample such as the study's red folder). Image paths are relative to the manifest.
YAML manifests hold a list of mappings with the same keys (or ``{"regions": [...]}``).
The automatic LED finder writes this format for review (:func:`write_manifest`).

Examples
--------
>>> text = "image,camera,distance_m,lighting,label,x,y,w,h\\na.png,cam,1.0,dark,top,1,2,3,4\\n"
>>> r = parse_manifest(text, "m.csv")[0]
>>> r.label, r.rect, r.kind
('top', (1, 2, 3, 4), 'led')
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path

from camchar.errors import InputError
from camchar.io.csvfile import csv_text, parse_csv
from camchar.io.numbers import MAX_SIDE_PX, parse_number
from camchar.io.textfile import read_text

__all__ = ["Region", "MANIFEST_COLUMNS", "parse_manifest", "read_manifest", "write_manifest", "manifest_csv"]

MANIFEST_COLUMNS = ("image", "camera", "distance_m", "lighting", "label", "x", "y", "w", "h", "kind")
_REQUIRED = MANIFEST_COLUMNS[:-1]
KINDS = ("led", "sample")


@dataclass(frozen=True)
class Region:
    """One rectangle of one image, with what it shows and where the image was taken."""

    image: str
    camera: str
    distance_m: float | None
    lighting: str
    label: str
    x: int
    y: int
    w: int
    h: int
    kind: str = "led"
    line: int | None = field(default=None, compare=False)

    @property
    def rect(self) -> tuple[int, int, int, int]:
        return (self.x, self.y, self.w, self.h)

    def to_dict(self) -> dict:
        d = asdict(self)
        d.pop("line")
        return d


def _region(d: dict, source, line) -> Region:
    missing = [k for k in _REQUIRED if k not in d or d[k] is None and k != "distance_m"]
    if missing:
        raise InputError(f"manifest entry lacks {', '.join(missing)}", source, line)
    x, y, w, h = (int(round(parse_number(d[k], k, source, line, limit=MAX_SIDE_PX))) for k in ("x", "y", "w", "h"))
    dist = d.get("distance_m")
    dist = None if dist in (None, "") else parse_number(dist, "distance_m", source, line, low=0, low_open=True,
                                                         high=1e4)
    kind = str(d.get("kind") or "led").strip()
    if kind not in KINDS:
        raise InputError(f"kind {kind!r} is not one of {', '.join(KINDS)}", source, line)
    if w < 1 or h < 1:
        raise InputError(f"empty region (w={w}, h={h})", source, line)
    if x < 0 or y < 0:
        raise InputError(f"region starts outside the image (x={x}, y={y}; must be >= 0)", source, line)
    return Region(str(d["image"]).strip(), str(d["camera"]).strip(), dist, str(d["lighting"] or "").strip(),
                  str(d["label"]).strip(), x, y, w, h, kind, line)


def parse_manifest(text: str, source="manifest", yaml_format: bool | None = None) -> list[Region]:
    """Parse manifest text (CSV, or YAML when ``yaml_format`` or the source ends in .yaml/.yml)."""
    if yaml_format is None:
        yaml_format = str(source).lower().endswith((".yaml", ".yml"))
    if yaml_format:
        from camchar.io.yamlfile import parse_yaml

        data = parse_yaml(text, source)
        if isinstance(data, dict):
            data = data.get("regions")
        if not isinstance(data, list) or not all(isinstance(d, dict) for d in data):
            raise InputError("YAML manifest must be a list of regions (or {regions: [...]})", source)
        regions = [_region(d, source, None) for d in data]
    else:
        table = parse_csv(text, source, required=_REQUIRED, need_rows=False, what="manifest")
        regions = [_region(fields, source, lineno) for lineno, fields in table.rows]
    if not regions:
        raise InputError("manifest lists no regions", source)
    return regions


def read_manifest(path: str | Path) -> list[Region]:
    """Read a CSV or YAML manifest file."""
    path = Path(path)
    return parse_manifest(read_text(path, "manifest"), path)


def manifest_csv(regions: list[Region], comments: list[str] = ()) -> str:
    """Manifest CSV text for ``regions``."""
    dicts = (r.to_dict() for r in regions)
    return csv_text(MANIFEST_COLUMNS, (["" if d[c] is None else d[c] for c in MANIFEST_COLUMNS] for d in dicts),
                    comments)


def write_manifest(path: str | Path, regions: list[Region], comments: list[str] = (), force: bool = False) -> Path:
    """Write a manifest CSV atomically (refuses to overwrite unless ``force``)."""
    from camchar.io.atomic import atomic_write_text

    return atomic_write_text(path, manifest_csv(regions, comments), force=force)
