"""LED finding on rendered scenes at known subpixel positions; the detector file."""

from __future__ import annotations

import json

import numpy as np
import pytest

from camchar.colour.blobs import Detector, detect_leds, find_leds, load_detector, save_detector
from camchar.errors import InputError
from camchar.synth.led_scene import LED, LEDScene, camera_preset, experiment2_scenes, render_led_scene


def _errors(image, truth, blobs):
    assert len(blobs) == len(truth["leds"])
    return [min(np.hypot(b.col - t["col"], b.row - t["row"]) for b in blobs) for t in truth["leds"]]


@pytest.mark.parametrize("camera", ["consumer", "eyecam"])
def test_finds_rendered_leds_within_0_2_px(camera):
    errs = []
    for seed in (11,):
        for name, scene in experiment2_scenes(seed)[:6]:
            if camera == "eyecam" and name == "0004":
                continue  # saturated 3-px LEDs: see the next test
            img, truth = render_led_scene(scene, camera, seed=seed)
            errs += _errors(img, truth, find_leds(img))
    assert max(errs) < 0.2, errs
    assert np.mean(errs) < 0.1


def test_heavily_saturated_small_leds_bias_bounded():
    # Eyecam at 2.3 m in room light: a ~4 px clipped top-hat; the centre snaps towards the
    # pixel grid (documented in camchar.colour.blobs). Bounded, not within 0.2 px.
    errs = []
    for seed in (11, 12):
        name, scene = experiment2_scenes(seed)[4]
        img, truth = render_led_scene(scene, "eyecam", seed=seed)
        errs += _errors(img, truth, find_leds(img))
    assert max(errs) < 0.3, errs


def test_unsaturated_led_on_dark_background():
    cam = camera_preset("consumer")
    rng = np.random.default_rng(5)
    for _ in range(5):
        x, y = rng.uniform(-0.2, 0.2, 2)
        scene = LEDScene(leds=[LED(x, y, 1.5, radiance=0.5)], lighting="dark")
        img, truth = render_led_scene(scene, cam, seed=int(rng.integers(1000)), exposure=3.0)
        assert img.max() < 240     # not clipped
        assert max(_errors(img, truth, find_leds(img))) < 0.2


def test_no_led_in_a_plain_wall():
    img, truth = render_led_scene(LEDScene(), "eyecam", seed=3)
    assert truth["leds"] == [] and find_leds(img) == []


def test_detector_applies_threshold_and_size(tmp_path):
    img = np.full((40, 40, 3), 30, np.uint8)
    img[10:14, 10:14] = (250, 60, 60)     # red LED
    img[25:29, 25:29] = (250, 250, 250)   # white thing
    img[5, 30] = (255, 40, 40)            # single red pixel: too small
    red = Detector("colour_difference", 0.3, min_area_px=4)
    blobs = detect_leds(img, red)
    assert [(round(b.col, 2), round(b.row, 2)) for b in blobs] == [(11.5, 11.5)]
    bright = Detector("brightness", 0.4, min_area_px=2)
    assert len(detect_leds(img, bright)) == 2
    p = save_detector(tmp_path / "d.json", red)
    assert load_detector(p) == red


def test_bad_detector_files(tmp_path):
    p = tmp_path / "d.json"
    p.write_text(json.dumps({"schema": "other"}))
    with pytest.raises(InputError, match="not a camchar detector"):
        load_detector(p)
    p.write_text(json.dumps({"schema": "camchar.colour-detector/1", "feature": "hue", "threshold": 1}))
    with pytest.raises(InputError, match="unknown feature"):
        load_detector(p)
    p.write_text("{")
    with pytest.raises(InputError, match="JSON"):
        load_detector(p)
