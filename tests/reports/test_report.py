"""The PDF report: sections, tables and numbers equal to the result files; partial folders; CLI."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from pypdf import PdfReader
from typer.testing import CliRunner

from camchar.cli import app
from camchar.reports import build_report, load_results
from camchar.reports.format import fmt_num, fmt_px, fmt_std

runner = CliRunner()


def pdf_text(path: Path) -> str:
    return " ".join(re.sub(r"\s+", " ", p.extract_text() or "") for p in PdfReader(str(path)).pages)


def test_report_has_sections_tables_and_the_files_numbers(results_dir, tmp_path):
    out = build_report(results_dir, tmp_path / "r.pdf")
    assert out.complete, [s.line() for s in out.skipped]
    text = pdf_text(out.path)
    for heading in ("1 Summary", "2 Data", "3 Geometry", "4 Model comparison",
                    "Appendix A: Mfitvid image-calibration files"):
        assert heading in text
    cal = json.loads((results_dir / "calibration" / "calibration.json").read_text())
    heik = cal["models"]["heikkila"]
    # the one-sentence accuracy, from the file
    assert f"RMS reprojection error {fmt_px(heik['rms_per_point_px'])} px per point" in text
    assert f"cross-validation RMS {fmt_px(heik['cv_rms_px'])} px" in text
    # parameter table: every value and standard deviation as stored
    for name, v, s in zip(heik["param_names"], heik["params"], heik["param_std"]):
        std = "fixed" if s is None else fmt_std(s)
        assert re.search(rf"{re.escape(name)} {re.escape(fmt_num(v))} {re.escape(std)}", text), name
    # comparison table rows hold the comparison entries of the file
    for row in cal["comparison"]:
        assert fmt_px(row["rms_per_point_px"]) in text
    assert "4.321" in text  # poly1's RMS, stored (not recomputed from its residuals, which say 0.26)
    assert "17.250 (poly1)" in text and "163.93" in text  # max diff and fx columns of 'comparison'
    assert "Reason: lowest cross-validation error" in text
    # data: views found / used / rejected
    assert "Views: 6 found, 5 used" in text and "no chessboard found" in text
    # warnings from the file, and the poly model's own warning
    assert "image corners not covered" in text and "first order cannot follow" in text
    # the imagecal files: the recommended model's printed verbatim, the others listed by name
    # (the recommended heikkila has none here, so poly1's is listed)
    assert "poly1.imagecal.txt" in text and "The other models' files" in text
    imagecal = (results_dir / "calibration" / "poly1.imagecal.txt").read_text()
    assert not all(re.sub(r"\s+", " ", line).strip() in text for line in imagecal.splitlines() if line.strip())
    # sections without data name the command that fills them
    assert "camchar colour" in text and "camchar led choose" in text


def test_outliers_and_correlations_are_shown(results_dir, tmp_path):
    text = pdf_text(build_report(results_dir, tmp_path / "r.pdf").path)
    assert "Outliers rejected: 1" in text and "view03" in text and "beyond 5 sigma" in text
    assert "fx-fy +0.970" in text


def test_corrupt_calibration_gives_report_with_skipped_list(results_dir, colour_only, tmp_path):
    (results_dir / "calibration" / "calibration.json").write_text('{"schema": "camchar.calibration/1", ')
    shutil.copytree(colour_only / "colour", results_dir / "colour")
    c = json.loads((results_dir / "colour" / "colour.json").read_text())
    r = runner.invoke(app, ["report", str(results_dir), "-o", str(tmp_path / "r.pdf")])
    assert r.exit_code == 1, r.output
    text = pdf_text(tmp_path / "r.pdf")
    assert "Skipped" in text and "not valid JSON" in text and "calibration.json" in text
    assert "5 Colour response" in text and c["separability"]["consumer"]["recommended"]["verdict"] in text
    assert "3 Geometry" not in text


def test_uncertainty_map_and_difference_numbers_from_the_file(results_dir, tmp_path):
    text = pdf_text(build_report(results_dir, tmp_path / "r.pdf").path)
    cal = json.loads((results_dir / "calibration" / "calibration.json").read_text())
    unc = cal["models"]["heikkila"]["extra"]["uncertainty"]
    assert f"median {fmt_px(unc['median_px'])}, max {fmt_px(unc['max_px'])}" in text
    # poly1's difference map is titled with model_diff's number, not a recomputed one
    assert "vs heikkila: max 17.250 px" in text
    # only heikkila stores an uncertainty map: poly1 says where it would come from
    assert "not stored for this model" in text


def test_wrong_schema_and_unreadable_detections_are_skipped(results_dir, tmp_path):
    p = results_dir / "calibration" / "calibration.json"
    d = json.loads(p.read_text())
    (results_dir / "calibration" / "detections.json").write_text("[]")
    p.write_text(json.dumps(d))
    (results_dir / "visibility").mkdir()
    (results_dir / "visibility" / "visibility.json").write_text(json.dumps({"schema": "something/9"}))
    out = build_report(results_dir, tmp_path / "r.pdf")
    parts = {s.part: s.reason for s in out.skipped}
    assert "calibration detections" in parts and "schema" in parts["visibility"]
    text = pdf_text(out.path)
    assert "3 Geometry" in text  # the calibration itself was still reported
    assert "No detections.json" in text or "contact sheet" not in text.lower()


def test_cli_complete_exit_0_and_no_overwrite_without_force(results_dir, tmp_path):
    out = tmp_path / "r.pdf"
    r = runner.invoke(app, ["report", str(results_dir), "-o", str(out), "--json"])
    assert r.exit_code == 0, r.output
    info = json.loads(r.stdout)
    assert info["pages"] == len(PdfReader(str(out)).pages) and info["skipped"] == []
    before = out.stat().st_mtime_ns
    r = runner.invoke(app, ["report", str(results_dir), "-o", str(out)])
    assert r.exit_code == 2 and "--force" in r.output
    assert out.stat().st_mtime_ns == before
    r = runner.invoke(app, ["report", str(results_dir), "-o", str(out), "--force", "--title", "Yellow dot"])
    assert r.exit_code == 0 and "Yellow dot" in pdf_text(out)


def test_cli_empty_or_missing_folder_is_an_error(tmp_path):
    r = runner.invoke(app, ["report", str(tmp_path), "-o", str(tmp_path / "r.pdf")])
    assert r.exit_code == 2 and "no camchar result files" in r.output
    assert not (tmp_path / "r.pdf").exists()
    r = runner.invoke(app, ["report", str(tmp_path / "nope"), "-o", str(tmp_path / "r.pdf")])
    assert r.exit_code == 2 and "not found" in r.output


def test_files_directly_in_results_folder_are_found(results_dir, tmp_path):
    flat = tmp_path / "flat"
    shutil.copytree(results_dir / "calibration", flat)
    res = load_results(flat)
    assert [c.name for c in res.calibrations] == ["calibration"] and res.calibrations[0].detections is not None


def test_result_folders_with_any_names_are_found(results_dir, colour_only, tmp_path):
    # users pick their own --out names: `calibrate --out cal`, `colour analyse --out leds-2026`
    root = tmp_path / "mine"
    shutil.copytree(results_dir / "calibration", root / "cal")
    shutil.copytree(results_dir / "calibration", root / "calibration-dots")
    shutil.copytree(colour_only / "colour", root / "leds-2026")
    res = load_results(root)
    assert sorted(c.name for c in res.calibrations) == ["cal", "calibration-dots"]
    assert res.colour is not None and res.colour_path.parent.name == "leds-2026"
    assert res.visibility is None and not res.skipped


def test_skipped_json_from_a_pipeline_is_listed(results_dir, tmp_path):
    (results_dir / "skipped.json").write_text(json.dumps({"schema": "camchar.skipped/1", "skipped": [
        {"part": "visibility", "reason": "camchar.atmosphere has no led choose yet"}]}))
    out = build_report(results_dir, tmp_path / "r.pdf")
    assert not out.complete
    assert "has no led choose yet" in pdf_text(out.path)


def test_pages_render_to_png(results_dir, tmp_path):
    exe = shutil.which("pdftoppm")
    if exe is None:
        pytest.skip("pdftoppm not installed (Debian package poppler-utils): PDF rendering not checked")
    out = build_report(results_dir, tmp_path / "r.pdf")
    subprocess.run([exe, "-r", "40", "-png", "-f", "1", "-l", "3", str(out.path), str(tmp_path / "pg")],
                   check=True, timeout=60)
    pngs = sorted(tmp_path.glob("pg-*.png"))
    assert len(pngs) == 3
    import cv2

    for p in pngs:
        im = cv2.imread(str(p), cv2.IMREAD_GRAYSCALE)
        assert im.shape[0] > im.shape[1]  # A4 portrait
        assert (im < 128).mean() > 0.005  # something is drawn on every page


@pytest.mark.slow
def test_demo_runs_every_step_and_reports_every_section(tmp_path):
    out = tmp_path / "demo"
    r = runner.invoke(app, ["demo", "--out", str(out), "--quick"])
    assert r.exit_code == 0, r.output
    assert (out / "report.pdf").is_file() and f"report: {out / 'report.pdf'}" in r.output
    assert json.loads((out / "skipped.json").read_text())["skipped"] == []
    text = pdf_text(out / "report.pdf")
    for h in ("1 Summary", "2 Data", "3 Geometry", "4 Model comparison", "5 Colour response", "6 LED visibility",
              "Appendix A: Mfitvid image-calibration files"):
        assert h in text, h
    assert "Nothing was skipped" in text and "Sections without data" not in text and "failed:" not in text
    for sub, pattern in (("calibration", "chessboard"), ("calibration-dots", "acircles")):
        cal = json.loads((out / sub / "calibration.json").read_text())
        assert cal["board"]["pattern"] == pattern
        det = load_results(out).calibrations[[c.name for c in load_results(out).calibrations].index(sub)].detections
        assert det is not None and len(det.usable) >= 6  # rendered images were detected
        assert (out / sub / det.views[0].image).is_file()  # image paths relative to the folder
        rec = cal["recommended"]["model"]
        assert fmt_px(cal["models"][rec]["rms_per_point_px"]) in text
        # rendered, detected, fitted: sub-pixel for the model recommended (the chessboard set's lens
        # is a 150-degree fisheye that Heikkilä's pinhole cannot hold: the data add the wide models)
        assert cal["models"][rec]["rms_per_point_px"] < 0.2
        assert cal["data"]["model_selection"]["wide"] == (sub == "calibration")
    c = json.loads((out / "colour" / "colour.json").read_text())
    assert {r["camera"] for r in c["tables"]["summary"]} == {"eyecam", "consumer"}
    for cam, s in c["separability"].items():
        assert s["recommended"]["verdict"] in text
    v = json.loads((out / "visibility" / "visibility.json").read_text())
    assert v["recommendation"] in text
    # the angle per pixel is the demo calibration's, at the image centre
    from camchar.calib.formats import read_model

    cam = v["inputs"]["camera"]
    assert cam["ifov_source"].startswith("calibration ")
    from camchar.demo import VISIBILITY_CALIBRATION

    model = read_model(out / VISIBILITY_CALIBRATION / cam["ifov_source"].split(" ", 1)[1])
    c0 = (np.array(model.image_size) - 1) / 2
    rays = model.unproject(np.array([c0, c0 + [1.0, 0.0]]))
    assert np.isclose(np.arccos(rays[0] @ rays[1] / np.linalg.norm(rays[0]) / np.linalg.norm(rays[1])),
                      cam["ifov_rad"][0], rtol=1e-6)
    r = runner.invoke(app, ["demo", "--out", str(out), "--quick"])
    assert r.exit_code == 2 and "--force" in r.output


def test_cli_refuses_when_the_only_input_is_corrupt(results_dir, tmp_path):
    p = results_dir / "calibration" / "calibration.json"
    p.write_text('{"schema": "camchar.calibration/1", "image_size": [320, 240]')
    out = tmp_path / "r.pdf"
    r = runner.invoke(app, ["report", str(results_dir), "-o", str(out)])
    assert r.exit_code == 2, r.output
    assert "calibration.json" in r.output and "not valid JSON" in r.output
    assert not out.exists() and not list(tmp_path.glob(".r.pdf.*"))
