"""``camchar pose`` through the CLI runner: both input styles, outputs, bad input with file:line."""

import json
from importlib.resources import files

import pytest
from typer.testing import CliRunner

from camchar.cli import app

DATA = files("camchar.pose") / "data"
CAL = str(DATA / "yellow_dot_first_order.imagecal.txt")
runner = CliRunner()


def _run(*args):
    return runner.invoke(app, list(args))


def test_avi1_json():
    r = _run("pose", "--calibration", CAL, "--avi1", str(DATA / "avi1_17jul_0000.txt"), "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    (res,) = d["results"].values()
    assert set(res["params"]) == {"X", "Y", "Z", "yaw", "pitch", "roll"}
    assert len(res["covariance"]) == 6 and res["iterations"] > 0


def test_table_with_truth_and_outputs(tmp_path):
    out = tmp_path / "fits"
    args = ["pose", "-c", CAL, "--markers", str(DATA / "piper_cub_leds.csv"),
            "--pixels", str(DATA / "experiment3_pixels.csv"),
            "--truth", str(DATA / "experiment3_truth.csv"), "--out", str(out)]
    r = _run(*args)
    assert r.exit_code == 0, r.output
    assert "Y and yaw correlated" in r.stdout
    csv = (out / "poses.csv").read_text().splitlines()
    assert csv[0].startswith("image,X,sd_X") and "X_true" in csv[0] and "dX" in csv[0]
    assert len(csv) == 24
    assert (out / "17jul-0013.mfitvid.txt").read_text().startswith("# Curvature and covariance matrices")
    r2 = _run(*args)
    assert r2.exit_code == 2 and "--force" in r2.output
    assert _run(*args, "--force").exit_code == 0


def _avi1(tmp_path, body):
    p = tmp_path / "pos.txt"
    p.write_text("\n".join(["%"] * 9 + body) + "\n")
    return p


@pytest.mark.parametrize(
    "body, line, msg",
    [
        (["2", "A -0.67 0.0 -0.13 416 210", "B -0.12 0.76 -0.02 498 230"], 10, "at least 3 markers"),
        (["3", "A -0.67 0.0 -0.13 416 210", "B -0.12 0.76 -0.02 498 230", "C -0.67 0.0 0.07 900 236"], 13,
         "outside the 768 x 576"),
        (["3", "A -0.67 0.0 -0.13 416 210", "B -0.12 0.76 -0.02 498 2x0", "C -0.67 0.0 0.07 416 236"], 12,
         "not a number"),
    ],
)
def test_bad_avi1(tmp_path, body, line, msg):
    p = _avi1(tmp_path, body)
    r = _run("pose", "-c", CAL, "--avi1", str(p))
    assert r.exit_code == 2
    assert f"{p}:{line}:" in r.output and msg in r.output


def test_wrong_comment_count(tmp_path):
    p = tmp_path / "pos.txt"
    points = ["3", "A -0.67 0.0 -0.13 416 210", "B -0.12 0.76 -0.02 498 230", "C -0.67 0.0 0.07 416 236"]
    p.write_text("\n".join(["%"] * 7 + points))
    r = _run("pose", "-c", CAL, "--avi1", str(p))
    assert r.exit_code == 2 and f"{p}:8:" in r.output and "exactly 9" in r.output


def test_labels_not_in_geometry(tmp_path):
    px = tmp_path / "px.csv"
    px.write_text("image,label,col,row\nimg,A,416,210\nimg,B,498,230\nimg,E,416,236\n")
    r = _run("pose", "-c", CAL, "--markers", str(DATA / "piper_cub_leds.csv"), "--pixels", str(px))
    assert r.exit_code == 2 and f"{px}:4:" in r.output and "'E' is not in the geometry" in r.output
    p = _avi1(tmp_path, ["3", "A -0.67 0.0 -0.13 416 210", "B -0.12 0.76 -0.02 498 230", "Q -0.67 0.0 0.07 416 236"])
    r = _run("pose", "-c", CAL, "--markers", str(DATA / "piper_cub_leds.csv"), "--avi1", str(p))
    assert r.exit_code == 2 and f"{p}:13:" in r.output


def test_too_few_markers_in_pixel_table(tmp_path):
    px = tmp_path / "px.csv"
    px.write_text("# hand measured\nimage,label,col,row\nimg,A,416,210\nimg,B,498,230\n")
    r = _run("pose", "-c", CAL, "--markers", str(DATA / "piper_cub_leds.csv"), "--pixels", str(px))
    assert r.exit_code == 2 and f"{px}:3:" in r.output and "at least 3" in r.output
