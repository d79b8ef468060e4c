"""``camchar atmosphere`` and ``camchar led`` through typer's CliRunner."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from camchar.cli import app

runner = CliRunner()


def run(*args):
    return runner.invoke(app, [str(a) for a in args])


def test_extinction_json():
    r = run("atmosphere", "extinction", "--wavelength-nm", 550, "--altitude-km", 5, "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["total_km"] == pytest.approx(1.22e-2)
    assert set(d["sources"]) >= {"rayleigh", "aerosol", "ozone", "total"}
    r = run("atmosphere", "extinction", "--wavelength-nm", 568, "--altitude-km", 5)
    assert r.exit_code == 0 and "rayleigh" in r.stdout and "total" in r.stdout


def test_extinction_out_of_table_is_one_line_error_or_extrapolated():
    r = run("atmosphere", "extinction", "--wavelength-nm", 5000, "--altitude-km", 5)
    assert r.exit_code == 2 and "outside the tables" in r.output and "Traceback" not in r.output
    r = run("atmosphere", "extinction", "--wavelength-nm", 5000, "--altitude-km", 5, "--extrapolate", "--json")
    assert r.exit_code == 0 and json.loads(r.stdout)["total_km"] > 0


def test_transmittance_json_and_bad_range():
    r = run("atmosphere", "transmittance", "--wavelength-nm", 660, "--range-m", 300, "--altitude-km", 1,
            "--slant-to-km", 1.2, "--visibility-km", 10, "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert 0.9 < d["transmittance"] < 1.0 and d["slant_to_km"] == 1.2
    r = run("atmosphere", "transmittance", "--wavelength-nm", 660, "--range-m", -3, "--altitude-km", 1)
    assert r.exit_code == 2 and "--range-m must be >= 0" in r.output


def test_table_shows_relabelling_and_slips():
    r = run("atmosphere", "table", "--json")
    assert r.exit_code == 0
    rows = json.loads(r.stdout)
    assert len(rows) == 9
    red0 = [x for x in rows if x["colour"] == "red" and x["altitude_km"] == 0][0]
    assert red0["elterman_wavelength_nm"] == 550 and red0["corrected"]["aerosol"] == 0.158
    assert red0["printed"]["aerosol"] == 1.58e-3
    g5 = [x for x in rows if x["colour"] == "green" and x["altitude_km"] == 5][0]
    assert g5["corrected"]["extinction"] == 2.16e-2 and g5["flags"]
    r = run("atmosphere", "table")
    assert r.exit_code == 0 and "rotated" in r.stdout


def test_led_choose_json_and_out(tmp_path):
    r = run("led", "choose", "--altitude-km", 5, "--range-m", 300, "--background", "day", "--camera",
            "machine-vision", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["table"][0]["rank"] == 1 and d["recommendation"].startswith("Use ")
    out = tmp_path / "vis"
    r = run("led", "choose", "--altitude-km", 5, "--range-m", 300, "--background", "overcast", "--out", out)
    assert r.exit_code == 0, r.output
    v = json.loads((out / "visibility.json").read_text())
    assert v["schema"] == "camchar.visibility/1"
    assert set(v["curves"]) >= {"snr_vs_range", "range_vs_altitude", "range_vs_background", "extinction_vs_altitude"}
    assert len(v["study_table"]) == 9
    for name in v["plots"].values():
        assert (out / name).stat().st_size > 1000
        assert (out / name.replace(".png", ".pdf")).exists()
    r = run("led", "choose", "--altitude-km", 5, "--range-m", 300, "--out", out)
    assert r.exit_code == 2 and "--force" in r.output


def test_led_choose_with_a_calibration_file(tmp_path):
    from camchar.calib import PinholeBrown

    cam = PinholeBrown((768, 576), fx=444.4, fy=444.4, cx=383.5, cy=287.5)  # 2.25 mrad per pixel
    p = tmp_path / "cam.json"
    p.write_text(json.dumps(cam.to_dict()))
    r = run("led", "choose", "--altitude-km", 0, "--range-m", 5, "--background", "indoor", "--camera-model", p,
            "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["ifov_rad"][0] == pytest.approx(1 / 444.4, rel=1e-4)
    assert "calibration" in d["ifov_source"]
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    r = run("led", "choose", "--altitude-km", 0, "--range-m", 5, "--camera-model", bad)
    assert r.exit_code == 2 and "bad.json" in r.output


def test_led_range_and_bad_inputs(tmp_path):
    r = run("led", "range", "--altitude-km", 0, "--background", "indoor", "--json")
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["rows"][0]["camera_max_range_m"] > 6.2
    r = run("led", "range", "--altitude-km", 0, "--background", "nope")
    assert r.exit_code == 2 and "unknown background" in r.output
    r = run("led", "range", "--altitude-km", 0, "--camera", "nope")
    assert r.exit_code == 2 and "unknown camera" in r.output
    f = tmp_path / "leds.yaml"
    f.write_text("leds:\n  a: [1, 2\n")
    r = run("led", "range", "--altitude-km", 0, "--leds-file", f, "--led", "a")
    assert r.exit_code == 2 and "leds.yaml" in r.output
    r = run("led", "choose", "--altitude-km", 0, "--range-m", -5)
    assert r.exit_code == 2 and "--range-m must be > 0" in r.output


def test_led_choose_says_whether_one_unit_is_enough():
    from camchar.cli.led import _verdict

    # overcast, 1 km, 50 m with the Eyecam: one L-53SRC-DW falls short (margin < 1, range < 50 m)
    r = run("led", "choose", "--altitude-km", 1, "--range-m", 50, "--background", "overcast", "--json")
    assert r.exit_code == 0, r.output
    rows = {row["led"]: row for row in json.loads(r.output)["table"]}
    kb = rows["L-53SRC-DW"]
    assert not kb["feasible"] and kb["achievable"] and 0.5 < kb["margin"] < 1 and kb["max_range_m"] < 50
    assert _verdict(kb) == "needs 2 units"
    assert rows["hp-red-630"]["feasible"] and _verdict(rows["hp-red-630"]) == "detected"
