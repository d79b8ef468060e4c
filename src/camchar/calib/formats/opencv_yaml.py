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

from camchar.calib.formats._common import OPENCV_MODEL_NAMES, check_image_size, intrinsics_dist, model_from_intrinsics
from camchar.calib.model import CameraModel
from camchar.errors import InputError
from camchar.io.atomic import atomic_write_text, check_writable
from camchar.io.textfile import read_text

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


def _read_nodes(path) -> tuple:
    """``(K, D, width, height, distortion_model)`` as OpenCV reads them; InputError naming the file
    for text OpenCV cannot parse (truncated or malformed matrices raise inside ``cv2.FileStorage``)."""
    text = read_text(path, "OpenCV YAML")
    if not text.strip():
        raise InputError("empty file; not an OpenCV YAML file", path)
    try:
        fs = cv2.FileStorage(text, cv2.FILE_STORAGE_READ | cv2.FILE_STORAGE_MEMORY)
    except (cv2.error, SystemError) as e:
        raise InputError(f"not a readable OpenCV YAML file ({_cv_reason(e)})", path) from None
    try:
        K = fs.getNode("camera_matrix").mat()
        D = fs.getNode("distortion_coefficients").mat()
        w = fs.getNode("image_width").real()
        h = fs.getNode("image_height").real()
        dm = fs.getNode("distortion_model")
        dm = dm.string() if dm.isString() else "" if dm.empty() else None
    except (cv2.error, SystemError) as e:
        raise InputError(f"not a readable OpenCV YAML file ({_cv_reason(e)})", path) from None
    finally:
        fs.release()
    if dm is None:
        raise InputError("distortion_model must be a name (plumb_bob, rational_polynomial or fisheye)", path)
    return K, D, w, h, dm


def _cv_reason(e: Exception) -> str:
    """The useful part of an OpenCV error: the failed check, without file names and line numbers."""
    text = str(e.__cause__ or e).strip().splitlines()[-1] if str(e.__cause__ or e).strip() else ""
    if "Assertion failed" in text:
        text = text.split("Assertion failed)")[-1].split(" in function")[0].strip()
        return f"malformed matrix or value: {text}"[:160]
    return "malformed or truncated YAML"


def read_opencv_yaml(path) -> CameraModel:
    """Read OpenCV calibration YAML (camchar's or any with the standard keys).

    Raises
    ------
    InputError
        Naming the file: unreadable, binary or malformed text, missing or non-finite entries,
        a zero or negative focal length, an image size that is not positive.
    """
    if not Path(path).is_file():
        raise InputError("no such file", path)
    K, D, w, h, dm = _read_nodes(path)
    if K is None or K.shape != (3, 3):
        raise InputError("missing or malformed camera_matrix (need a 3x3 opencv-matrix)", path)
    if D is None:
        raise InputError("missing distortion_coefficients", path)
    if not (np.isfinite(w) and np.isfinite(h) and w > 0 and h > 0):
        raise InputError("missing image_width / image_height (need positive whole numbers)", path)
    size = check_image_size((w, h), path)
    D = D.ravel()
    if dm in _FROM_OPENCV:
        name = _FROM_OPENCV[dm]
    elif dm:
        raise InputError(f"unknown distortion_model {dm!r}; known: {', '.join(_FROM_OPENCV)}", path)
    else:
        name = "opencv-rational" if D.size > 5 else "pinhole-brown"
    return model_from_intrinsics(name, size, K, D, meta={"source": str(path)}, path=path)
