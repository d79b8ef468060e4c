"""Calibration-target detection: chessboard, ChArUco, symmetric and asymmetric dot grids.

SYNOPSIS
--------
>>> from camchar.detect import detect_chessboard, detect_images          # doctest: +SKIP
>>> det = detect_chessboard(image, 9, 6)                                 # doctest: +SKIP
>>> dets = detect_images(["calib/*.png"], Board("chessboard", 9, 6, 0.026), workers=2)  # doctest: +SKIP
>>> save_detections("detections.json", dets)                            # doctest: +SKIP

Modules: ``chessboard``, ``charuco``, ``dots`` (one detector per pattern, plain functions
over arrays returning a :class:`Detection`), ``board`` (registry ``DETECTORS`` and
``detect_board``), ``refine`` (subpixel corner and dot refinement), ``ordering`` (one
feature labelling across views), ``batch`` (files, folders, globs, video; parallel),
``overlay`` (what was found, drawn), ``result`` (the detections file).
"""

from __future__ import annotations

import importlib

from camchar.detect.result import Detection, DetectionSet, load_detections, save_detections

_LAZY = {
    "detect_chessboard": "camchar.detect.chessboard",
    "detect_charuco": "camchar.detect.charuco",
    "detect_dots": "camchar.detect.dots",
    "detect_board": "camchar.detect.board",
    "DETECTORS": "camchar.detect.board",
    "detect_images": "camchar.detect.batch",
    "detect_one": "camchar.detect.batch",
    "detection_set": "camchar.detect.batch",
    "expand_inputs": "camchar.detect.batch",
    "collect_video_frames": "camchar.detect.batch",
    "read_image": "camchar.detect.batch",
    "canonical_order": "camchar.detect.ordering",
    "draw_detection": "camchar.detect.overlay",
}

__all__ = ["Detection", "DetectionSet", "load_detections", "save_detections", *sorted(_LAZY)]


def __getattr__(name):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'camchar.detect' has no attribute {name!r}")
