"""Fuzzing every file parser: a mutated valid file either reads as a valid object or is refused
with :class:`InputError` naming the file; no other exception escapes.

Mutations of the valid files of :mod:`reliability_inputs`: byte flips, truncation, one number
replaced by ``nan`` / ``inf`` / ``1e300`` / ``-1`` / ``0`` / a huge or non-numeric string, a line
deleted or repeated, a byte-order mark, and for JSON files a key deleted or a value replaced by
another type. Settings: ``MAX_EXAMPLES`` (100; ``CAMCHAR_FUZZ_EXAMPLES``) examples per parser, no
deadline, derandomised (the same examples every run, so a failure reproduces).
"""

from __future__ import annotations

import json
import math
import os
import re
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from camchar.errors import InputError
from reliability_inputs import write_valid_inputs

MAX_EXAMPLES = int(os.environ.get("CAMCHAR_FUZZ_EXAMPLES", "100"))  # more for a long hunt
SETTINGS = settings(max_examples=MAX_EXAMPLES, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])

_VALID = Path(tempfile.mkdtemp(prefix="camchar-fuzz-"))
FILES = write_valid_inputs(_VALID)
_NUMBER = re.compile(rb"-?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?")
_REPLACEMENTS = [b"nan", b"inf", b"-inf", b"1e300", b"-1e300", b"-1", b"0", b"1e309", b"9" * 40, b"abc", b"",
                 b"0.5", b"-0", b"1e-320", b"\xff\xfe", b"\x00"]


@st.composite
def text_mutation(draw, data: bytes) -> bytes:
    kind = draw(st.sampled_from(["flip", "truncate", "number", "number", "number", "line-delete", "line-repeat",
                                 "bom"]))
    if kind == "flip":
        b = bytearray(data)
        for _ in range(draw(st.integers(1, 4))):
            i = draw(st.integers(0, len(b) - 1))
            b[i] = draw(st.integers(0, 255))
        return bytes(b)
    if kind == "truncate":
        return data[: draw(st.integers(0, len(data) - 1))]
    if kind == "number":
        spans = [m.span() for m in _NUMBER.finditer(data)]
        a, b = draw(st.sampled_from(spans))
        return data[:a] + draw(st.sampled_from(_REPLACEMENTS)) + data[b:]
    lines = data.split(b"\n")
    i = draw(st.integers(0, len(lines) - 1))
    if kind == "line-delete":
        return b"\n".join(lines[:i] + lines[i + 1:])
    if kind == "line-repeat":
        return b"\n".join(lines[: i + 1] + lines[i:])
    return b"\xef\xbb\xbf" + data


def _paths(doc, prefix=()):
    """Every key path of a JSON document (dict keys and list indices), arrays of numbers sampled."""
    out = [prefix] if prefix else []
    if isinstance(doc, dict):
        for k, v in doc.items():
            out += _paths(v, prefix + (k,))
    elif isinstance(doc, list):
        for k, v in list(enumerate(doc))[:3] + list(enumerate(doc))[-1:]:
            out += _paths(v, prefix + (k,))
    return out


_VALUES = [None, "x", -1, 0, 1e300, float("nan"), float("inf"), [], {}, [None, None], True, 2.5, "1e3", [1.0]]


@st.composite
def json_mutation(draw, data: bytes) -> bytes:
    if draw(st.booleans()):
        return draw(text_mutation(data))
    doc = json.loads(data)
    path = draw(st.sampled_from(_paths(doc)))
    parent = doc
    for k in path[:-1]:
        parent = parent[k]
    if draw(st.booleans()) and isinstance(parent, dict):
        del parent[path[-1]]
    else:
        parent[path[-1]] = draw(st.sampled_from(_VALUES))
    return json.dumps(doc).encode()


# ---------------------------------------------------------------------------- parsers and checks
def _finite(*arrays) -> bool:
    return all(np.all(np.isfinite(np.asarray(a, dtype=float))) for a in arrays)


def _model_ok(m) -> bool:
    w, h = m.image_size
    return w >= 1 and h >= 1 and _finite(m.params)


def _read_model(fmt):
    def read(p):
        from camchar.calib.formats import read_model

        m = read_model(p, fmt)
        assert _model_ok(m), m
        # a model read from a file projects its own image centre to a finite ray
        assert _finite(m.unproject(np.array([[(m.image_size[0] - 1) / 2, (m.image_size[1] - 1) / 2]])))
    return read


def _imagecal(p):
    from camchar.calib.formats.imagecal import read_imagecal

    cal = read_imagecal(p)
    assert cal.cameras and all(_model_ok(c) for c in cal.cameras)


def _avi1(p):
    from camchar.calib.formats.avi1 import read_avi1

    a = read_avi1(p)
    assert len(a.labels) == a.xyz.shape[0] == a.pixels.shape[0] >= 1 and _finite(a.xyz, a.pixels)


def _points(p):
    from camchar.calib.inputs import read_control_points

    d = read_control_points(p)
    w, h = d.image_size
    assert _finite(d.object_points, d.pixels) and np.all(d.pixels >= -0.5) and np.all(d.pixels[:, 0] <= w - 0.5)


def _table(p):
    from camchar.colour.tables import read_table

    rows = read_table(p)
    assert rows and all(math.isfinite(r.mean) and 0 <= r.mean <= 255 and r.sigma >= 0 for r in rows)


def _manifest(p):
    from camchar.colour.manifest import read_manifest

    regs = read_manifest(p)
    assert regs and all(r.w >= 1 and r.h >= 1 and (r.distance_m is None or r.distance_m > 0) for r in regs)


def _markers(p):
    from camchar.pose.observations import load_markers

    g = load_markers(p)
    assert len(g.xyz) >= 3 and all(_finite(v) for v in g.xyz.values())


def _detections(p):
    from camchar.detect.result import load_detections

    s = load_detections(p)
    for v in s.views:
        assert _finite(v.pixels, v.object_points) and len(v.ids) == len(v.pixels)
        assert v.image_size is None or min(v.image_size) >= 1


def _calibration_model(p):
    from camchar.calib.formats.camchar_json import read_model_json

    assert _model_ok(read_model_json(p))


PARSERS = {
    "imagecal": ("imagecal", _imagecal, text_mutation),
    "avi1": ("avi1", _avi1, text_mutation),
    "control-points": ("points", _points, text_mutation),
    "colour-table": ("table", _table, text_mutation),
    "manifest": ("manifest", _manifest, text_mutation),
    "markers": ("markers", _markers, text_mutation),
    "opencv-yaml": ("opencv", _read_model("opencv"), text_mutation),
    "ros-yaml": ("ros", _read_model("ros"), text_mutation),
    "cameramodel": ("mrcal", _read_model("mrcal"), text_mutation),
    "model-json": ("json", _read_model("json"), json_mutation),
    "detections": ("detections", _detections, json_mutation),
    "calibration-json": ("calibration", _calibration_model, json_mutation),
}


def _calibration_file() -> Path:
    """A small ``calibration.json``-shaped file: ``{"models": {name: {"model": model_dict, ...}}}``."""
    p = _VALID / "calibration.json"
    if not p.exists():
        from reliability_inputs import CAMERA

        p.write_text(json.dumps({"schema": "camchar.calibration/1", "image_size": [768, 576],
                                 "models": {"heikkila": {"model": CAMERA.to_dict(), "rms_per_point_px": 0.1}}}))
    return p


FILES["calibration"] = _calibration_file()


def _run(parse, data: bytes, tmp: Path) -> None:
    p = tmp / ("m-" + FILES_NAME[0])
    p.write_bytes(data)
    try:
        parse(p)
    except InputError as e:
        assert e.path is not None and Path(e.path) == p, f"{e} does not name {p}"
        assert "Error" not in e.message and "Traceback" not in e.message, e.message


FILES_NAME = [""]


@pytest.mark.slow
@pytest.mark.parametrize("name", list(PARSERS))
def test_mutated_files_read_or_are_refused(name, tmp_path):
    kind, parse, mutation = PARSERS[name]
    data = FILES[kind].read_bytes()
    parse(FILES[kind])  # the unmutated file is valid
    FILES_NAME[0] = FILES[kind].name

    @SETTINGS
    @given(mutation(data))
    def check(mutated):
        _run(parse, mutated, tmp_path)

    check()
