"""mrcal ``.cameramodel`` files, written and read by mrcal itself.

SYNOPSIS
--------
>>> import tempfile, os
>>> from camchar.calib import PinholeBrown
>>> from camchar.calib.formats.mrcal_file import write_cameramodel, read_cameramodel
>>> cam = PinholeBrown((768, 576), fx=400.0, fy=400.0, cx=383.5, cy=287.5, k1=-0.2)
>>> path = os.path.join(tempfile.mkdtemp(), "cam.cameramodel")
>>> _ = write_cameramodel(path, cam)
>>> read_cameramodel(path) == cam
True

Mapping: ``pinhole-brown`` <-> ``LENSMODEL_OPENCV5``, ``opencv-rational`` <->
``LENSMODEL_OPENCV8`` (mrcal's intrinsics are ``fx fy cx cy`` then OpenCV's distortion
coefficients in OpenCV's order), ``mrcal`` models natively. mrcal has no equivalent of OpenCV's
fisheye (equidistant + k1..k4) model, so ``opencv-fisheye`` cannot be written; neither can the
polynomial angle model. Other mrcal lens models are read as camchar ``mrcal`` models.
mrcal writes the intrinsics with about 10 significant digits, so a round trip is exact to
~1e-10 relative (projections to ~1e-8 px), not bit for bit.

References
----------
- Kogan, D. mrcal: the ``.cameramodel`` file format and lens models
  (https://mrcal.secretsauce.net/lensmodels.html).
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from camchar.calib.formats._common import intrinsics_dist, make_model
from camchar.calib.model import CameraModel
from camchar.errors import InputError
from camchar.io.atomic import atomic_write_text, check_writable
from camchar.io.textfile import read_text

__all__ = ["format_cameramodel", "write_cameramodel", "read_cameramodel", "mrcal_intrinsics"]

_TO_MRCAL = {"pinhole-brown": "LENSMODEL_OPENCV5", "opencv-rational": "LENSMODEL_OPENCV8"}
_FROM_MRCAL = {"LENSMODEL_OPENCV5": "pinhole-brown", "LENSMODEL_OPENCV8": "opencv-rational"}


def mrcal_intrinsics(model: CameraModel) -> tuple[str, np.ndarray] | None:
    """``(lensmodel, intrinsics)`` for mrcal, or None when mrcal cannot express the model."""
    d = model.to_dict()
    if d["model"] == "mrcal":
        p = d["params"]
        return d["lensmodel"], np.asarray(list(p.values()) if isinstance(p, dict) else p, dtype=float)
    if d["model"] in _TO_MRCAL:
        _, K, dist = intrinsics_dist(model)
        return _TO_MRCAL[d["model"]], np.concatenate([[K[0, 0], K[1, 1], K[0, 2], K[1, 2]], dist])
    return None


def format_cameramodel(model: CameraModel) -> str:
    """``.cameramodel`` text written by ``mrcal.cameramodel(...).write()``."""
    import mrcal

    got = mrcal_intrinsics(model)
    if got is None:
        why = " (mrcal has no OpenCV-fisheye lens model)" if model.name == "opencv-fisheye" else ""
        raise InputError(f"lens model {model.name!r} cannot be written as a mrcal .cameramodel{why}")
    cm = mrcal.cameramodel(intrinsics=got, imagersize=np.array(model.image_size), rt_cam_ref=np.zeros(6))
    buf = io.StringIO()
    cm.write(buf, note=f"written by camchar from a {model.name} model")
    return buf.getvalue()


def write_cameramodel(path, model: CameraModel, force: bool = False) -> Path:
    """Write a ``.cameramodel`` atomically."""
    check_writable(path, force)
    return atomic_write_text(path, format_cameramodel(model), force=force)


def read_cameramodel(path) -> CameraModel:
    """Read a mrcal ``.cameramodel`` with ``mrcal.cameramodel``."""
    import mrcal

    if not Path(path).is_file():
        raise InputError("no such file", path)
    text = read_text(path, ".cameramodel")
    try:
        cm = mrcal.cameramodel(io.StringIO(text))
        lm, intr = cm.intrinsics()
        size = [v for v in cm.imagersize()]
    except Exception:  # noqa: BLE001 - mrcal raises plain Exceptions (and others) for bad files
        raise InputError("not a readable mrcal .cameramodel (malformed, truncated or an unknown lens model)",
                         path) from None
    if not np.all(np.isfinite(np.asarray(intr, dtype=float))):
        raise InputError("the intrinsics must be finite numbers", path)
    meta = {"source": str(path)}
    if lm in _FROM_MRCAL:
        name = _FROM_MRCAL[lm]
        names = ("k1", "k2", "p1", "p2", "k3") + (("k4", "k5", "k6") if name == "opencv-rational" else ())
        params = dict(zip(("fx", "fy", "cx", "cy") + names, (float(v) for v in intr)))
        return make_model({"model": name, "image_size": size, "params": params, "meta": meta}, path)
    return make_model({"model": "mrcal", "lensmodel": lm, "image_size": size,
                       "params": [float(v) for v in intr], "meta": meta}, path)
