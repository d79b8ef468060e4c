"""Faults during a real ``camchar calibrate`` run (a subprocess): SIGINT, SIGTERM and SIGKILL, to the
whole process group or to the main process alone, during detection, during the fits, while the
model files are written and at the commit, of a first run and of a ``--force`` re-run; and two
runs at once. After each: ``--out`` holds the complete old results or the complete new ones
(every file checked against that run's ``calibration.json``), no worker is left running, an
interrupt is one line on stderr (exit 130 for SIGINT, 143 for SIGTERM), and the next run leaves no
staging folder or lock behind.

The moment of each signal is taken from what the run has put in its staging folder so far."""

from __future__ import annotations

import contextlib
import os
import shutil
import signal

import pytest

pytestmark = pytest.mark.slow

OLD_MODELS, NEW_MODELS = "heikkila,poly3,opencv5", "heikkila,opencv5"
OLD = (10, ("heikkila", "opencv5", "poly3"))  # views used, models: the old run's results
NEW = (9, ("heikkila", "opencv5"))


def _staging(out):
    return next(iter(out.parent.glob(f".{out.name}.staging-*")), None)


def _reached(out, stage):
    """Whether the run into ``out`` has reached ``stage`` (by its staging folder's contents)."""
    s = _staging(out)
    if s is None:
        return False
    names = {p.name for p in s.iterdir()}
    return {"detect": lambda: "detections.json" not in names,
            "fits": lambda: "detections.json" in names,
            "files": lambda: any(n.endswith((".yaml", ".txt", ".cameramodel")) for n in names),
            "commit": lambda: "calibration.json" in names}[stage]()


@pytest.fixture(scope="session")
def old_results(tmp_path_factory, inputs, cli):
    out = tmp_path_factory.mktemp("old") / "cal"
    r = cli.run("--quiet", "calibrate", inputs["old"], "--out", out, "--models", OLD_MODELS)
    assert r.returncode == 0, r.stderr
    assert cli.whole_results(out) == OLD
    return out


@pytest.fixture(scope="session")
def images(tmp_path_factory, cli):
    d = tmp_path_factory.mktemp("images")
    r = cli.run("--quiet", "synth", "calib", "--camera", "eyecam", "--views", "10", "--supersample", "1",
                "--seed", "3", "--out", d / "shots")
    assert r.returncode == 0, r.stderr
    return d / "shots"


#: (input, old results in place, stage, signal, to the whole group)
CASES = {
    "first run, SIGKILL group during the fits": ("new", False, "fits", signal.SIGKILL, True),
    "first run, SIGKILL main while files are written": ("new", False, "files", signal.SIGKILL, False),
    "first run, SIGINT group during the fits": ("new", False, "fits", signal.SIGINT, True),
    "first run, SIGINT main while files are written": ("new", False, "files", signal.SIGINT, False),
    "--force, SIGKILL group while files are written": ("new", True, "files", signal.SIGKILL, True),
    "--force, SIGKILL main at the commit": ("new", True, "commit", signal.SIGKILL, False),
    "--force, SIGINT group at the commit": ("new", True, "commit", signal.SIGINT, True),
    "--force, SIGINT main during the fits": ("new", True, "fits", signal.SIGINT, False),
    "--force from images, SIGKILL main during detection": ("images", True, "detect", signal.SIGKILL, False),
    "first run from images, SIGINT group during detection": ("images", False, "detect", signal.SIGINT, True),
    "first run, SIGTERM group during the fits": ("new", False, "fits", signal.SIGTERM, True),
    "first run, SIGTERM main while files are written": ("new", False, "files", signal.SIGTERM, False),
    "--force, SIGTERM main during the fits": ("new", True, "fits", signal.SIGTERM, False),
    "--force, SIGTERM group at the commit": ("new", True, "commit", signal.SIGTERM, True),
    "--force from images, SIGTERM main during detection": ("images", True, "detect", signal.SIGTERM, False),
    "first run from images, SIGTERM group during detection": ("images", False, "detect", signal.SIGTERM, True),
}
#: exit code of a run a signal interrupted (128 + the signal's number, as a shell reports it)
INTERRUPTED = {signal.SIGINT: 130, signal.SIGTERM: 143}


@pytest.mark.parametrize("case", list(CASES))
def test_a_fault_leaves_old_or_new_results_whole(case, tmp_path, inputs, old_results, images, cli):
    src, with_old, stage, sig, group = CASES[case]
    out = tmp_path / "cal"
    if with_old:
        shutil.copytree(old_results, out)
    board = ["--pattern", "chessboard", "--cols", "9", "--rows", "6", "--spacing", "0.026"]
    p = cli.start("calibrate", images if src == "images" else inputs[src], "--out", out, "--models", NEW_MODELS,
                  "--force", *board)
    try:
        cli.wait_for(lambda: _reached(out, stage) or p.poll() is not None)
        with contextlib.suppress(ProcessLookupError):  # (the run may have ended just now)
            (os.killpg if group else os.kill)(p.pid, sig)
        stdout, stderr = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
    assert "Traceback" not in stderr, stderr
    cli.wait_for(lambda: not cli.live_in_group(p.pid), timeout=10)  # no worker left running
    got = cli.whole_results(out)
    before = OLD if with_old else None
    print(f"{case}: exit {p.returncode}, results {'old' if got == OLD else 'none' if got is None else 'new'}")
    assert got == before or (got is not None and got[1] == NEW[1] and (src == "images" or got == NEW)), got
    if sig in INTERRUPTED:
        if p.returncode == INTERRUPTED[sig]:  # (at the commit, the new results may be in place already)
            assert stderr == "error: interrupted\n" and (got == before or stage == "commit")
        else:  # the run had finished when the signal came
            assert p.returncode in (0, 1) and got != before, (p.returncode, stderr)
        assert sorted(x.name for x in tmp_path.iterdir()) == (["cal"] if got else [])  # cleaned up by itself
    else:
        assert p.returncode == -signal.SIGKILL or p.returncode in (0, 1) and got not in (before, None), p.returncode
    # the next run removes what the killed one left, and works
    r = cli.run("--quiet", "calibrate", inputs["old"], "--out", out, "--models", "heikkila", "--no-cv", "--force")
    assert r.returncode == 0, r.stderr
    assert cli.whole_results(out) == (10, ("heikkila",))
    assert sorted(x.name for x in tmp_path.iterdir()) == ["cal"]


def test_two_runs_at_once_into_one_folder(tmp_path, inputs, old_results, images, cli):
    # the first run is stopped (SIGSTOP) while it holds the folder, the second tried meanwhile
    out = tmp_path / "cal"
    shutil.copytree(old_results, out)
    first = cli.start("--quiet", "calibrate", images, "--out", out, "--models", NEW_MODELS, "--force",
                      "--pattern", "chessboard", "--cols", "9", "--rows", "6", "--spacing", "0.026")
    try:
        cli.wait_for(lambda: _staging(out) is not None or first.poll() is not None)
        os.killpg(first.pid, signal.SIGSTOP)
        assert _staging(out) is not None, "the first run ended before it could be caught holding the folder"
        try:
            second = cli.run("calibrate", inputs["old"], "--out", out, "--models", "heikkila", "--force")
        finally:
            os.killpg(first.pid, signal.SIGCONT)
        stdout, stderr = first.communicate(timeout=60)
    finally:
        if first.poll() is None:
            os.killpg(first.pid, signal.SIGKILL)
    assert second.returncode == 2 and second.stdout == "", second
    assert second.stderr.startswith("error: ") and len(second.stderr.splitlines()) == 1
    assert "another camchar run is writing this folder" in second.stderr
    assert first.returncode in (0, 1), stderr
    assert cli.whole_results(out)[1] == NEW[1]
    assert sorted(x.name for x in tmp_path.iterdir()) == ["cal"]
