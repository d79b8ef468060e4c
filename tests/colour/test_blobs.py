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
            img, truth = render_led_scene(scene, camera, seed=seed)
            errs += _errors(img, truth, find_leds(img))
    assert max(errs) < 0.2, errs
    assert np.mean(errs) < 0.1


def test_heavily_saturated_small_leds_within_0_2_px():
    # Eyecam at 2.3 m: a 0.4 px disc recorded as a ~4 px clipped blob, room light and dark
    errs = []
    for seed in (11, 12, 13):
        for name, scene in experiment2_scenes(seed)[4:6]:
            img, truth = render_led_scene(scene, "eyecam", seed=seed)
            errs += _errors(img, truth, find_leds(img))
    assert max(errs) < 0.2, errs


def test_rendered_light_is_centred_on_the_nominal_position():
    # The renderer blurs before pixel integration, so even a sub-pixel LED's light centroid is
    # at its nominal position (integrating first would snap it to the pixel centre).
    from camchar.synth.led_scene import _led_spot

    rng = np.random.default_rng(0)
    for _ in range(5):
        col, row = 20 + rng.uniform(-0.5, 0.5, 2)
        rs, cs, spot = _led_spot((41, 41), col, row, 0.4, 1.1)
        rr, cc = np.mgrid[rs, cs]
        assert spot.sum() == pytest.approx(np.pi * 0.4**2, rel=1e-3)
        assert abs((spot * cc).sum() / spot.sum() - col) < 0.01
        assert abs((spot * rr).sum() / spot.sum() - row) < 0.01


def test_clipped_spots_radial_profile_centre():
    # Independent image formation: a Gaussian spot integrated over pixels (8 x 8), then
    # overexposed 20x and clipped; the pixel centroid of the clipped top is pulled to the grid.
    from camchar.colour.radial import radial_profile_centre

    rng = np.random.default_rng(3)
    ss, errs, cerrs = 8, [], []
    for _ in range(8):
        r0, c0 = 10 + rng.uniform(-0.5, 0.5, 2)
        y, x = (np.mgrid[0:21 * ss, 0:21 * ss] + 0.5) / ss - 0.5
        hi = np.exp(-((y - r0) ** 2 + (x - c0) ** 2) / (2 * 1.1**2))
        img = np.minimum(1.0, 20 * hi.reshape(21, ss, 21, ss).mean(axis=(1, 3)))
        img = img + rng.normal(0, 0.005, img.shape)
        rr, cc = np.mgrid[0:21, 0:21]
        cerrs.append(np.hypot((img * rr).sum() / img.sum() - r0, (img * cc).sum() / img.sum() - c0))
        errs.append(np.hypot(*np.subtract(radial_profile_centre(img, (10.0, 10.0), 6.0), (r0, c0))))
    assert max(errs) < 0.05, errs
    assert max(errs) < max(cerrs)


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
