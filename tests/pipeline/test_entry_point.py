"""The real entry point (``python -m camchar``, as the console script) in a process of its own:
exit codes 0 / 1 / 2, what goes to stdout and to stderr, a normal interpreter exit."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

def test_version_and_help(cli):
    r = cli.run("--version")
    assert r.returncode == 0 and r.stdout.startswith("camchar ") and r.stderr == ""
    r = cli.run("--help")
    assert r.returncode == 0 and "calibrate" in r.stdout and "detect" in r.stdout


def test_a_complete_run_exits_0_with_its_summary_on_stdout(tmp_path, inputs, cli):
    out = tmp_path / "cal"
    r = cli.run("calibrate", inputs["old"], "--out", out, "--models", "heikkila,poly3", "--no-cv")
    assert r.returncode == 0, r.stderr
    assert r.stderr == "" and "recommended:" in r.stdout and f"wrote {out / 'calibration.json'}" in r.stdout
    assert cli.whole_results(out) == (10, ("heikkila", "poly3"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cal"]  # no lock, no staging folder


def test_a_partial_run_exits_1_and_json_goes_to_stdout_alone(tmp_path, inputs, cli):
    out = tmp_path / "cal"
    r = cli.run("--quiet", "calibrate", inputs["partial"], "--out", out, "--models", "heikkila", "--no-cv", "--json")
    assert r.returncode == 1, r.stderr
    s = json.loads(r.stdout)
    assert s["data"]["rejected"] == [{"image": "blurry.png", "reason": "no board found"}] and r.stderr == ""
    assert s["files"]["heikkila"]["opencv"] == "heikkila.opencv.yaml"
    assert cli.whole_results(out) == (8, ("heikkila",))


@pytest.mark.parametrize("args, words", [
    (["calibrate", "{tmp}/nope.json", "--out", "{tmp}/cal"], ["nope.json"]),
    (["calibrate", "{old}", "--out", "{tmp}/cal", "--workers", "0"], ["--workers must be at least 1, got 0"]),
    (["calibrate", "{old}", "--out", "{tmp}/cal", "--models", "heikkila,nosuch"], ["nosuch"]),
    (["calibrate", "{old}", "--out", "{tmp}/cal", "--cols", "7", "--rows", "6", "--spacing", "0.026"], ["9x6", "7x6"]),
])
def test_errors_exit_2_with_one_line_on_stderr(tmp_path, inputs, args, words, cli):
    args = [a.format(tmp=tmp_path, old=inputs["old"]) for a in args]
    r = cli.run(*args)
    assert r.returncode == 2 and r.stdout == "", (r.returncode, r.stdout, r.stderr)
    assert len(r.stderr.splitlines()) == 1 and r.stderr.startswith("error: "), r.stderr
    for w in words:
        assert w in r.stderr
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_usage_errors_exit_2(cli):
    r = cli.run("calibrat")
    assert r.returncode == 2 and "No such command" in r.stderr and r.stdout == ""
    r = cli.run("calibrate")
    assert r.returncode == 2 and "Missing argument" in r.stderr


def test_the_console_script_is_the_same_entry_point(tmp_path, inputs, cli):
    exe = Path(sys.executable).with_name("camchar")
    if not exe.exists():
        pytest.skip(f"no console script beside {sys.executable}")
    import subprocess

    r = subprocess.run([str(exe), "--quiet", "calibrate", str(inputs["old"]), "--out", str(tmp_path / "c"), "--models",
                        "heikkila", "--no-cv"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout == "" and r.stderr == "", r.stderr
    assert cli.whole_results(tmp_path / "c") == (10, ("heikkila",))
