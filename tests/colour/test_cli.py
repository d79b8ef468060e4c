"""`camchar colour` through typer's CliRunner."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from camchar.cli import app

runner = CliRunner()


def test_from_table_study():
    r = runner.invoke(app, ["colour", "--from-table", "study"])
    assert r.exit_code == 0, r.output
    assert r.output.count("agrees within rounding") == 3
    assert "median-not-integer" in r.output and "repeats-row" in r.output


def test_from_table_json_and_file(tmp_path):
    p = tmp_path / "t.csv"
    p.write_text("camera,image,distance_m,lighting,led,channel,mean,sigma,median\n"
                 "c,1,1.0,room,top,R,200,2,200\nc,1,1.0,room,bottom,R,210,4,210\n"
                 "c,all,,,summary,R,206,3,205\n")
    r = runner.invoke(app, ["colour", "--from-table", str(p), "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert [f["stat"] for f in d["flags"]] == ["mean"]
    assert any(x["led"] == "summary" and x["mean"] == 205 for x in d["recomputed"])


def test_from_table_errors(tmp_path):
    r = runner.invoke(app, ["colour", "--from-table", str(tmp_path / "none.csv")])
    assert r.exit_code == 2 and "none.csv" in r.output
    p = tmp_path / "bad.csv"
    p.write_text("camera,image,distance_m,lighting,led,channel,mean,sigma,median\nc,1,1,room,top,Q,1,1,1\n")
    r = runner.invoke(app, ["colour", "--from-table", str(p)])
    assert r.exit_code == 2 and "bad.csv:2:" in r.output


def test_help():
    r = runner.invoke(app, ["colour", "--help"])
    assert r.exit_code == 0 and "analyse" in r.output and "--from-table" in r.output
    for sub in ("analyse", "detect", "synth", "find"):
        assert runner.invoke(app, ["colour", sub, "--help"]).exit_code == 0


def test_synth_analyse_detect(tmp_path):
    r = runner.invoke(app, ["colour", "synth", "--camera", "consumer", "--out", str(tmp_path / "s"), "--seed", "3"])
    assert r.exit_code == 0, r.output
    r = runner.invoke(app, ["colour", "synth", "--camera", "consumer", "--out", str(tmp_path / "s")])
    assert r.exit_code == 2 and "--force" in r.output
    r = runner.invoke(app, ["colour", "analyse", str(tmp_path / "s"), "--out", str(tmp_path / "o"), "--no-plots"])
    assert r.exit_code == 0, r.output
    assert "find the LED by" in r.output
    doc = json.loads((tmp_path / "o" / "colour.json").read_text())
    assert doc["schema"] == "camchar.colour/1"
    det = tmp_path / "o" / "detector-consumer.json"
    r = runner.invoke(app, ["colour", "detect", str(tmp_path / "s" / "consumer-0001.png"),
                            str(tmp_path / "s" / "nothing.png"), "--detector", str(det), "--json"])
    assert r.exit_code == 1    # one image rejected, the other done
    d = json.loads(r.output)
    assert len(d["images"]) == 1 and len(d["images"][0]["leds"]) >= 2 and d["rejected"]
    r = runner.invoke(app, ["colour", "find", str(tmp_path / "s" / "consumer-0000.png"),
                            "--manifest-out", str(tmp_path / "m.csv"), "--camera", "consumer"])
    assert r.exit_code == 0 and (tmp_path / "m.csv").read_text().count("consumer") >= 2
