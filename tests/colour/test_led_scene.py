"""The synthetic LED scene: truth, the Eyecam's white LED, the consumer camera's red LED."""

from __future__ import annotations

import pytest

from camchar.colour.stats import region_statistics
from camchar.errors import InputError
from camchar.synth.led_scene import LED, LEDScene, Sample, camera_preset, render_led_scene


def _core(img, t):
    c, r = int(round(t["col"])), int(round(t["row"]))
    return region_statistics(img, (c - 1, r - 1, 3, 3))


def test_truth_projection_and_jitter():
    cam = camera_preset("consumer")
    img, t = render_led_scene(LEDScene(leds=[LED(0.01, -0.02, 0.5)]), cam, seed=0)
    w, h = cam.image_size
    led = t["leds"][0]
    assert led["col"] == pytest.approx((w - 1) / 2 + cam.focal_px * 0.01 / 0.5)
    assert led["row"] == pytest.approx((h - 1) / 2 - cam.focal_px * 0.02 / 0.5)
    assert led["radius_px"] == pytest.approx(cam.focal_px * 0.0025 / 0.5)


def test_eyecam_records_red_led_as_white_and_consumer_as_red():
    scene = LEDScene(leds=[LED(0.0, 0.0, 1.15)], lighting="room")
    eye, te = render_led_scene(scene, "eyecam", seed=1)
    s = _core(eye, te["leds"][0])
    means = [s[c].mean for c in "RGB"]
    assert max(means) - min(means) < 15 and min(means) > 220          # near-white, near its white level
    con, tc = render_led_scene(scene, "consumer", seed=1)
    s = _core(con, tc["leds"][0])
    assert s["R"].mean > 240 and s["R"].mean - s["G"].mean > 60 and s["R"].mean - s["B"].mean > 60


def test_dark_raises_exposure_and_red_folder_is_red():
    room = render_led_scene(LEDScene(leds=[LED(0, 0, 1.0)], lighting="room"), "eyecam", seed=2)[1]
    dark = render_led_scene(LEDScene(leds=[LED(0, 0, 1.0)], lighting="dark"), "eyecam", seed=2)[1]
    assert dark["exposure"] > 10 * room["exposure"]
    img, t = render_led_scene(LEDScene(samples=[Sample(0, 0, 1.0, 0.2, 0.2)]), "consumer", seed=3)
    x, y, w, h = t["samples"][0]["rect"]
    s = region_statistics(img, (x + w // 4, y + h // 4, w // 2, h // 2))
    assert s["R"].mean > s["G"].mean + 40 and s["R"].mean > s["B"].mean + 40


def test_bad_inputs():
    with pytest.raises(InputError, match="unknown camera preset"):
        camera_preset("nokia")
    with pytest.raises(InputError, match="outside"):
        render_led_scene(LEDScene(leds=[LED(5.0, 0, 1.0)]), "eyecam")
    with pytest.raises(InputError, match="lighting"):
        render_led_scene(LEDScene(lighting="dusk"), "eyecam")
