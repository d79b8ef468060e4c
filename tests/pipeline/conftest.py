"""Inputs for running the real ``camchar`` command in a subprocess: detections files of a
synthetic camera (known truth), and helpers to run and watch the command."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from camchar.calib import PinholeBrown
from camchar.calib.bundle import synthetic_data
from camchar.detect import Detection, DetectionSet, save_detections
from camchar.targets import Board

BOARD = Board("chessboard", 9, 6, 0.026)
CAM = PinholeBrown((640, 480), fx=480.0, fy=482.0, cx=321.0, cy=238.0, k1=-0.2, k2=0.05)
#: ``python -m camchar``: the console script's entry point, in a process of its own
CAMCHAR = [sys.executable, "-m", "camchar"]


def write_detections(path: Path, n_views: int, seed: int, extra_bad: bool = False) -> Path:
    """A detections file of ``n_views`` synthetic views (0.2 px noise), plus one view without a board."""
    rng = np.random.default_rng(seed)
    poses = np.array([[*rng.normal(0, 0.35, 3), -0.1, -0.07, rng.uniform(0.35, 0.6)] for _ in range(n_views)])
    data = synthetic_data(CAM, BOARD, poses, noise_px=0.2, seed=seed)
    views = [Detection(f"img{v:02d}.png", "found", image_size=data.image_size, ids=data.point[m],
                       pixels=data.pixels[m], object_points=data.object_points[m]) for v, m in data.views()]
    if extra_bad:
        views.append(Detection("blurry.png", "not-found", reason="no board found"))
    save_detections(path, DetectionSet(BOARD, views))
    return path


@pytest.fixture(scope="session")
def inputs(tmp_path_factory):
    """``old``/``new``: two detections files of different views (so their results differ);
    ``partial``: one with a view that has no board."""
    d = tmp_path_factory.mktemp("inputs")
    return {"old": write_detections(d / "old.json", 10, 1), "new": write_detections(d / "new.json", 9, 2),
            "partial": write_detections(d / "partial.json", 8, 3, extra_bad=True)}


def camchar(*args, **kw) -> subprocess.CompletedProcess:
    """Run ``camchar ARGS`` to its end."""
    return subprocess.run([*CAMCHAR, *map(str, args)], capture_output=True, text=True, timeout=120, **kw)


def start(*args) -> subprocess.Popen:
    """Start ``camchar ARGS`` in a process group of its own (its group id is its pid)."""
    return subprocess.Popen([*CAMCHAR, *map(str, args)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)


def wait_for(predicate, timeout: float = 30.0, step: float = 0.002):
    """Poll ``predicate`` until it returns something true (returned), or fail after ``timeout`` s."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        got = predicate()
        if got:
            return got
        time.sleep(step)
    raise AssertionError(f"timed out after {timeout} s waiting for {predicate}")


def live_in_group(pgid: int) -> list[int]:
    """Pids of the processes of group ``pgid`` that are alive (zombies left out)."""
    out = []
    for p in Path("/proc").iterdir():
        if not p.name.isdigit():
            continue
        try:
            stat = (p / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()  # state, ppid, pgrp, ...
        if int(fields[2]) == pgid and fields[0] != "Z":
            out.append(int(p.name))
    return out


def whole_results(out: Path, with_detections: bool = True):
    """Check that ``out`` holds exactly one run's results, every file agreeing with its
    ``calibration.json``; return ``(n_views_used, models)`` to tell which run it was, or
    ``None`` when ``out`` does not exist."""
    if not out.exists():
        return None
    from camchar.calib.formats import read_model

    cal = json.loads((out / "calibration.json").read_text())
    marker = json.loads((out / ".camchar-run.json").read_text())
    names = {p.name for p in out.iterdir()}
    files = {fn for m in cal["models"].values() for fn in m["files"].values()}
    expected = {"calibration.json", ".camchar-run.json"} | files | ({"detections.json"} if with_detections else set())
    assert names == expected, (names ^ expected)
    assert set(marker["files"]) == names - {".camchar-run.json"}
    if with_detections:
        dets = json.loads((out / "detections.json").read_text())
        assert len(dets["views"]) == cal["data"]["n_views_total"]
    for name, m in cal["models"].items():
        assert set(m["files"]), name
        for key, fn in m["files"].items():
            got = read_model(out / fn)
            if key in ("opencv", "ros", "mrcal"):  # the model's own parameters
                assert got.params[0] == pytest.approx(m["params"][0], rel=1e-9), (name, fn)
            elif m["model"]["model"] == "poly":  # a polynomial's imagecal: written exactly
                np.testing.assert_allclose(got.params, m["params"], rtol=1e-9, err_msg=f"{name} {fn}")
    return cal["data"]["n_views_used"], tuple(sorted(cal["models"]))


class _Helpers:
    """The helpers above, for the test modules (a conftest is not imported by name)."""

    run = staticmethod(camchar)
    start = staticmethod(start)
    wait_for = staticmethod(wait_for)
    live_in_group = staticmethod(live_in_group)
    whole_results = staticmethod(whole_results)


@pytest.fixture(scope="session")
def cli():
    """Run and watch the real ``camchar`` command: ``cli.run``, ``cli.start``, ``cli.wait_for``,
    ``cli.live_in_group``, ``cli.whole_results``."""
    return _Helpers
