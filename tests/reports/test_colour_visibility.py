"""Report sections 5 (colour) and 6 (visibility): headings, tables and numbers equal to the files.

colour.json and visibility.json are written by the real camchar writers (``camchar.colour.analyse``
on rendered Experiment-2 scenes, ``camchar.atmosphere.visibility.write_visibility``), so the
report is checked against the schema as it is produced, not as documented.
"""

from __future__ import annotations

import json
import re

import pytest
from typer.testing import CliRunner

from camchar.cli import app
from camchar.reports import build_report
from camchar.reports.colour import msm
from camchar.reports.format import fmt_range

runner = CliRunner()


def pdf_text(path) -> str:
    from pypdf import PdfReader

    return " ".join(re.sub(r"\s+", " ", p.extract_text() or "") for p in PdfReader(str(path)).pages)


def test_colour_only_folder_gives_section_5_with_the_files_numbers(colour_only, tmp_path):
    out = build_report(colour_only, tmp_path / "r.pdf")
    assert out.complete, [s.line() for s in out.skipped]
    text = pdf_text(out.path)
    c = json.loads((colour_only / "colour" / "colour.json").read_text())
    for h in ("5 Colour response", "5.1 Experiment-2 tables", "5.2 RGB against distance", "5.3 Chromaticity",
              "5.4 Separability and the LED detector", "5.5 Clipping"):
        assert h in text, h
    assert "3 Geometry" not in text and "6 LED visibility" not in text
    assert "camchar calibrate" in text and "camchar led choose" in text  # what would fill the rest
    # the camera summary rows: mean / sigma / median of each channel, as stored (one decimal)
    summ = c["tables"]["summary"]
    assert {r["camera"] for r in summ} == {"eyecam", "consumer"}
    for cam in ("eyecam", "consumer"):
        cells = [msm(next(r for r in summ if r["camera"] == cam and r["channel"] == ch))
                 for ch in ("R", "G", "B", "avg")]
        assert f"{cam} " + " ".join(cells) in text, cam
    # Av.LED rows of each image
    for r in c["tables"]["av_led"][:4]:
        assert msm(r) in text
    # the recommended LED detector sentence, per camera, verbatim
    for cam, s in c["separability"].items():
        assert s["recommended"]["verdict"] in text, cam
        for f in s["features"]:
            assert f"{f['feature']} {f['auc']:.4f}" in text
    # clipping diagnostics and the summary-page warning for the saturated camera
    eye = c["saturation"]["eyecam"]
    assert f"eyecam {100 * eye['all_clipped_fraction_mean']:.1f}" in text
    assert eye["verdict"] in text
    if eye["all_clipped_fraction_mean"] >= 0.5:
        assert "clipped LEDs on eyecam" in text
    cons = c["saturation"]["consumer"]
    assert cons["all_clipped_fraction_mean"] < 0.5 and "clipped LEDs on consumer" not in text
    # chromaticity from the file
    xy = c["chromaticity"]["consumer"]["xy_mean"]
    assert f"{xy[0]:.3f}, {xy[1]:.3f}" in text


def test_colour_study_facts_hold_in_the_rendered_data(colour_only):
    """The synthetic eyecam reproduces the study's finding: red LED recorded nearly white, consumer red."""
    c = json.loads((colour_only / "colour" / "colour.json").read_text())
    s = {(r["camera"], r["channel"]): r["mean"] for r in c["tables"]["summary"]}
    assert max(s["eyecam", ch] for ch in "RGB") - min(s["eyecam", ch] for ch in "RGB") < 15
    assert s["consumer", "R"] > s["consumer", "G"] + 60


def test_visibility_only_folder_gives_section_6_with_the_files_numbers(visibility_only, tmp_path):
    r = runner.invoke(app, ["report", str(visibility_only), "-o", str(tmp_path / "r.pdf"), "--json"])
    assert r.exit_code == 0, r.output
    text = pdf_text(tmp_path / "r.pdf")
    v = json.loads((visibility_only / "visibility" / "visibility.json").read_text())
    for h in ("6 LED visibility", "6.1 Detection range against altitude and background", "6.2 SNR and extinction",
              "6.3 The study's Elterman table, corrected"):
        assert h in text, h
    assert "5 Colour response" not in text and "2 Data" not in text
    assert v["recommendation"] in text
    ifov = v["inputs"]["camera"]["ifov_rad"]
    assert f"{ifov[0] * 1e3:.3f} x {ifov[1] * 1e3:.3f} mrad" in text
    # detection range vs altitude and vs background: each LED's row, as stored
    for curve, key in (("range_vs_altitude", "altitude_km"), ("range_vs_background", "luminance_cd_m2")):
        c = v["curves"][curve]
        assert len(c["max_range_m"]) >= 3
        for led, vals in c["max_range_m"].items():
            assert f"{led} " + " ".join(fmt_range(x) for x in vals) in text, (curve, led)
    # the ranking table: each LED's max range
    for row in v["table"]:
        assert re.search(rf"{re.escape(row['led'])} .*?{re.escape(fmt_range(row['max_range_m']))}", text), row["led"]
    assert v["table"][0]["led"] in v["recommendation"]


def test_missing_sections_name_their_commands_and_corrupt_colour_is_skipped(visibility_only, tmp_path):
    (visibility_only / "colour").mkdir()
    (visibility_only / "colour" / "colour.json").write_text('{"schema": "camchar.colour/1", "tables": ')
    out = build_report(visibility_only, tmp_path / "r.pdf")
    parts = {s.part: s.reason for s in out.skipped}
    assert "not valid JSON" in parts["colour"]
    text = pdf_text(out.path)
    assert "6 LED visibility" in text and "5 Colour response" not in text
    assert "camchar colour" in text and "not valid JSON" in text


@pytest.mark.slow
def test_full_results_folder_has_every_section(colour_only, visibility_only, results_dir, tmp_path):
    import shutil

    shutil.copytree(colour_only / "colour", results_dir / "colour")
    shutil.copytree(visibility_only / "visibility", results_dir / "visibility")
    out = build_report(results_dir, tmp_path / "r.pdf")
    assert out.complete, [s.line() for s in out.skipped]
    assert out.sections[:1] == ["1 Summary"]
    for h in ("2 Data", "3 Geometry", "4 Model comparison", "5 Colour response", "6 LED visibility"):
        assert h in out.sections
    text = pdf_text(out.path)
    colour = json.loads((results_dir / "colour" / "colour.json").read_text())
    assert "Colour, recommended LED detector: " + colour["separability"]["eyecam"]["recommended"]["verdict"] in text
