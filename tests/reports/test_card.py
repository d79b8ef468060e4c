"""Page 1, the camera card: every number on it against calibration.json (and, for the derived
numbers, against an independent computation from the file's model parameters)."""

from __future__ import annotations

import json
import re
import shutil
import subprocess

import numpy as np
import pytest
from pypdf import PdfReader
from typer.testing import CliRunner

from camchar.calib import model_from_dict
from camchar.cli import app
from camchar.reports.format import fmt, fmt_deg, fmt_px, fmt_range

runner = CliRunner()


def page_text(path, page: int = 0) -> str:
    return re.sub(r"\s+", " ", PdfReader(str(path)).pages[page].extract_text() or "")


def _brown_corner_distortion(d: dict, corner) -> tuple[float, float]:
    """Radial distortion percentage at a corner of a Brown (k1, k2) camera without tangential terms,
    by solving r_d = r_u (1 + k1 r_u^2 + k2 r_u^4) for the undistorted radius (Brown 1966)."""
    p = d["params"]
    x, y = (corner[0] - p["cx"]) / p["fx"], (corner[1] - p["cy"]) / p["fy"]
    r_d = np.hypot(x, y)
    roots = np.roots([p["k2"], 0, p["k1"], 0, 1, -r_d])
    r_u = min(r.real for r in roots if abs(r.imag) < 1e-9 and r.real > 0)
    return p["fx"] * (r_d - r_u), 100 * (r_d - r_u) / r_u


def test_page_one_numbers_are_calibration_json_numbers(results_dir, colour_only, visibility_only, tmp_path):
    shutil.copytree(colour_only / "colour", results_dir / "colour")
    shutil.copytree(visibility_only / "visibility", results_dir / "visibility")
    out = tmp_path / "r.pdf"
    r = runner.invoke(app, ["report", str(results_dir), "-o", str(out), "--pixel-pitch-um", "3.0"])
    assert r.exit_code == 0, r.output
    text = page_text(out)
    cal = json.loads((results_dir / "calibration" / "calibration.json").read_text())
    rec = cal["recommended"]["model"]
    m = cal["models"][rec]
    w, h = cal["image_size"]
    assert f"{w} x {h} px" in text
    fov = m["fov_deg"]
    assert f"{fmt_deg(fov['horizontal'])} x {fmt_deg(fov['vertical'])}, {fmt_deg(fov['diagonal'])} deg" in text
    p = m["model"]["params"]  # fixture: PinholeBrown, so the axis focal length is fx, fy
    assert f"{p['fx']:.1f} x {p['fy']:.1f} px = {p['fx'] * 3e-3:.3f} x {p['fy'] * 3e-3:.3f} mm" in text
    # angle per pixel at the centre: the angle between neighbouring pixels' rays (independent: from the model)
    cam = model_from_dict(m["model"])
    c = np.array([(w - 1) / 2, (h - 1) / 2])
    rays = cam.unproject(np.array([c, c + [1, 0], c + [0, 1]]))
    rays /= np.linalg.norm(rays, axis=1, keepdims=True)
    ih, iv = np.arccos(rays[0] @ rays[1]) * 1e3, np.arccos(rays[0] @ rays[2]) * 1e3
    assert f"{ih:.3f} x {iv:.3f} mrad" in text
    dist = np.array([_brown_corner_distortion(m["model"], q) for q in [(0, 0), (w - 1, 0), (0, h - 1), (w - 1, h - 1)]])
    assert f"{dist[:, 0].mean():.1f} px ({dist[:, 1].mean():.1f} %)" in text, text  # negative: barrel
    assert f"{rec} (pinhole-brown)" in text and f"{fmt_px(m['cv_rms_px'])} px per point" in text
    assert cal["recommended"]["reason"] in text
    for name, other in cal["models"].items():  # models tried, with their CV RMS
        assert f"{name} {fmt_px(other['cv_rms_px'])}" in text
    unc = m["extra"]["uncertainty"]
    g, sd = np.array(unc["grid_px"]), np.array(unc["stdev_px"])
    at = lambda q: sd[np.argmin(np.linalg.norm(g - q, axis=1))]  # noqa: E731
    corners = np.mean([at(q) for q in [(0, 0), (w - 1, 0), (0, h - 1), (w - 1, h - 1)]])
    assert f"centre {fmt_px(at(c))} px, corners {fmt_px(corners)} px" in text
    # LED verdict (visibility.json's rank-1 LED) and the colour detectors (colour.json)
    vis = json.loads((results_dir / "visibility" / "visibility.json").read_text())
    best = next(r for r in vis["table"] if r["rank"] == 1)
    assert best["led"] in text and f"{fmt_range(best['max_range_m'])} m" in text
    assert f"{fmt(best['required_electrical_W'], '{:.3g}')} W" in text
    col = json.loads((results_dir / "colour" / "colour.json").read_text())
    for cam_name, s in col["separability"].items():
        d = s["recommended"]
        assert f"{d['feature']} {d['direction']} {fmt(d['detector_threshold'], '{:.3g}')}" in text


def test_page_one_without_pixel_pitch_or_uncertainty_says_so(results_dir, tmp_path):
    p = results_dir / "calibration" / "calibration.json"
    d = json.loads(p.read_text())
    d["models"]["heikkila"]["extra"].pop("uncertainty")
    p.write_text(json.dumps(d))
    out = tmp_path / "r.pdf"
    assert runner.invoke(app, ["report", str(results_dir), "-o", str(out)]).exit_code == 0
    text = page_text(out)
    assert " mm" not in text.split("angle per pixel")[0]
    assert re.search(r"projection uncertainty\s*—", text), text


# --- real cameras -------------------------------------------------------------------------------
REAL = {  # set name: chessboard inner corners and square size (each set's meta.json)
    "bouguet-calib-example": (13, 12, 0.030),
    "gopro-hero3-fisheye": (15, 9, 0.026),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(REAL))
def test_report_of_a_real_camera(name, real_data, tmp_path):
    folder = real_data(name)
    cols, rows, spacing = REAL[name]
    res = tmp_path / "results"
    r = runner.invoke(app, ["calibrate", str(folder), "--pattern", "chessboard", "--cols", str(cols), "--rows",
                            str(rows), "--spacing", str(spacing), "--out", str(res / "calibration")])
    assert r.exit_code in (0, 1), r.output
    out = tmp_path / f"{name}.pdf"
    r = runner.invoke(app, ["report", str(res), "-o", str(out)])
    assert r.exit_code == 0, r.output
    text = page_text(out)
    cal = json.loads((res / "calibration" / "calibration.json").read_text())
    rec = cal["recommended"]["model"]
    m = cal["models"][rec]
    w, h = cal["image_size"]
    assert f"{w} x {h} px" in text and f"{rec} ({m['model']['model']})" in text
    assert f"{fmt_px(m['cv_rms_px'])} px per point" in text
    fov = m["fov_deg"]
    assert f"{fmt_deg(fov['vertical'])}, {fmt_deg(fov['diagonal'])} deg" in text
    assert m["files"]["imagecal"] in text
    for a in m["imagecal_approximation"] or []:
        if a["file"] == m["files"]["imagecal"]:
            assert f"order {a['order']}: max {fmt_px(a['max_px'])} px" in text
    for other, mm in cal["models"].items():
        assert f"{other} {fmt_px(mm['cv_rms_px'])}" in text
    exe = shutil.which("pdftoppm")
    if exe is None:
        pytest.skip("pdftoppm not installed (Debian package poppler-utils): page 1 not rendered")
    subprocess.run([exe, "-r", "50", "-png", "-f", "1", "-l", "1", str(out), str(tmp_path / "p1")],
                   check=True, timeout=60)
    import cv2

    im = cv2.imread(str(next(tmp_path.glob("p1*.png"))), cv2.IMREAD_GRAYSCALE)
    assert im.shape[0] > im.shape[1] and (im < 128).mean() > 0.01
