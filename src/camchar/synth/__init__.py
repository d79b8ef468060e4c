"""Synthetic images with known ground truth.

SYNOPSIS
--------
>>> from camchar.synth import preset_camera, render_calibration_set   # doctest: +SKIP
>>> from camchar.targets import Board                                 # doctest: +SKIP
>>> truth = render_calibration_set(preset_camera("eyecam"), Board("chessboard", 9, 6, 0.026),
...                                n_views=20, seed=1, out_dir="calib")  # doctest: +SKIP

Modules: ``cameras`` (presets such as ``eyecam``, data in ``data/cameras.yaml``), ``lenses``
(exact fisheye projections outside the pinhole family: equidistant, stereographic, equisolid,
Kannala-Brandt, as the ``RadialLens`` camera model), ``poses``
(calibration "dance"), ``patterns`` (board shaders), ``render`` (ray-traced, supersampled
renderer and sensor effects), ``truth`` (exact feature positions, ``truth.json``),
``calibset`` (a whole calibration set on disk), ``led_scene`` (LED images like the study's
Experiment 2, with camera colour presets).

This package imports nothing heavy on import; the names below load their module on first
use.
"""

from __future__ import annotations

import importlib

_LAZY = {
    "preset_camera": "camchar.synth.cameras",
    "RadialLens": "camchar.synth.lenses",
    "PROJECTIONS": "camchar.synth.lenses",
    "CAMERA_PRESETS": "camchar.synth.cameras",
    "sample_poses": "camchar.synth.poses",
    "Pose": "camchar.synth.poses",
    "Renderer": "camchar.synth.render",
    "RenderSettings": "camchar.synth.render",
    "feature_truth": "camchar.synth.truth",
    "load_truth": "camchar.synth.truth",
    "SynthTruth": "camchar.synth.truth",
    "render_calibration_set": "camchar.synth.calibset",
    # LED scenes for the colour analysis (Experiment 2)
    "render_led_scene": "camchar.synth.led_scene",
    "experiment2_scenes": "camchar.synth.led_scene",
    "write_experiment2": "camchar.synth.led_scene",
    "led_camera_preset": ("camchar.synth.led_scene", "camera_preset"),
}

__all__ = sorted(_LAZY)


def __getattr__(name):
    if name in _LAZY:
        target = _LAZY[name]
        module, attr = target if isinstance(target, tuple) else (target, name)
        return getattr(importlib.import_module(module), attr)
    raise AttributeError(f"module 'camchar.synth' has no attribute {name!r}")
