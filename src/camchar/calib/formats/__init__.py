"""Calibration file formats: Mfitvid imagecal, AVI1, OpenCV YAML, ROS camera_info, mrcal, JSON.

SYNOPSIS
--------
>>> import os, tempfile
>>> from camchar.calib import PinholeBrown
>>> from camchar.calib.formats import write_model, read_model, FORMATS_FOR_MODEL
>>> cam = PinholeBrown((768, 576), fx=1000.0, fy=1000.0, cx=383.5, cy=287.5, k1=-0.1)
>>> FORMATS_FOR_MODEL(cam)
['imagecal', 'opencv', 'mrcal', 'ros', 'json']
>>> d = tempfile.mkdtemp()
>>> info = write_model(os.path.join(d, "cam.imagecal.txt"), cam, "imagecal", order=3)
>>> info["approximation"][0]["order"], info["approximation"][0]["max_px"] < 5
(3, True)
>>> _ = write_model(os.path.join(d, "cam.opencv.yaml"), cam, "opencv")
>>> read_model(os.path.join(d, "cam.opencv.yaml")) == cam
True

Each format is an entry of :data:`FORMATS` (name -> :class:`Format`): adding a format is adding
an entry. ``write_model`` returns a dict of what was written (for imagecal, the polynomial
approximation error of each camera). AVI1 files hold marker observations, not camera models:
see :mod:`camchar.calib.formats.avi1`.

References
----------
- Hobbs, S. E. (2003). Cranfield College of Aeronautics Report 208 (imagecal, AVI1).
- OpenCV calib3d and FileStorage documentation; ROS sensor_msgs/CameraInfo; mrcal
  .cameramodel documentation.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from camchar.calib.formats import avi1, camchar_json, imagecal, mrcal_file, opencv_yaml, ros_yaml
from camchar.calib.model import CameraModel
from camchar.errors import InputError

__all__ = ["Format", "FORMATS", "FORMATS_FOR_MODEL", "write_model", "read_model", "sniff_format", "output_name"]


@dataclass(frozen=True)
class Format:
    """One file format: how to write and read it and which models it can express."""

    name: str
    suffix: str
    description: str
    write: Callable[..., dict]
    read: Callable[..., CameraModel]
    can_express: Callable[[CameraModel], bool]


def _w_imagecal(path, model, force=False, order=3, title=None, step_px=4.0, covered=None, **_):
    models = model if isinstance(model, (list, tuple)) else [model]
    cal = imagecal.imagecal_from_models(models, order=order, title=title, step_px=step_px, covered=covered)
    imagecal.write_imagecal(path, cal, force=force)
    return {"path": str(path), "format": "imagecal", "approximation": cal.approximation}


def _r_imagecal(path, camera=0, image_size=None, **_):
    cal = imagecal.read_imagecal(path, image_size=image_size)
    if not 0 <= camera < len(cal.cameras):
        raise InputError(f"camera {camera} requested, file holds {len(cal.cameras)}", path)
    return cal.cameras[camera]


def _w_simple(fn):
    def w(path, model, force=False, **_):  # format-specific options of other formats are ignored
        fn(path, model, force=force)
        return {"path": str(path)}

    return w


def _w_ros(path, model, force=False, camera_name="camera", **_):
    ros_yaml.write_ros_yaml(path, model, camera_name=camera_name, force=force)
    return {"path": str(path), "format": "ros"}


def _is_central(model) -> bool:
    return isinstance(model, CameraModel)


FORMATS: dict[str, Format] = {
    "imagecal": Format("imagecal", ".imagecal.txt", "Mfitvid image calibration (angle polynomial)",
                       _w_imagecal, _r_imagecal, _is_central),
    "opencv": Format("opencv", ".opencv.yaml", "OpenCV FileStorage YAML",
                     _w_simple(opencv_yaml.write_opencv_yaml), lambda p, **_: opencv_yaml.read_opencv_yaml(p),
                     opencv_yaml.can_write_opencv),
    "mrcal": Format("mrcal", ".cameramodel", "mrcal .cameramodel",
                    _w_simple(mrcal_file.write_cameramodel), lambda p, **_: mrcal_file.read_cameramodel(p),
                    lambda m: mrcal_file.mrcal_intrinsics(m) is not None),
    "ros": Format("ros", ".ros.yaml", "ROS camera_info YAML", _w_ros,
                  lambda p, **_: ros_yaml.read_ros_yaml(p), opencv_yaml.can_write_opencv),
    "json": Format("json", ".json", "camchar model JSON (to_dict)",
                   _w_simple(camchar_json.write_model_json),
                   lambda p, name=None, **_: camchar_json.read_model_json(p, name),
                   _is_central),
}


def FORMATS_FOR_MODEL(model: CameraModel) -> list[str]:  # noqa: N802 - name fixed by the interface
    """Names of the formats (in :data:`FORMATS` order) that can express ``model``."""
    return [n for n, f in FORMATS.items() if f.can_express(model)]


def output_name(stem: str, fmt: str) -> str:
    """File name for a model ``stem`` in ``fmt`` (e.g. ``poly3.imagecal.txt``)."""
    return stem + FORMATS[fmt].suffix


def write_model(path, model, fmt: str, force: bool = False, **kw) -> dict:
    """Write ``model`` to ``path`` in format ``fmt`` (atomically; no overwrite unless ``force``).

    Extra keywords go to the format: ``order`` and ``step_px`` for imagecal, ``camera_name``
    for ros. ``model`` may be a list of models for imagecal (one camera each).
    """
    if fmt not in FORMATS:
        raise InputError(f"unknown format {fmt!r}; known: {', '.join(FORMATS)}")
    f = FORMATS[fmt]
    first = model[0] if isinstance(model, (list, tuple)) else model
    if not f.can_express(first):
        raise InputError(
            f"lens model {first.name!r} cannot be written as {fmt}; "
            f"it can be written as {', '.join(FORMATS_FOR_MODEL(first))}"
        )
    info = f.write(path, model, force=force, **kw)
    info.setdefault("format", fmt)
    return info


def sniff_format(path) -> str:
    """Guess a model file's format from its name and content."""
    p = Path(path)
    name = p.name.lower()
    if name.endswith(".cameramodel"):
        return "mrcal"
    if name.endswith(".imagecal.txt") or name.endswith(".imagecal"):
        return "imagecal"
    try:
        head = p.read_text(errors="replace")[:4000]
    except OSError as e:
        raise InputError(f"cannot read: {e}", path) from None
    s = head.lstrip()
    if s.startswith("%YAML") or "!!opencv-matrix" in head:
        return "opencv"
    if "projection_matrix" in head or "camera_name" in head:
        return "ros"
    if s.startswith("{") and ("'lensmodel'" in head or '"lensmodel"' in head) and "intrinsics" in head:
        return "mrcal"
    if s.startswith("{"):
        return "json"
    first = [ln for ln in head.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if first and len(first[0].split()) >= 2 and all(t.lstrip("+-").isdigit() for t in first[0].split()[:2]):
        return "imagecal"
    raise InputError("cannot tell the file format; pass it explicitly (imagecal, opencv, mrcal, ros, json)", path)


def read_model(path, fmt: str | None = None, **kw) -> CameraModel:
    """Read a camera model from ``path``; ``fmt`` is sniffed when not given."""
    if not Path(path).is_file():
        raise InputError("no such file", path)
    fmt = fmt or sniff_format(path)
    if fmt not in FORMATS:
        raise InputError(f"unknown format {fmt!r}; known: {', '.join(FORMATS)}", path)
    return FORMATS[fmt].read(path, **kw)


# re-exported for convenience
read_imagecal = imagecal.read_imagecal
read_avi1 = avi1.read_avi1
