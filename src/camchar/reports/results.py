"""Finding and loading the result files a report is built from.

A results folder holds what the camchar commands wrote::

    RESULTS/calibration/calibration.json      camchar calibrate ... --out RESULTS/calibration
    RESULTS/calibration/detections.json       (views, for the contact sheet and coverage map)
    RESULTS/calibration-dots/calibration.json  any further calibration-* folder: another set
    RESULTS/colour/colour.json                camchar colour ... --out RESULTS/colour
    RESULTS/visibility/visibility.json        camchar led choose ... --out RESULTS/visibility
    RESULTS/skipped.json                      steps a pipeline (camchar demo) could not run

The files may also sit directly in ``RESULTS``. Nothing is recomputed here: each file is read,
its schema checked, and anything unreadable is put on the ``skipped`` list with the reason.

Examples
--------
>>> import tempfile, json
>>> from pathlib import Path
>>> d = Path(tempfile.mkdtemp())
>>> (d / "colour").mkdir()
>>> _ = (d / "colour" / "colour.json").write_text("{not json")
>>> r = load_results(d)
>>> r.colour is None, r.skipped[0].part
(True, 'colour')
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from camchar.calib.result import SCHEMA as CALIBRATION_SCHEMA
from camchar.calib.result import StoredCalibration, StoredFit, load_calibration
from camchar.errors import InputError
from camchar.io.jsonfile import read_json

__all__ = ["Skipped", "CalibrationSet", "Results", "load_results", "SCHEMAS", "FILL_COMMANDS"]

SCHEMAS = {
    "calibration": CALIBRATION_SCHEMA,
    "colour": "camchar.colour/1",
    "visibility": "camchar.visibility/1",
    "skipped": "camchar.skipped/1",
}

#: What command fills each part of the report (printed where a section has no data).
FILL_COMMANDS = {
    "calibration": "camchar calibrate IMAGES --pattern chessboard --cols 9 --rows 6 --spacing 0.026 "
                   "--out RESULTS/calibration",
    "colour": "camchar colour IMAGES ... --out RESULTS/colour",
    "visibility": "camchar led choose --altitude-km 5 --range-m 300 --background day "
                  "--camera-model RESULTS/calibration/<model>.cameramodel --out RESULTS/visibility",
}


@dataclass
class Skipped:
    """A part of the report that could not be built, and why."""

    part: str
    reason: str
    path: str | None = None

    def line(self) -> str:
        where = f" ({self.path})" if self.path else ""
        return f"{self.part}{where}: {self.reason}"


@dataclass
class CalibrationSet:
    """One calibration folder: its ``calibration.json`` (typed, see
    :func:`camchar.calib.result.load_calibration`) and, when present, its detections."""

    name: str
    path: Path
    cal: StoredCalibration
    detections: Any = None  # camchar.detect.result.DetectionSet or None
    detections_path: Path | None = None

    @property
    def models(self) -> dict[str, StoredFit]:
        return self.cal.models

    @property
    def image_size(self) -> tuple[int, int]:
        return self.cal.image_size


@dataclass
class Results:
    """Everything found in a results folder."""

    root: Path
    calibrations: list[CalibrationSet] = field(default_factory=list)
    colour: dict | None = None
    colour_path: Path | None = None
    visibility: dict | None = None
    visibility_path: Path | None = None
    skipped: list[Skipped] = field(default_factory=list)
    #: The sensor's pixel pitch given by the user (``camchar report --pixel-pitch-um``), for focal lengths in mm.
    pixel_pitch_um: float | None = None

    @property
    def empty(self) -> bool:
        return not (self.calibrations or self.colour or self.visibility)


def _read_json(path: Path, part: str, schema: str | None, skipped: list[Skipped]) -> dict | None:
    """The file's JSON object, or None with the reason added to ``skipped``."""
    try:
        d = read_json(path)
    except InputError as e:
        skipped.append(Skipped(part, e.message + (f" at line {e.line}" if e.line else ""), str(path)))
        return None
    if not isinstance(d, dict):
        skipped.append(Skipped(part, "not a JSON object", str(path)))
        return None
    if schema is not None and d.get("schema") != schema:
        skipped.append(Skipped(part, f"schema is {d.get('schema')!r}, expected {schema!r}", str(path)))
        return None
    return d


def _candidates(root: Path, filename: str, preferred: str) -> list[Path]:
    """``root/filename``, then ``root/<preferred>/filename``, then any other immediate subfolder's.

    Users name their output folders as they like (``--out cal``), so the report looks for each
    result file by name one level down, not only in the demo's folder names.
    """
    subs = sorted((p for p in root.iterdir() if p.is_dir()), key=lambda p: (not p.name.startswith(preferred), p.name))
    return [p for p in [root / filename] + [d / filename for d in subs] if p.is_file()]


def load_results(root: str | Path) -> Results:
    """Read every result file under ``root``; corrupt parts go to ``Results.skipped``.

    Raises
    ------
    InputError
        When ``root`` is not a folder.
    """
    root = Path(root)
    if not root.is_dir():
        raise InputError("results folder not found (give the folder the camchar commands wrote into)", root)
    res = Results(root=root)
    sk = res.skipped

    cal_paths = [(f.parent.name if f.parent != root else "calibration", f)
                 for f in _candidates(root, "calibration.json", "calibration")]
    for sub in sorted(root.glob("calibration*/")):
        if sub.is_dir() and not (sub / "calibration.json").is_file():
            sk.append(Skipped(sub.name, "folder has no calibration.json", str(sub)))
    for name, f in cal_paths:
        try:
            cr = CalibrationSet(name, f, load_calibration(f))
        except InputError as e:
            sk.append(Skipped(name, e.message + (f" at line {e.line}" if e.line else ""), str(f)))
            continue
        det = f.parent / "detections.json"
        if det.is_file():
            try:
                from camchar.detect.result import load_detections

                cr.detections = load_detections(det)
                cr.detections_path = det
            except InputError as e:
                sk.append(Skipped(f"{name} detections", e.message, str(det)))
        res.calibrations.append(cr)

    for part in ("colour", "visibility"):
        found = _candidates(root, f"{part}.json", part)
        for extra in found[1:]:
            sk.append(Skipped(part, f"another {part}.json; the report shows {found[0]}", str(extra)))
        f = found[0] if found else None
        if f is not None:
            d = _read_json(f, part, SCHEMAS[part], sk)
            setattr(res, part, d)
            setattr(res, f"{part}_path", f if d is not None else None)

    f = root / "skipped.json"
    if f.is_file():
        d = _read_json(f, "skipped.json", SCHEMAS["skipped"], sk)
        for item in (d or {}).get("skipped", []):
            sk.append(Skipped(str(item.get("part", "?")), str(item.get("reason", "")), item.get("path")))
    return res
