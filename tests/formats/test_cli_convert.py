"""``camchar convert`` through the CLI runner."""

import json

import cv2
import numpy as np
from typer.testing import CliRunner

from camchar.calib import PinholeBrown
from camchar.calib.formats import read_model, write_model
from camchar.cli import app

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
    assert r.exit_code == 0 and cv2.FileStorage(str(out), cv2.FILE_STORAGE_READ).getNode("camera_matrix").mat().shape == (3, 3)
    ic = tmp_path / "p.imagecal.txt"
    runner.invoke(app, ["convert", str(src), "--to", "imagecal", "-o", str(ic), "--order", "1"])
    r = runner.invoke(app, ["convert", str(ic), "--to", "opencv", "-o", str(tmp_path / "q.yaml")])
    assert r.exit_code == 2 and "cannot be written as opencv" in r.output
    bad = tmp_path / "bad.imagecal.txt"
    bad.write_text("# x\n 1 2\n 383.5 287.5\n 0.0 2e-3\n 2e-3\n")
    r = runner.invoke(app, ["convert", str(bad), "--to", "json", "-o", str(tmp_path / "z.json")])
    assert r.exit_code == 2 and f"{bad}:5:" in r.output
