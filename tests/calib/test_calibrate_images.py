"""``camchar calibrate FOLDER`` end to end on rendered images (camchar.synth) with known truth:
chessboard, dot grids (Heikkilä's step 3 applied from the CLI) and ChArUco with partial views."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from camchar.calib import PinholeBrown
from camchar.cli import app
from camchar.synth import preset_camera, render_calibration_set
from camchar.targets import Board

runner = CliRunner()
EYECAM = preset_camera("eyecam")
# the eyecam at half resolution: same field of view and distortion, four times fewer pixels to render
SMALL = PinholeBrown((384, 288), fx=EYECAM.params[0] / 2, fy=EYECAM.params[1] / 2, cx=191.5, cy=143.5,
                     k1=EYECAM.params[4], k2=EYECAM.params[5])


def _render(tmp_path_factory, cam, board, n, seed=1, **kw):
    d = tmp_path_factory.mktemp(board.pattern)
    render_calibration_set(cam, board, n, seed, d, **kw)
    return d


def _run(args):
    r = runner.invoke(app, ["calibrate", *args])
    return r, r.exit_code


def test_chessboard_folder_end_to_end(tmp_path_factory, tmp_path):
    board = Board("chessboard", 9, 6, 0.026)
    imgs = _render(tmp_path_factory, SMALL, board, 8, supersample=2)
    (imgs / "notes.png").write_text("not an image")  # a bad file in the folder: left out, exit 1
    out = tmp_path / "cal"
    r, code = _run([str(imgs), "--pattern", "chessboard", "--cols", "9", "--rows", "6", "--spacing", "0.026",
                    "--out", str(out), "--models", "heikkila,poly1,poly3,opencv5", "--no-cv", "--workers", "2"])
    assert code == 1, r.output
    d = json.loads((out / "calibration.json").read_text())
    assert d["data"]["n_views_used"] == 8 and d["data"]["n_views_total"] == 9
    assert d["data"]["rejected"][0]["image"].endswith("notes.png")
    h = d["models"]["heikkila"]
    truth = SMALL.params[:6]
    est = np.array(h["params"][:6])
    np.testing.assert_allclose(est[:4], truth[:4], rtol=0.01)  # fx fy cx cy within 1 %
    assert abs(est[4] - truth[4]) < 0.03
    assert h["rms_per_point_px"] < 0.3  # rendered, noisy images: a few tenths of a pixel at most
    assert d["board"]["pattern"] == "chessboard"
    for name in ("heikkila", "poly1", "poly3", "opencv5"):
        for fn in d["models"][name]["files"].values():
            assert (out / fn).is_file()
    assert (out / "detections.json").is_file()
    assert d["models"]["poly3"]["rms_per_point_px"] < d["models"]["poly1"]["rms_per_point_px"] / 3


@pytest.mark.slow
def test_acircles_and_dots_apply_the_ellipse_correction(tmp_path_factory, tmp_path):
    for board, n in ((Board("acircles", 4, 7, 0.02), 6), (Board("dots", 7, 5, 0.03, dot_diameter_m=0.018), 5)):
        imgs = _render(tmp_path_factory, EYECAM, board, n, supersample=1)
        out = tmp_path / board.pattern
        args = [str(imgs), "--pattern", board.pattern, "--cols", str(board.cols), "--rows", str(board.rows),
                "--spacing", str(board.spacing_m), "--out", str(out), "--models", "heikkila,opencv5", "--no-cv",
                "--workers", "1"]
        if board.dot_diameter_m:
            args += ["--dot-diameter", str(board.dot_diameter_m)]
        r, code = _run(args)
        assert code in (0, 1), r.output
        d = json.loads((out / "calibration.json").read_text())
        assert d["data"]["n_views_used"] >= 4
        cb = d["models"]["heikkila"]["extra"]["circle_bias"]
        assert cb is not None, "Heikkilä step 3 was not applied to a dot grid"
        assert cb["diameter_m"] == pytest.approx(board.dot_diameter)
        assert 0.005 < cb["mean_px"] < 2.0 and cb["max_px"] >= cb["mean_px"]
        est = np.array(d["models"]["heikkila"]["params"][:4])
        np.testing.assert_allclose(est, EYECAM.params[:4], rtol=0.02)
        # the opencv5 fit sees the same, bias-corrected observations
        assert d["models"]["opencv5"]["params"][0] == pytest.approx(est[0], rel=0.01)


def test_charuco_partial_views(tmp_path_factory, tmp_path):
    board = Board("charuco", 7, 5, 0.03)
    imgs = _render(tmp_path_factory, EYECAM, board, 8, supersample=1, partial=True)
    out = tmp_path / "ch"
    r, code = _run([str(imgs), "--pattern", "charuco", "--cols", "7", "--rows", "5", "--spacing", "0.03",
                    "--out", str(out), "--models", "heikkila,opencv5", "--no-cv", "--workers", "1"])
    assert code in (0, 1), r.output
    d = json.loads((out / "calibration.json").read_text())
    det = json.loads((out / "detections.json").read_text())
    partial = [v for v in det["views"] if v["status"] == "partial"]
    assert len(partial) >= 4
    assert d["data"]["n_views_used"] >= 4
    counts = np.bincount(d["models"]["heikkila"]["residuals"]["view"])
    assert counts.min() < board.n_points  # partial views really are used
    est = np.array(d["models"]["heikkila"]["params"][:4])
    np.testing.assert_allclose(est, EYECAM.params[:4], rtol=0.03)
    assert d["models"]["heikkila"]["extra"]["circle_bias"] is None  # no ellipse correction for corners
