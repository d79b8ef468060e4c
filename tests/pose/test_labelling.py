"""Automatic LED finding and labelling on synthetic images with a known pose."""

import json
from importlib.resources import files

import cv2
import numpy as np
import pytest
from typer.testing import CliRunner

from camchar.cli import app
from camchar.pose import load_study_experiment3, synthetic_pixels
from camchar.pose.labelling import label_clockwise, observation_from_image

DATA = files("camchar.pose") / "data"
runner = CliRunner()
TRUTH = np.array([-5.0, -0.3, -0.4, 0.03, -0.06, 0.02])


def _led_image(px, size=(768, 576), ss=8, radius=2.5):
    w, h = size
    big = np.full((h * ss, w * ss, 3), 25, np.uint8)
    for c, r in px:
        cv2.circle(big, (int(round((c + 0.5) * ss - 0.5)), int(round((r + 0.5) * ss - 0.5))), int(radius * ss),
                   (250, 245, 240), -1, lineType=cv2.LINE_AA)
    return cv2.resize(big, size, interpolation=cv2.INTER_AREA)


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    s = load_study_experiment3()
    xyz = np.array([s.geometry.xyz[k] for k in "ABCD"])
    px = synthetic_pixels(s.model, xyz, TRUTH)
    d = tmp_path_factory.mktemp("stills")
    cv2.imwrite(str(d / "still0001.png"), _led_image(px))
    return s, px, d


def test_clockwise_convention_matches_the_study_labels():
    s = load_study_experiment3()
    for o in s.observations.values():
        if o.image == "17jul-0000":
            continue
        labels, _ = label_clockwise(o.pixels[::-1], ["A", "B", "C", "D"])
        assert labels == ["D", "C", "B", "A"], o.image


@pytest.mark.parametrize("method", ["Solve", "clockwise"])  # "clockwise": the CLI's spelling
def test_found_and_labelled(scene, method):
    s, px, d = scene
    obs, info = observation_from_image(d / "still0001.png", s.model, s.geometry, method=method)
    assert info["n_blobs"] == 4
    order = [obs.labels.index(k) for k in "ABCD"]
    np.testing.assert_allclose(obs.pixels[order], px, atol=0.1)


def test_cli_images(scene):
    s, px, d = scene
    r = runner.invoke(app, ["pose", "-c", str(DATA / "yellow_dot_first_order.imagecal.txt"), "--markers",
                            str(DATA / "piper_cub_leds.csv"), "--images", str(d), "--json"])
    assert r.exit_code == 0, r.output
    res = json.loads(r.stdout)["results"]["still0001"]
    got = np.array([res["params"][k] for k in ("X", "Y", "Z")])
    np.testing.assert_allclose(got, TRUTH[:3], atol=0.05)
