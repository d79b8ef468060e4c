"""camchar's own JSON model file: ``model.to_dict()`` with a schema tag.

SYNOPSIS
--------
>>> import tempfile, os
>>> from camchar.calib import PolyAngle
>>> from camchar.calib.formats.camchar_json import write_model_json, read_model_json
>>> cam = PolyAngle.first_order((768, 576), 2.2e-3, 2.3e-3)
>>> path = os.path.join(tempfile.mkdtemp(), "cam.json")
>>> _ = write_model_json(path, cam)
>>> read_model_json(path) == cam
True

A ``calibration.json`` summary holding several models (``{"models": {name: model_dict}}``
or ``{"models": [model_dict, ...]}``) is read too: pick one with ``name``.
"""

from __future__ import annotations

from pathlib import Path

from camchar.calib.formats._common import make_model
from camchar.calib.model import CameraModel
from camchar.errors import InputError
from camchar.io.atomic import atomic_write_json, check_writable
from camchar.io.jsonfile import read_json

__all__ = ["SCHEMA", "write_model_json", "read_model_json"]

SCHEMA = "camchar.camera-model/1"


def write_model_json(path, model: CameraModel, force: bool = False) -> Path:
    """Write ``model.to_dict()`` (plus the schema tag) as JSON atomically."""
    check_writable(path, force)
    d = {"schema": SCHEMA}
    d.update(model.to_dict())
    return atomic_write_json(path, d, force=force)


def read_model_json(path, name: str | None = None) -> CameraModel:
    """Read a camchar model JSON file (or one model of a ``calibration.json``)."""
    d = read_json(path)
    if isinstance(d, dict) and "model" not in d and "models" in d:
        models = d["models"]
        if isinstance(models, dict):
            items = list(models.items())
        elif isinstance(models, list) and all(isinstance(m, dict) for m in models):
            items = [(m.get("model") if isinstance(m.get("model"), str) else k, m) for k, m in enumerate(models)]
        else:
            raise InputError("'models' must be a mapping of name -> model (or a list of models)", path)
        if not items:
            raise InputError("no models in this file", path)
        if name is None:
            if len(items) > 1:
                raise InputError(f"{len(items)} models in this file; "
                                 f"choose one of {', '.join(str(k) for k, _ in items)}", path)
            d = items[0][1]
        else:
            hit = [m for k, m in items if k == name]
            if not hit:
                raise InputError(f"no model named {name!r}; have {', '.join(str(k) for k, _ in items)}", path)
            d = hit[0]
    if not isinstance(d, dict):
        raise InputError("a camera model JSON file must hold an object", path)
    if isinstance(d.get("model"), dict):  # a calibration.json fit: {"model": model_dict, "rms...": ...}
        d = d["model"]
    d = {k: v for k, v in d.items() if k != "schema"}
    return make_model(d, path)
