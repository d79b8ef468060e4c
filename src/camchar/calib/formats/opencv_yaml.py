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
import yaml

from camchar.calib.formats._common import OPENCV_MODEL_NAMES, check_image_size, intrinsics_dist, model_from_intrinsics
from camchar.calib.model import CameraModel
from camchar.errors import InputError
from camchar.io.atomic import atomic_write_text, check_writable
from camchar.io.numbers import check_int, check_number
from camchar.io.textfile import read_text
from camchar.io.yamlfile import parse_yaml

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


class _Loader(yaml.SafeLoader):
    """PyYAML's pure-Python safe loader with OpenCV's ``!!opencv-matrix`` tag (any other tag is
    read as its plain value)."""


def _tagged(loader, suffix, node):
    if isinstance(node, yaml.MappingNode):
        return loader.construct_mapping(node, deep=True)
    if isinstance(node, yaml.SequenceNode):
        return loader.construct_sequence(node, deep=True)
    return loader.construct_scalar(node)


_Loader.add_multi_constructor("tag:yaml.org,2002:opencv-", _tagged)
_Loader.add_multi_constructor("!", _tagged)


def _matrix(doc: dict, key: str, path) -> np.ndarray | None:
    """The ``rows x cols`` matrix stored under ``key`` (None when absent), every value checked."""
    m = doc.get(key)
    if m is None:
        return None
    if not isinstance(m, dict) or not isinstance(m.get("data"), list):
        raise InputError(f"{key} must be an opencv-matrix (rows, cols, dt, data)", path)
    r = check_int(m.get("rows"), f"{key} rows", path, low=1, high=100)
    c = check_int(m.get("cols"), f"{key} cols", path, low=1, high=100)
    data = [check_number(v, f"{key} value {k + 1}", path, limit=1e12) for k, v in enumerate(m["data"])]
    if len(data) != r * c:
        raise InputError(f"{key}: {len(data)} data values do not fill {r} rows x {c} cols", path)
    return np.array(data, dtype=float).reshape(r, c)


def _read_nodes(path) -> tuple:
    """``(K, D, width, height, distortion_model)`` of an OpenCV YAML file.

    Parsed in Python (PyYAML) rather than by ``cv2.FileStorage``, which fails assertions on
    truncated matrices and can abort the whole process on malformed text.
    """
    text = read_text(path, "OpenCV YAML")
    lines = text.splitlines()
    if lines and lines[0].startswith("%YAML"):  # OpenCV writes "%YAML:1.0" or "%YAML 1.2"
        lines = lines[1:]
    doc = parse_yaml("\n".join(lines), path, "a readable OpenCV YAML file", _Loader,
                     first_line=1 + len(text.splitlines()) - len(lines))
    if not isinstance(doc, dict):
        raise InputError("not an OpenCV YAML file (no mapping of camera_matrix, distortion_coefficients, ...)", path)
    K = _matrix(doc, "camera_matrix", path)
    D = _matrix(doc, "distortion_coefficients", path)
    size = [doc.get(k) for k in ("image_width", "image_height")]
    dm = doc.get("distortion_model", "")
    if not isinstance(dm, str):
        raise InputError("distortion_model must be a name (plumb_bob, rational_polynomial or fisheye)", path)
    return K, D, size[0], size[1], dm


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
    if w is None or h is None:
        raise InputError("missing image_width / image_height", path)
    size = check_image_size((w, h), path, what="image_width/image_height:")
    D = D.ravel()
    if dm in _FROM_OPENCV:
        name = _FROM_OPENCV[dm]
    elif dm:
        raise InputError(f"unknown distortion_model {dm!r}; known: {', '.join(_FROM_OPENCV)}", path)
    else:
        name = "opencv-rational" if D.size > 5 else "pinhole-brown"
    return model_from_intrinsics(name, size, K, D, meta={"source": str(path)}, path=path)
