"""OpenCV calibration YAML (``cv2.FileStorage``): camera matrix, distortion, image size.

SYNOPSIS
--------
>>> import tempfile, os, numpy as np
>>> from camchar.calib import PinholeBrown
>>> from camchar.calib.formats.opencv_yaml import write_opencv_yaml, read_opencv_yaml
>>> cam = PinholeBrown((768, 576), fx=400.0, fy=401.0, cx=383.0, cy=288.0, k1=-0.3)
>>> path = os.path.join(tempfile.mkdtemp(), "cam.opencv.yaml")
>>> _ = write_opencv_yaml(path, cam)
>>> read_opencv_yaml(path) == cam
True

Keys: ``image_width``, ``image_height``, ``camera_matrix`` (3x3), ``distortion_coefficients``
(1xN: 5 for ``plumb_bob``, 8 for ``rational_polynomial``, 4 for ``fisheye``) and
``distortion_model``, the name that tells which OpenCV function projects with them
(``cv2.projectPoints`` or ``cv2.fisheye.projectPoints``).

References
----------
- OpenCV documentation, "File Input and Output using XML / YAML / JSON files" and the
  calib3d / fisheye camera models.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from camchar.calib.formats._common import OPENCV_MODEL_NAMES, intrinsics_dist, model_from_intrinsics
from camchar.calib.model import CameraModel
from camchar.errors import InputError
from camchar.io.atomic import atomic_write_text, check_writable

__all__ = ["format_opencv_yaml", "write_opencv_yaml", "read_opencv_yaml", "can_write_opencv"]

_FROM_OPENCV = {v: k for k, v in OPENCV_MODEL_NAMES.items()}


def can_write_opencv(model: CameraModel) -> bool:
    """True when ``model`` is one of OpenCV's lens models."""
    return intrinsics_dist(model) is not None


def format_opencv_yaml(model: CameraModel) -> str:
    """YAML text (written by ``cv2.FileStorage`` itself, so OpenCV reads it back)."""
    got = intrinsics_dist(model)
    if got is None:
        raise InputError(f"lens model {model.name!r} cannot be written as OpenCV YAML (not an OpenCV model)")
    name, K, dist = got
    fs = cv2.FileStorage("out.yaml", cv2.FILE_STORAGE_WRITE | cv2.FILE_STORAGE_MEMORY)
    fs.write("image_width", int(model.image_size[0]))
    fs.write("image_height", int(model.image_size[1]))
    fs.write("camera_matrix", K)
    fs.write("distortion_coefficients", dist.reshape(1, -1))
    fs.write("distortion_model", OPENCV_MODEL_NAMES[name])
    fs.write("camchar_model", name)
    return fs.releaseAndGetString()


def write_opencv_yaml(path, model: CameraModel, force: bool = False) -> Path:
    """Write ``model`` as OpenCV YAML atomically."""
    check_writable(path, force)
    return atomic_write_text(path, format_opencv_yaml(model), force=force)


def read_opencv_yaml(path) -> CameraModel:
    """Read OpenCV calibration YAML (camchar's or any with the standard keys)."""
    if not Path(path).is_file():
        raise InputError("no such file", path)
    try:
        fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    except cv2.error as e:
        raise InputError(f"not an OpenCV YAML file: {str(e).strip().splitlines()[-1]}", path) from None
    try:
        K = fs.getNode("camera_matrix").mat()
        D = fs.getNode("distortion_coefficients").mat()
        w = fs.getNode("image_width").real()
        h = fs.getNode("image_height").real()
        dm = fs.getNode("distortion_model")
        dm = dm.string() if not dm.empty() else ""
    finally:
        fs.release()
    if K is None or K.shape != (3, 3):
        raise InputError("missing or malformed camera_matrix (need a 3x3 opencv-matrix)", path)
    if D is None:
        raise InputError("missing distortion_coefficients", path)
    if not (w > 0 and h > 0):
        raise InputError("missing image_width / image_height", path)
    D = D.ravel()
    if dm in _FROM_OPENCV:
        name = _FROM_OPENCV[dm]
    elif dm:
        raise InputError(f"unknown distortion_model {dm!r}; known: {', '.join(_FROM_OPENCV)}", path)
    else:
        name = "opencv-rational" if D.size > 5 else "pinhole-brown"
    return model_from_intrinsics(name, (int(w), int(h)), K, D, meta={"source": str(path)}, path=path)
