"""``camchar calibrate`` without ``--models`` on a fisheye: the data choose the models, and the
summary says what was added and why (truth: synthetic Kannala-Brandt lens)."""

import json

import pytest
from synthcal import BOARD, wide_poses
from typer.testing import CliRunner

from camchar.calib import OpenCVFisheye
from camchar.calib.bundle import synthetic_data
from camchar.cli import app

FISH = OpenCVFisheye((1000, 750), fx=480.0, fy=480.0, cx=502.0, cy=371.0, k1=0.02, k2=-0.005)


def _csv(path, data):
    lines = ["# image_size: 1000 750", "view,point,x_m,y_m,z_m,col,row"]
    for v, p, o, q in zip(data.view, data.point, data.object_points, data.pixels):
        lines.append(f"v{v},{p},{o[0]},{o[1]},{o[2]},{q[0]},{q[1]}")
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.slow
def test_default_run_on_a_fisheye_adds_the_wide_models_and_says_why(tmp_path):
    data = synthetic_data(FISH, BOARD, wide_poses(16, seed=4, max_angle_deg=60), noise_px=0.15, seed=2)
    src = _csv(tmp_path / "pts.csv", data)
    out = tmp_path / "cal"
    r = CliRunner().invoke(app, ["calibrate", str(src), "--out", str(out), "--workers", "2"])
    assert r.exit_code == 0, r.output
    assert "wide lens (" in r.output and "added fisheye, poly5, poly7" in r.output
    d = json.loads((out / "calibration.json").read_text())
    sel = d["data"]["model_selection"]
    assert sel["wide"] and sel["screening_model"] == "fisheye"
    rec = d["recommended"]["model"]
    assert rec in d["models"] and rec not in ("heikkila", "poly1", "opencv5")
    # each model's imagecal approximation is in the file and in calibration.json
    ap = d["models"][rec]["imagecal_approximation"] or []
    assert rec.startswith("poly") or ap[0]["order"] in (3, 5, 7, 9)
    assert (out / f"{rec}.imagecal.txt").is_file()
    # --models still overrides: nothing is added, the screening is the same
    out2 = tmp_path / "cal2"
    r2 = CliRunner().invoke(app, ["calibrate", str(src), "--out", str(out2), "--models", "heikkila,poly3", "--no-cv"])
    assert r2.exit_code == 0, r2.output
    d2 = json.loads((out2 / "calibration.json").read_text())
    assert sorted(d2["models"]) == ["heikkila", "poly3"]
    assert d2["data"]["model_selection"]["added"] == [] and d2["data"]["n_outliers"] == d["data"]["n_outliers"]
