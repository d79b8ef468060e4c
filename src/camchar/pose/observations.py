"""Marker observations for pose fits: geometry, pixel tables, AVI1 files, measured positions.

File layouts (CSV; lines starting with ``#`` are comments, e.g. a provenance header):

* geometry: ``label,x_m,y_m,z_m[,description]`` (target NED axes, metres);
* pixels: ``image,label,col,row`` (one row per image and marker);
* truth: ``image,x_m,y_m,z_m[,...]`` (measured camera positions).

Every error names the file and line. :func:`load_study_experiment3` loads the study's
Experiment-3 data shipped in ``camchar/pose/data`` (Piper Cub LEDs, the Yellow dot Eyecam's
first-order imagecal, 23 hand-measured images, tape-measured positions).

References
----------
- 2008 Cranfield University MSc thesis (College of Aeronautics), Experiment 3 (AVI1 files, LED
  positions and hand-measured pixels).
- Hobbs, S. E. (2003). Target position and trajectory measurements by videogrammetry.
  Cranfield College of Aeronautics Report 208 (the AVI1 file).

Examples
--------
>>> s = load_study_experiment3()
>>> len(s.observations), s.observations["17jul-0013"].pixels[0].tolist(), s.truth["17jul-0013"].tolist()
(23, [588.0, 276.0], [-5.86, -2.0, -0.5])
>>> s.views["17jul-0013"], s.model.name
('sideways', 'poly')
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib.resources import files
from pathlib import Path

import numpy as np

from camchar.calib.model import CameraModel
from camchar.errors import InputError
from camchar.io.csvfile import parse_csv
from camchar.io.numbers import parse_number
from camchar.io.textfile import read_text

__all__ = [
    "Observation", "Geometry", "load_markers", "load_pixels", "load_truth", "observation_from_avi1",
    "check_in_image", "load_study_experiment3", "Study",
]


@dataclass
class Observation:
    """The markers seen in one image: ``labels`` (N,), ``xyz`` (N, 3) m, ``pixels`` (N, 2)."""

    image: str
    labels: list[str]
    xyz: np.ndarray
    pixels: np.ndarray
    path: str | None = None
    lines: list[int | None] = field(default_factory=list)


@dataclass
class Geometry:
    """Marker positions by label, with the file lines they came from."""

    xyz: dict[str, np.ndarray]
    path: str | None = None
    lines: dict[str, int] = field(default_factory=dict)


#: Largest |x|, |y|, |z| of a marker or camera position (m), and |col|, |row| of a pixel.
MAX_POSITION_M = 1e7
MAX_PIXEL = 1e6


def _rows(path, text: str | None = None):
    """``(line_number, dict)`` rows of a commented CSV, plus its header field names."""
    table = parse_csv(read_text(path, "CSV") if text is None else text, path, need_rows=False)
    return table.header, table.header_line, table.rows


def _need(header, cols, path, line):
    missing = [c for c in cols if c not in header]
    if missing:
        raise InputError(f"missing column(s) {', '.join(missing)}; header is {','.join(header)}", path, line)


def _float(v: str, what: str, path, line, limit: float = MAX_POSITION_M) -> float:
    return parse_number(v, what, path, line, limit=limit)


def load_markers(path, text: str | None = None) -> Geometry:
    """Read a marker-geometry CSV (``label,x_m,y_m,z_m``)."""
    header, hl, rows = _rows(path, text)
    _need(header, ("label", "x_m", "y_m", "z_m"), path, hl)
    xyz, lines = {}, {}
    for n, r in rows:
        lab = r["label"]
        if not lab:
            raise InputError("empty marker label", path, n)
        if lab in xyz:
            raise InputError(f"marker {lab!r} defined twice (first on line {lines[lab]})", path, n)
        xyz[lab] = np.array([_float(r[k], f"{k} of {lab}", path, n) for k in ("x_m", "y_m", "z_m")])
        lines[lab] = n
    if len(xyz) < 3:
        raise InputError(f"a pose needs at least 3 markers, geometry has {len(xyz)}", path)
    return Geometry(xyz, None if path is None else str(path), lines)


def load_pixels(path, geometry: Geometry, text: str | None = None) -> dict[str, Observation]:
    """Read a pixel table (``image,label,col,row``) into one :class:`Observation` per image."""
    header, hl, rows = _rows(path, text)
    _need(header, ("image", "label", "col", "row"), path, hl)
    acc: dict[str, dict] = {}
    for n, r in rows:
        img, lab = r["image"], r["label"]
        if lab not in geometry.xyz:
            raise InputError(
                f"marker label {lab!r} is not in the geometry {geometry.path or ''} (known: {', '.join(geometry.xyz)})",
                path, n,
            )
        a = acc.setdefault(img, {"labels": [], "px": [], "lines": []})
        if lab in a["labels"]:
            raise InputError(f"marker {lab!r} given twice for image {img!r}", path, n)
        a["labels"].append(lab)
        a["px"].append([_float(r["col"], "col", path, n, MAX_PIXEL), _float(r["row"], "row", path, n, MAX_PIXEL)])
        a["lines"].append(n)
    out = {}
    for img, a in acc.items():
        if len(a["labels"]) < 3:
            raise InputError(f"image {img!r} has {len(a['labels'])} marker(s); a pose needs at least 3",
                             path, a["lines"][0])
        out[img] = Observation(img, a["labels"], np.array([geometry.xyz[lab] for lab in a["labels"]]),
                               np.array(a["px"]), str(path), a["lines"])
    if not out:
        raise InputError("no pixel rows", path)
    return out


def load_truth(path, text: str | None = None) -> dict[str, np.ndarray]:
    """Read measured camera positions (``image,x_m,y_m,z_m``)."""
    header, hl, rows = _rows(path, text)
    _need(header, ("image", "x_m", "y_m", "z_m"), path, hl)
    out, lines = {}, {}
    for n, r in rows:
        if r["image"] in out:
            raise InputError(f"image {r['image']!r} given twice (first on line {lines[r['image']]})", path, n)
        out[r["image"]] = np.array([_float(r[k], k, path, n) for k in ("x_m", "y_m", "z_m")])
        lines[r["image"]] = n
    return out


def observation_from_avi1(avi, geometry: Geometry | None = None, image: str | None = None) -> Observation:
    """An :class:`Observation` from an :class:`~camchar.calib.formats.avi1.Avi1File`.

    With ``geometry`` the labels must be known to it (the file's own x y z are then checked
    against the geometry to 1 mm).
    """
    from camchar.calib.formats.avi1 import COMMENT_LINES

    lines = [COMMENT_LINES + 2 + i for i in range(len(avi.labels))]
    if len(avi.labels) < 3:
        raise InputError(f"a pose needs at least 3 markers, file has {len(avi.labels)}", avi.path, COMMENT_LINES + 1)
    if geometry is not None:
        for lab, xyz, n in zip(avi.labels, avi.xyz, lines):
            if lab not in geometry.xyz:
                raise InputError(f"marker label {lab!r} is not in the geometry (known: {', '.join(geometry.xyz)})",
                                 avi.path, n)
            if np.max(np.abs(geometry.xyz[lab] - xyz)) > 1e-3:
                raise InputError(f"marker {lab!r} at {xyz.tolist()} here "
                                 f"but {geometry.xyz[lab].tolist()} in the geometry", avi.path, n)
    name = image or (Path(avi.path).stem if avi.path else "image")
    return Observation(name, list(avi.labels), np.array(avi.xyz, dtype=float), np.array(avi.pixels, dtype=float),
                       avi.path, lines)


def check_in_image(model: CameraModel, obs: Observation) -> None:
    """Raise :class:`InputError` (file and line) for a marker pixel outside the image."""
    w, h = model.image_size
    for k, (c, r) in enumerate(obs.pixels):
        if not (-0.5 <= c <= w - 0.5 and -0.5 <= r <= h - 0.5):
            line = obs.lines[k] if k < len(obs.lines) else None
            raise InputError(
                f"marker {obs.labels[k]!r} pixel ({c:g}, {r:g}) is outside the {w} x {h} image", obs.path, line
            )


@dataclass
class Study:
    """The study's Experiment-3 data (see module docstring)."""

    model: CameraModel
    geometry: Geometry
    observations: dict[str, Observation]
    truth: dict[str, np.ndarray]
    views: dict[str, str]


def _data(name: str):
    return files("camchar.pose") / "data" / name


def load_study_experiment3() -> Study:
    """Load the study's Experiment-3 data (first-order Yellow dot calibration, camera 1)."""
    from camchar.calib.formats.imagecal import read_imagecal

    cal = read_imagecal(_data("yellow_dot_first_order.imagecal.txt"))
    geo = load_markers("piper_cub_leds.csv", _data("piper_cub_leds.csv").read_text())
    obs = load_pixels("experiment3_pixels.csv", geo, _data("experiment3_pixels.csv").read_text())
    ttext = _data("experiment3_truth.csv").read_text()
    truth = load_truth("experiment3_truth.csv", ttext)
    _, _, rows = _rows("experiment3_truth.csv", ttext)
    views = {r["image"]: r["view"] for _, r in rows}
    return Study(cal.cameras[0], geo, obs, truth, views)
