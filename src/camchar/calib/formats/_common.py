"""Helpers shared by the format modules: lazy model lookup, OpenCV-style parameter access, and
the validation of every model read from a file (image size, finite parameters)."""

from __future__ import annotations

import importlib

import numpy as np

from camchar.calib.model import MODELS, CameraModel, model_from_dict
from camchar.errors import InputError
from camchar.io.numbers import MAX_SIDE_PX, check_image_size, check_number

__all__ = ["make_model", "check_model_dict", "check_image_size", "intrinsics_dist", "model_from_intrinsics",
           "OPENCV_MODEL_NAMES", "MAX_SIDE_PX"]
#: Smallest focal length accepted (pixels): below it a pixel spans more than 89 degrees, and
#: subnormal values (1e-320) overflow the projection.
MIN_FOCAL_PX = 0.01
#: Parameters that are focal lengths (pixels): at least ``MIN_FOCAL_PX``.
_FOCAL = ("fx", "fy")

#: camchar model name -> module that registers it (imported only when needed).
_LAZY_MODULES = {"opencv-fisheye": "camchar.calib.fisheye", "mrcal": "camchar.calib.mrcal_model"}

#: OpenCV distortion model names (the ``distortion_model`` key camchar writes).
OPENCV_MODEL_NAMES = {"pinhole-brown": "plumb_bob", "opencv-rational": "rational_polynomial",
                      "opencv-fisheye": "fisheye"}


def check_model_dict(d, path=None) -> dict:
    """Validate the numbers of a model's ``to_dict()`` form read from a file.

    Image size: two whole numbers in ``1..MAX_SIDE_PX``; every parameter a finite number of
    sensible magnitude (``fx``, ``fy`` positive), so a zero focal length or a ``1e300``
    coefficient is refused here, naming the file, instead of giving NaN projections later.
    """
    if not isinstance(d, dict):
        raise InputError("a camera model must be a mapping of 'model', 'image_size' and 'params'", path)
    for k in ("model", "image_size"):
        if k not in d:
            raise InputError(f"the camera model lacks {k!r}", path)
    if not isinstance(d["model"], str):
        raise InputError(f"'model' must be a lens model name, got {d['model']!r}"[:200], path)
    d = dict(d, image_size=list(check_image_size(d["image_size"], path)))
    p = d.get("params", {})
    items = p.items() if isinstance(p, dict) else enumerate(p) if isinstance(p, (list, tuple)) else None
    if items is None:
        raise InputError("'params' must be a mapping of name -> number (or a list of numbers)", path)
    for k, v in items:
        name = str(k) if isinstance(p, dict) else f"parameter {k}"
        if name in _FOCAL:
            check_number(v, name, path, low=MIN_FOCAL_PX, limit=1e9)
        else:
            check_number(v, name, path, limit=1e12)
    return d


def make_model(d: dict, path=None) -> CameraModel:
    """:func:`model_from_dict` after :func:`check_model_dict`, importing the module of a model
    that is registered lazily; every failure is :class:`InputError` naming ``path``."""
    d = check_model_dict(d, path)
    name = d.get("model")
    if name not in MODELS and name in _LAZY_MODULES:
        try:
            importlib.import_module(_LAZY_MODULES[name])
        except ModuleNotFoundError:
            raise InputError(f"lens model {name!r} needs {_LAZY_MODULES[name]}, which is not available", path) from None
    try:
        return model_from_dict(d)
    except InputError as e:
        raise InputError(e.message, path or e.path, e.line) from None
    except (KeyError, TypeError, ValueError, IndexError) as e:
        what = f"lacks {e.args[0]!r}" if isinstance(e, KeyError) else "has malformed parameters"
        raise InputError(f"the {name} camera model {what}", path) from None


def intrinsics_dist(model: CameraModel) -> tuple[str, np.ndarray, np.ndarray] | None:
    """``(camchar name, K, dist)`` for a model expressible as OpenCV intrinsics, else None.

    Works from ``to_dict()`` and parameter names, so models defined elsewhere (fisheye, mrcal
    with an OpenCV lens model) need no import here.
    """
    d = model.to_dict()
    name = d["model"]
    p = d.get("params", {})
    if name == "mrcal":
        lm = d.get("lensmodel", "")
        vec = np.asarray(list(p.values()) if isinstance(p, dict) else p, dtype=float)
        target = {"LENSMODEL_OPENCV4": "pinhole-brown", "LENSMODEL_OPENCV5": "pinhole-brown",
                  "LENSMODEL_OPENCV8": "opencv-rational", "LENSMODEL_PINHOLE": "pinhole-brown"}.get(lm)
        if target is None:
            return None
        dist = vec[4:]
        if target == "pinhole-brown":
            dist = np.pad(dist, (0, 5 - dist.size))
        return target, _K(*vec[:4]), dist
    if name not in OPENCV_MODEL_NAMES or not isinstance(p, dict):
        return None
    names = {"pinhole-brown": ("k1", "k2", "p1", "p2", "k3"),
             "opencv-rational": ("k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"),
             "opencv-fisheye": ("k1", "k2", "k3", "k4")}[name]
    try:
        K = _K(p["fx"], p["fy"], p["cx"], p["cy"])
        dist = np.array([p[n] for n in names], dtype=float)
    except KeyError:
        return None
    return name, K, dist


def _K(fx, fy, cx, cy) -> np.ndarray:
    return np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]], dtype=float)


def model_from_intrinsics(name: str, image_size, K: np.ndarray, dist: np.ndarray, meta=None, path=None) -> CameraModel:
    """Build a camchar model from OpenCV ``K`` and distortion coefficients."""
    K = np.asarray(K, dtype=float).reshape(3, 3)
    dist = np.asarray(dist, dtype=float).ravel()
    if not (np.all(np.isfinite(K)) and np.all(np.isfinite(dist))):
        raise InputError("camera matrix and distortion coefficients must be finite numbers", path)
    if abs(K[0, 1]) > 1e-12:
        raise InputError(f"camera matrix has skew {K[0, 1]}; camchar models have none", path)
    want = {"pinhole-brown": 5, "opencv-rational": 8, "opencv-fisheye": 4}[name]
    if name == "pinhole-brown" and dist.size in (4, 5):
        dist = np.pad(dist, (0, 5 - dist.size))
    elif name == "opencv-rational" and dist.size in (5, 8):
        dist = np.pad(dist, (0, 8 - dist.size))
    if dist.size != want:
        raise InputError(f"{name} needs {want} distortion coefficients, file has {dist.size}", path)
    names = {"pinhole-brown": ("k1", "k2", "p1", "p2", "k3"),
             "opencv-rational": ("k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"),
             "opencv-fisheye": ("k1", "k2", "k3", "k4")}[name]
    params = {"fx": K[0, 0], "fy": K[1, 1], "cx": K[0, 2], "cy": K[1, 2]}
    params.update({n: float(v) for n, v in zip(names, dist)})
    d = {"model": name, "image_size": list(image_size), "params": params}
    if meta:
        d["meta"] = meta
    return make_model(d, path)
