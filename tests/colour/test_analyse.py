"""The analysis pipeline on synthetic Experiment-2 sets: colour.json, tables, verdicts."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from camchar.colour.analyse import SCHEMA, analyse
from camchar.colour.tables import read_table
from camchar.errors import InputError, OutputExistsError

pytestmark = pytest.mark.slow  # the session fixture renders and analyses two sets (~8 s)



def load_truth(folder):
    return json.loads((folder / "truth.json").read_text())


def test_colour_json_schema_and_files(exp2_analysed):
    doc = exp2_analysed["eyecam"]
    assert doc["schema"] == SCHEMA
    for key in ("regions", "tables", "led_model", "chromaticity", "separability", "saturation", "plots", "rejected"):
        assert key in doc
    on_disk = json.loads(Path(doc["tables"]["files"][0]).with_name("colour.json").read_text())
    assert on_disk["schema"] == SCHEMA and len(on_disk["regions"]) == len(doc["regions"])
    assert all(Path(p).is_file() and Path(p).stat().st_size > 1000 for p in doc["plots"])
    assert {Path(p).suffix for p in doc["plots"]} == {".png", ".svg"}
    assert len(doc["plots"]) == 6
    # 6 images x 2 LEDs plus 2 folder samples
    assert sum(r["kind"] == "led" for r in doc["regions"]) == 12
    assert sum(r["kind"] == "sample" for r in doc["regions"]) == 2
    assert doc["rejected"] == []


def test_tables_are_consistent_and_read_back(exp2_analysed):
    doc = exp2_analysed["consumer"]
    t = doc["tables"]
    assert len(t["av_led"]) == 6 * 4 and len(t["summary"]) == 4           # R, G, B, avg
    rows = read_table(t["files"][0])
    summ = {r.channel: r for r in rows if r.led == "summary"}
    av = [r for r in rows if r.led == "Av.LED" and r.channel == "R"]
    assert summ["R"].mean == pytest.approx(np.mean([r.mean for r in av]))
    leds = {(r["image"], r["led"], r["channel"]): r for r in t["led_rows"]}
    reg = next(r for r in doc["regions"] if r["kind"] == "led")
    key = (Path(reg["image"]).stem, reg["label"], "G")
    assert leds[key]["median"] == reg["channels"]["G"]["median"]


def test_eyecam_verdicts(exp2_analysed):
    doc = exp2_analysed["eyecam"]
    rec = doc["separability"]["eyecam"]["recommended"]
    assert rec["feature"] == "brightness" and rec["auc"] > 0.99
    feats = {f["feature"]: f for f in doc["separability"]["eyecam"]["features"]}
    assert feats["red_chromaticity"]["auc"] < 0.8        # hue does not find the Eyecam's LED
    sat = doc["saturation"]["eyecam"]
    assert sat["all_clipped_fraction_mean"] > 0.5
    assert abs(sat["core_rg_mean"][0] - 1 / 3) < 0.03     # recorded white
    assert sat["rim_rg_mean"][0] > sat["core_rg_mean"][0] + 0.03   # the unclipped rim is redder
    assert doc["chromaticity"]["eyecam"]["purity"] < 0.05


def test_consumer_records_red(exp2_analysed):
    doc = exp2_analysed["consumer"]
    summ = {r["channel"]: r for r in doc["tables"]["summary"]}
    assert summ["R"]["mean"] > 240 and summ["R"]["mean"] - summ["G"]["mean"] > 80
    assert summ["B"]["mean"] > summ["G"]["mean"]            # as the study's Olympus (151 > 126)
    feats = {f["feature"]: f for f in doc["separability"]["consumer"]["features"]}
    assert feats["red_chromaticity"]["auc"] > 0.85
    ch = doc["chromaticity"]["consumer"]
    assert ch["purity"] > 0.2 and doc["led_model"]["dominant_nm_model"] == 648.0


def test_detector_from_analysis_finds_leds_at_truth(exp2_sets, exp2_analysed):
    from camchar.colour.blobs import detect_leds, load_detector
    from camchar.colour.images import read_image

    det = load_detector(exp2_analysed["eyecam"]["separability"]["eyecam"]["detector_file"])
    truth = load_truth(exp2_sets["eyecam"])
    for t in truth["images"][:4]:
        blobs = detect_leds(read_image(exp2_sets["eyecam"] / t["image"]), det)
        assert len(blobs) == 2
        for led in t["leds"]:
            assert min(np.hypot(b.col - led["col"], b.row - led["row"]) for b in blobs) < 0.2


def test_rejections_and_overwrite(exp2_sets, tmp_path):
    src = exp2_sets["eyecam"]
    text = (src / "manifest.csv").read_text().splitlines()
    lines = [ln for ln in text if not ln.startswith("#")]
    lines += ["missing.png,eyecam,1.0,room,top,1,1,3,3,led",
              f"{lines[1].split(',')[0]},eyecam,0.15,room,far,5000,1,3,3,led"]
    (tmp_path / "m.csv").write_text("\n".join(lines) + "\n")
    for p in src.glob("*.png"):
        (tmp_path / p.name).symlink_to(p)
    doc = analyse(tmp_path / "m.csv", tmp_path / "out", plots=False)
    reasons = {(r["image"], r.get("label")): r["reason"] for r in doc["rejected"]}
    assert "not found" in reasons[("missing.png", None)]
    assert "outside" in reasons[(lines[1].split(",")[0], "far")]
    with pytest.raises(OutputExistsError):
        analyse(tmp_path / "m.csv", tmp_path / "out", plots=False)


def test_auto_mode_writes_manifest_for_review(exp2_sets, tmp_path):
    doc = analyse(exp2_sets["consumer"], tmp_path / "o", auto=True, plots=False)
    assert doc["manifest_written"] and Path(doc["manifest_written"]).is_file()
    assert sum(r["kind"] == "led" for r in doc["regions"]) == 12
    assert {r["image"] for r in doc["rejected"]} == {"consumer-0006.png", "consumer-0007.png"}  # no LED there


def test_source_errors(tmp_path):
    with pytest.raises(InputError, match="neither"):
        analyse(tmp_path / "nope", None)
    (tmp_path / "empty").mkdir()
    with pytest.raises(InputError, match="no manifest and no images"):
        analyse(tmp_path / "empty", None)
