"""ROS ``camera_info`` calibration YAML (the file ``camera_calibration`` writes).

SYNOPSIS
--------
>>> import tempfile, os
>>> from camchar.calib import OpenCVRational
>>> from camchar.calib.formats.ros_yaml import write_ros_yaml, read_ros_yaml
>>> cam = OpenCVRational((640, 480), fx=500.0, fy=500.0, cx=320.0, cy=240.0, k1=0.1, k4=0.05)
>>> path = os.path.join(tempfile.mkdtemp(), "cam.ros.yaml")
>>> _ = write_ros_yaml(path, cam, camera_name="eyecam")
>>> read_ros_yaml(path) == cam
True

Keys: ``image_width``, ``image_height``, ``camera_name``, ``camera_matrix``,
``distortion_model`` (``plumb_bob``, ``rational_polynomial`` or ``equidistant`` for the OpenCV
fisheye model), ``distortion_coefficients``, ``rectification_matrix`` (identity for a
monocular camera) and ``projection_matrix`` (``[K | 0]``); matrices as ``{rows, cols, data}``.

References
----------
- ROS ``sensor_msgs/CameraInfo`` message and ``camera_calibration_parsers`` YAML layout.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from camchar.calib.formats._common import check_image_size, intrinsics_dist, model_from_intrinsics
from camchar.calib.model import CameraModel
from camchar.errors import InputError
from camchar.io.atomic import atomic_write_text, check_writable
from camchar.io.numbers import check_int, check_number
from camchar.io.textfile import read_text
from camchar.io.yamlfile import parse_yaml

__all__ = ["format_ros_yaml", "write_ros_yaml", "read_ros_yaml", "ROS_MODEL_NAMES"]

ROS_MODEL_NAMES = {"pinhole-brown": "plumb_bob", "opencv-rational": "rational_polynomial",
                   "opencv-fisheye": "equidistant"}
_FROM_ROS = {v: k for k, v in ROS_MODEL_NAMES.items()}


def _mat(a: np.ndarray) -> dict:
    a = np.atleast_2d(np.asarray(a, dtype=float))
    return {"rows": int(a.shape[0]), "cols": int(a.shape[1]), "data": [float(v) for v in a.ravel()]}


def format_ros_yaml(model: CameraModel, camera_name: str = "camera") -> str:
    """ROS camera_info YAML text for an OpenCV-family model."""
    got = intrinsics_dist(model)
    if got is None:
        raise InputError(f"lens model {model.name!r} cannot be written as ROS camera_info (not an OpenCV model)")
    name, K, dist = got
    P = np.hstack([K, np.zeros((3, 1))])
    doc = {
        "image_width": int(model.image_size[0]),
        "image_height": int(model.image_size[1]),
        "camera_name": str(camera_name),
        "camera_matrix": _mat(K),
        "distortion_model": ROS_MODEL_NAMES[name],
        "distortion_coefficients": _mat(dist.reshape(1, -1)),
        "rectification_matrix": _mat(np.eye(3)),
        "projection_matrix": _mat(P),
    }
    return yaml.safe_dump(doc, sort_keys=False, default_flow_style=None)


def write_ros_yaml(path, model: CameraModel, camera_name: str = "camera", force: bool = False) -> Path:
    """Write ROS camera_info YAML atomically."""
    check_writable(path, force)
    return atomic_write_text(path, format_ros_yaml(model, camera_name), force=force)


def _read_mat(doc, key, path, shape=None):
    m = doc.get(key)
    if not isinstance(m, dict) or "data" not in m:
        raise InputError(f"missing or malformed {key} (need rows, cols, data)", path)
    data = m["data"]
    if not isinstance(data, list):
        raise InputError(f"{key}: data must be a list of numbers", path)
    a = np.array([check_number(v, f"{key} value {k + 1}", path, limit=1e12) for k, v in enumerate(data)])
    r = check_int(m.get("rows", 1), f"{key} rows", path, low=1, high=100)
    c = check_int(m.get("cols", a.size), f"{key} cols", path, low=1, high=100)
    if r * c != a.size:
        raise InputError(f"{key}: {a.size} data values do not fill {r} rows x {c} cols", path)
    a = a.reshape(r, c)
    if shape is not None and a.shape != shape:
        raise InputError(f"{key} must be {shape[0]}x{shape[1]}, got {a.shape[0]}x{a.shape[1]}", path)
    return a


def read_ros_yaml(path) -> CameraModel:
    """Read a ROS camera_info YAML file."""
    text = read_text(path, "YAML")
    doc = parse_yaml(text, path)
    if not isinstance(doc, dict):
        raise InputError("not a ROS camera_info YAML mapping", path)
    for k in ("image_width", "image_height", "distortion_model"):
        if k not in doc:
            raise InputError(f"missing {k}", path)
    dm = doc["distortion_model"]
    if not isinstance(dm, str) or dm not in _FROM_ROS:
        raise InputError(f"unknown distortion_model {dm!r}; known: {', '.join(_FROM_ROS)}", path)
    K = _read_mat(doc, "camera_matrix", path, (3, 3))
    D = _read_mat(doc, "distortion_coefficients", path).ravel()
    meta = {"source": str(path), "camera_name": doc.get("camera_name")}
    size = check_image_size((doc["image_width"], doc["image_height"]), path, what="image_width/image_height:")
    meta["camera_name"] = None if meta["camera_name"] is None else str(meta["camera_name"])
    return model_from_intrinsics(_FROM_ROS[dm], size, K, D, meta=meta, path=path)
