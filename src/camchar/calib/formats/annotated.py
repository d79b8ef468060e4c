"""Model files with comment lines: an approximated model's error stated in the file itself.

OpenCV YAML, ROS ``camera_info`` YAML and mrcal ``.cameramodel`` files all allow ``#`` comments;
:func:`write_annotated` writes a model through the format's own formatter and adds the lines
where the format allows them (after OpenCV's ``%YAML`` directive and document start, at the
top of the others), so every reader still reads the file.

SYNOPSIS
--------
>>> import os, tempfile
>>> from camchar.calib import PinholeBrown
>>> from camchar.calib.formats import read_model
>>> cam = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=319.5, cy=239.5, k1=-0.1)
>>> path = os.path.join(tempfile.mkdtemp(), "cam.opencv.yaml")
>>> _ = write_annotated(path, cam, "opencv", ["fitted to 100 rays: max 0.1 px"])
>>> open(path).read().splitlines()[:3]
['%YAML 1.2', '---', '# fitted to 100 rays: max 0.1 px']
>>> read_model(path) == cam
True

References
----------
- OpenCV, "File Input and Output using XML / YAML / JSON files"; YAML 1.2 (comments);
  ROS camera_calibration_parsers; mrcal ``.cameramodel`` format.
"""

from __future__ import annotations

from pathlib import Path

from camchar.calib.formats import mrcal_file, opencv_yaml, ros_yaml
from camchar.calib.model import CameraModel
from camchar.errors import InputError
from camchar.io.atomic import atomic_write_text, check_writable

__all__ = ["ANNOTATABLE", "format_annotated", "write_annotated"]


def _after_document_start(text: str, comments: list[str]) -> str:
    lines = text.splitlines()
    at = next((i + 1 for i, ln in enumerate(lines[:3]) if ln.strip() == "---"),
              1 if lines[:1] and lines[0].startswith("%") else 0)
    return "\n".join(lines[:at] + comments + lines[at:]) + "\n"


def _at_top(text: str, comments: list[str]) -> str:
    return "\n".join(comments) + "\n" + text


#: Formats that take comment lines: name -> (formatter(model) -> text, where the comments go).
ANNOTATABLE = {
    "opencv": (opencv_yaml.format_opencv_yaml, _after_document_start),
    "ros": (ros_yaml.format_ros_yaml, _at_top),
    "mrcal": (mrcal_file.format_cameramodel, _at_top),
}


def format_annotated(model: CameraModel, fmt: str, lines: list[str]) -> str:
    """Text of ``model`` in ``fmt`` with ``lines`` as ``#`` comments.

    Examples
    --------
    >>> from camchar.calib import PinholeBrown
    >>> t = format_annotated(PinholeBrown((64, 48), 50.0, 50.0, 31.5, 23.5), "ros", ["max 0.1 px"])
    >>> t.splitlines()[0]
    '# max 0.1 px'
    """
    if fmt not in ANNOTATABLE:
        raise InputError(f"format {fmt!r} takes no comments; formats that do: {', '.join(ANNOTATABLE)}")
    formatter, place = ANNOTATABLE[fmt]
    comments = ["# " + ln.replace("\n", " ") for ln in lines]
    return place(formatter(model), comments)


def write_annotated(path, model: CameraModel, fmt: str, lines: list[str], force: bool = False) -> dict:
    """Write ``model`` in ``fmt`` with comment ``lines``, atomically (no overwrite unless ``force``).

    Returns
    -------
    dict
        ``path`` and ``format``, as :func:`camchar.calib.formats.write_model` returns.
    """
    check_writable(path, force)
    atomic_write_text(Path(path), format_annotated(model, fmt, lines), force=force)
    return {"path": str(path), "format": fmt}
