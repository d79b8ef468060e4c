"""``camchar convert`` through the CLI runner."""

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from typer.testing import CliRunner

from camchar.calib import PinholeBrown
from camchar.calib.formats import read_model, write_model
from camchar.cli import app

STUDY = Path(__file__).parents[2] / "src/camchar/pose/data/yellow_dot_first_order.imagecal.txt"

runner = CliRunner()
CAM = PinholeBrown((768, 576), fx=600.0, fy=600.0, cx=383.5, cy=287.5, k1=-0.1, k2=0.01)


def test_convert_chain(tmp_path):
    src = tmp_path / "cam.opencv.yaml"
    write_model(src, CAM, "opencv")
    mr = tmp_path / "cam.cameramodel"
    r = runner.invoke(app, ["convert", str(src), "--to", "mrcal", "-o", str(mr)])
    assert r.exit_code == 0, r.output
    ros = tmp_path / "cam.ros.yaml"
    assert runner.invoke(app, ["convert", str(mr), "--to", "ros", "-o", str(ros)]).exit_code == 0
    assert read_model(ros) == CAM
    ic = tmp_path / "cam.imagecal.txt"
    r = runner.invoke(app, ["convert", str(ros), "--to", "imagecal", "--order", "3", "-o", str(ic), "--json"])
    assert r.exit_code == 0, r.output
    e = json.loads(r.stdout)["approximation"][0]
    assert e["order"] == 3 and e["max_px"] < 5
    poly = read_model(ic)
    px = np.array([[383.5 + 100, 287.5 - 50]])
    ang = np.degrees(np.arccos(np.clip(np.sum(poly.unproject(px) * CAM.unproject(px)), -1, 1)))
    assert ang < 0.05


def test_convert_refuses_and_reports(tmp_path):
    src = tmp_path / "cam.json"
    write_model(src, CAM, "json")
    out = tmp_path / "o.yaml"
    out.write_text("x")
    r = runner.invoke(app, ["convert", str(src), "--to", "opencv", "-o", str(out)])
    assert r.exit_code == 2 and "--force" in r.output
    r = runner.invoke(app, ["convert", str(src), "--to", "opencv", "-o", str(out), "--force"])
    assert r.exit_code == 0
    assert cv2.FileStorage(str(out), cv2.FILE_STORAGE_READ).getNode("camera_matrix").mat().shape == (3, 3)
    ic = tmp_path / "p.imagecal.txt"
    runner.invoke(app, ["convert", str(src), "--to", "imagecal", "-o", str(ic), "--order", "1"])
    r = runner.invoke(app, ["convert", str(ic), "--to", "mrcal", "--lens", "fisheye", "-o", str(tmp_path / "q.cm")])
    assert r.exit_code == 2 and "mrcal cannot hold a opencv-fisheye model" in r.output
    r = runner.invoke(app, ["convert", str(ic), "--to", "json", "--lens", "brown", "-o", str(tmp_path / "q.json")])
    assert r.exit_code == 2 and "--lens applies to" in r.output
    bad = tmp_path / "bad.imagecal.txt"
    bad.write_text("# x\n 1 2\n 383.5 287.5\n 0.0 2e-3\n 2e-3\n")
    r = runner.invoke(app, ["convert", str(bad), "--to", "json", "-o", str(tmp_path / "z.json")])
    assert r.exit_code == 2 and f"{bad}:5:" in r.output


def test_imagecal_to_opencv_states_the_error(tmp_path):
    out = tmp_path / "study.opencv.yaml"
    r = runner.invoke(app, ["convert", str(STUDY), "--to", "opencv", "--lens", "brown", "--step", "16", "-o", str(out),
                            "--json"])
    assert r.exit_code == 0, r.output
    w = json.loads(r.stdout)
    e = w["approximation"][0]
    assert w["model"] == "poly" and e["target_model"] == "pinhole-brown" and e["source_model"] == "poly"
    cam = read_model(out)  # OpenCV reads the file, comments and all
    fs = cv2.FileStorage(str(out), cv2.FILE_STORAGE_READ)
    K = fs.getNode("camera_matrix").mat()
    fs.release()
    # by default the axis values are held: the study's angle per pixel, fx = 1 / 2.2e-3, fy = 1 / 2.3e-3
    assert K[0, 0] == pytest.approx(1 / 2.2e-3, rel=1e-6) and K[1, 1] == pytest.approx(1 / 2.3e-3, rel=1e-6)
    assert cam.to_dict()["params"] == pytest.approx(w["fitted"]["params"])
    head = out.read_text().splitlines()[:4]
    assert head[0].startswith("%YAML") and any(f"max {e['max_px']:.3g} px" in h for h in head)
    # the human summary says the same figures
    r = runner.invoke(app, ["convert", str(STUDY), "--to", "ros", "--lens", "brown", "--step", "16", "--hold-axis",
                            "-o", str(tmp_path / "study.ros.yaml")])
    assert r.exit_code == 0, r.output
    assert "pinhole-brown fitted to" in r.output and "RMS" in r.output and "held" in r.output
    ros = read_model(tmp_path / "study.ros.yaml")
    assert ros.param("fx") == pytest.approx(1 / 2.2e-3, rel=1e-6)
    assert (tmp_path / "study.ros.yaml").read_text().startswith("# camchar: pinhole-brown fitted")


def test_imagecal_to_mrcal_read_by_mrcal(tmp_path):
    mrcal = pytest.importorskip("mrcal")
    ic = tmp_path / "cam.imagecal.txt"
    assert runner.invoke(app, ["convert", str(tmp_path / "x"), "--to", "json", "-o", str(ic)]).exit_code == 2
    write_model(ic, CAM, "imagecal", order=5)
    out = tmp_path / "cam.cameramodel"
    r = runner.invoke(app, ["convert", str(ic), "--to", "mrcal", "--step", "16", "-o", str(out), "--json"])
    assert r.exit_code == 0, r.output
    e = json.loads(r.stdout)["approximation"][0]
    assert e["target_model"] in ("pinhole-brown", "opencv-rational") and e["max_px"] < 3
    assert "approximation error" in out.read_text().splitlines()[1]
    # mrcal's own projection of the file agrees with the model camchar fitted, and is near the original
    lens, intr = mrcal.cameramodel(str(out)).intrinsics()
    rays = CAM.unproject(CAM.pixel_grid(64))
    q = mrcal.project(np.ascontiguousarray(rays), lens, intr)
    assert np.abs(q - read_model(out).project(rays)).max() < 1e-6
    assert np.abs(q - CAM.pixel_grid(64)).max() < 3
