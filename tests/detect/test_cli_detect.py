"""`camchar detect` through typer's runner: exit codes, messages, outputs, bad input."""

import json

import cv2
import numpy as np
from typer.testing import CliRunner

from camchar.cli import app
from camchar.detect.result import load_detections

runner = CliRunner()
BOARD_ARGS = ["--pattern", "chessboard", "--cols", "6", "--rows", "4", "--spacing", "0.03"]


def _run(*args):
    res = runner.invoke(app, ["detect", *map(str, args), *BOARD_ARGS])
    assert "Traceback" not in res.output
    return res


def test_all_found_exit_0_with_overlays(tmp_path, good_dir):
    out = tmp_path / "det.json"
    res = _run(good_dir, "--out", out, "--overlays", tmp_path / "ov", "--workers", "1")
    assert res.exit_code == 0, res.output
    assert "4 found" in res.output
    dets = load_detections(out)
    assert len(dets.usable) == 4 and dets.image_size == (320, 240)
    assert dets.views[0].pixels.shape == (24, 2)
    ov = sorted((tmp_path / "ov").iterdir())
    assert [p.name for p in ov] == ["0001_view0.png", "0002_view1.png", "0003_view2.png", "0004_view3.png"]
    assert cv2.imread(str(ov[0])).shape == (240, 320, 3)
    # no stray temporary files beside the outputs
    assert sorted(p.name for p in tmp_path.iterdir()) == ["det.json", "good", "ov"]


def test_partial_exit_1_names_each_reject(tmp_path, bad_dir):
    out = tmp_path / "det.json"
    res = _run(bad_dir, "--out", out)
    assert res.exit_code == 1, res.output
    for name, why in [("corrupt.jpg", "unreadable: not a decodable image"), ("zero.png", "empty file (0 bytes)"),
                      ("text.png", "not a decodable image"), ("truncated.jpg", "truncated JPEG"),
                      ("other_size.png", "wrong-size"), ("blank.png", "not-found")]:
        line = next(ln for ln in res.output.splitlines() if name in ln)
        assert why in line
    assert len(load_detections(out).views) == 9


def test_nothing_usable_exit_2_and_nothing_written(tmp_path):
    rng = np.random.default_rng(0)
    for i in range(30):
        cv2.imwrite(str(tmp_path / f"n{i:02d}.png"), rng.integers(0, 256, (48, 64), dtype=np.uint8))
    out = tmp_path / "out" / "det.json"
    res = _run(tmp_path, "--out", out)
    assert res.exit_code == 2
    assert "30 not-found" in res.output and "nothing written" in res.output
    assert not out.exists() and not out.parent.exists()


def test_fatal_inputs_exit_2(tmp_path):
    (tmp_path / "empty").mkdir()
    res = _run(tmp_path / "empty", "--out", tmp_path / "d.json")
    assert res.exit_code == 2 and "folder has no images" in res.output
    res = _run(tmp_path / "nothing.png")
    assert res.exit_code == 2 and "no such file or folder" in res.output
    res = runner.invoke(app, ["detect", *BOARD_ARGS])
    assert res.exit_code == 2 and "no input images" in res.output
    res = runner.invoke(app, ["detect", str(tmp_path), "--pattern", "hexagons", "--cols", "3", "--rows", "3"])
    assert res.exit_code == 2 and "unknown pattern" in res.output
    res = _run("--video", tmp_path / "none.mp4")
    assert res.exit_code == 2 and "no such video" in res.output
    assert not (tmp_path / "d.json").exists()


def test_existing_output_needs_force(tmp_path, good_dir):
    out = tmp_path / "det.json"
    out.write_text("precious")
    res = _run(good_dir, "--out", out)
    assert res.exit_code == 2 and "--force" in res.output
    assert out.read_text() == "precious"
    res = _run(good_dir, "--out", out, "--force")
    assert res.exit_code == 0
    assert json.loads(out.read_text())["schema"] == "camchar.detections/1"


def test_json_summary(tmp_path, bad_dir):
    res = runner.invoke(app, ["--quiet", "detect", str(bad_dir), "--json", *BOARD_ARGS])
    assert res.exit_code == 1, res.output
    d = json.loads(res.stdout)
    assert d["counts"]["found"] == 3 and d["counts"]["unreadable"] == 4 and d["exit_code"] == 1
    assert {v["status"] for v in d["views"]} == {"found", "unreadable", "wrong-size", "not-found"}


def test_video_input(tmp_path, small_views):
    path = tmp_path / "clip.avi"
    vw = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 25, (320, 240), False)
    for img in small_views[:4]:
        vw.write(img)
    vw.release()
    res = _run("--video", path, "--every", "2", "--out", tmp_path / "v.json", "--overlays", tmp_path / "ov")
    assert res.exit_code == 0, res.output
    dets = load_detections(tmp_path / "v.json")
    assert [v.image for v in dets.views] == [f"{path}#frame=0", f"{path}#frame=2"]
    assert sorted(p.name for p in (tmp_path / "ov").iterdir()) == ["0001_clip_f000000.png", "0002_clip_f000002.png"]
