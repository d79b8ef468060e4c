"""Renderer: pixel convention, ray accuracy, realism effects, determinism, the CLI."""

import json

import cv2
import numpy as np
import pytest
from typer.testing import CliRunner

from camchar.calib import PinholeBrown
from camchar.cli import app
from camchar.synth.calibset import render_calibration_set
from camchar.synth.cameras import preset_camera
from camchar.synth.poses import Pose, sample_poses
from camchar.synth.render import Renderer, RenderSettings, _sample_rays, sample_positions
from camchar.synth.truth import feature_truth, load_truth
from camchar.targets import Board

CLEAN = RenderSettings(noise_dn=0.0, blur_px=0.0, vignetting=0.0)
SB = cv2.CALIB_CB_EXHAUSTIVE | cv2.CALIB_CB_ACCURACY | cv2.CALIB_CB_NORMALIZE_IMAGE


def test_pixel_centre_convention():
    # A frontal board, pinhole camera: one black square covering exactly pixel columns
    # 10..19 (edges at 9.5 and 19.5) must give 10 black columns, none half-grey.
    cam = PinholeBrown((40, 30), fx=100.0, fy=100.0, cx=19.5, cy=14.5)
    board = Board("chessboard", 3, 2, 0.01)  # feature 0 is the corner right-below the black square
    # feature 0 at pixel (19.5, 14.5) -> square spans columns 9.5 .. 19.5
    pose = Pose(np.zeros(3), np.array([0.0, 0.0, 0.1]))
    img = Renderer(cam, supersample=4).render(board, pose, CLEAN)
    row = img[10].astype(int)  # a row through the black square (rows 4.5 .. 14.5)
    assert np.all(row[10:20] == 30)
    assert row[9] == 220 and row[20] == 220


def test_sample_rays_accurate():
    cam = preset_camera("eyecam")
    rays = _sample_rays(cam, 3)
    cc, rr = sample_positions(cam, 3)
    rng = np.random.default_rng(0)
    i = rng.integers(0, rays.shape[0], 3000)
    j = rng.integers(0, rays.shape[1], 3000)
    back = cam.project(rays[i, j].astype(float))
    assert np.abs(back - np.stack([cc[i, j], rr[i, j]], -1)).max() < 1e-3


@pytest.fixture(scope="module")
def webcam_views():
    cam = preset_camera("webcam")
    board = Board("chessboard", 9, 6, 0.026)
    poses = sample_poses(cam, board, 3, seed=5)
    r = Renderer(cam, 3)
    return cam, board, poses, r


def test_opencv_finds_rendered_corners_at_truth(webcam_views):
    cam, board, poses, r = webcam_views
    errs = []
    for p in poses:
        img = r.render(board, p, RenderSettings(noise_dn=1.0))
        ok, c = cv2.findChessboardCornersSB(img, (9, 6), flags=SB)
        assert ok
        crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-4)
        c = cv2.cornerSubPix(img, c, (5, 5), (-1, -1), crit).reshape(-1, 2)
        t = feature_truth(cam, board, p)["pixels"]
        if np.linalg.norm(c[0] - t[0]) > np.linalg.norm(c[-1] - t[0]):
            c = c[::-1]
        errs.append(c - t)
    e = np.concatenate(errs)
    assert np.median(np.linalg.norm(e, axis=1)) < 0.1  # OpenCV's own accuracy on these
    assert np.abs(e.mean(axis=0)).max() < 0.03  # no half-pixel (or any) offset


def test_effects(webcam_views):
    cam, board, poses, r = webcam_views
    p = poses[0]
    base = r.render(board, p, CLEAN).astype(float)
    noisy = r.render(board, p, RenderSettings(noise_dn=4.0, blur_px=0.0, vignetting=0.0)).astype(float)
    flat = base == 110  # background
    assert flat.sum() > 10000
    assert np.std(noisy[flat] - base[flat]) == pytest.approx(4.0, rel=0.05)
    vig = r.render(board, p, RenderSettings(noise_dn=0.0, blur_px=0.0, vignetting=1.0)).astype(float)
    assert vig[0, 0] < 0.75 * base[0, 0] and vig[240, 320] == pytest.approx(base[240, 320], abs=1)
    blurred = r.render(board, p, RenderSettings(noise_dn=0.0, blur_px=1.5, vignetting=0.0)).astype(float)
    assert np.abs(np.diff(blurred, axis=1)).max() < 0.6 * np.abs(np.diff(base, axis=1)).max()
    jpg = r.render(board, p, RenderSettings(noise_dn=0.0, blur_px=0.0, vignetting=0.0, jpeg_quality=30))
    assert 0 < np.abs(jpg.astype(float) - base).mean() < 10
    inter = r.render(board, p, RenderSettings(noise_dn=0.0, blur_px=0.0, vignetting=0.0, interlace="fields",
                                              interlace_shift_px=1.0)).astype(float)
    assert np.array_equal(inter[0::2], base[0::2])
    assert np.allclose(inter[1::2, 2:], base[1::2, 1:-1], atol=1)  # odd field one pixel right
    rgb = r.render(board, p, RenderSettings(rgb=True))
    assert rgb.shape == (480, 640, 3)


def test_render_time_scales_one_ray_pass():
    # the supersample rays are cached per camera: a second Renderer reuses them
    cam = preset_camera("webcam")
    assert Renderer(cam, 3).rays is Renderer(cam, 3).rays


def test_calibration_set_deterministic(tmp_path):
    cam = preset_camera("webcam")
    board = Board("dots", 5, 4, 0.03)
    a = render_calibration_set(cam, board, 2, seed=7, out_dir=tmp_path / "a", supersample=2)
    render_calibration_set(cam, board, 2, seed=7, out_dir=tmp_path / "b", supersample=2)
    render_calibration_set(cam, board, 2, seed=8, out_dir=tmp_path / "c", supersample=2)
    for name in ("0001.png", "0002.png"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
        assert (tmp_path / "a" / name).read_bytes() != (tmp_path / "c" / name).read_bytes()
    t = json.loads((tmp_path / "a" / "truth.json").read_text())
    assert t["schema"] == "camchar.synth-truth/1" and len(t["views"]) == 2
    assert "centroid_pixels" in t["views"][0] and "rvec" in t["views"][0]
    assert load_truth(tmp_path / "a").views[1]["pixels"].shape == (20, 2)
    assert a.render["seed"] == 7


def test_cli_synth_calib(tmp_path):
    runner = CliRunner()
    out = tmp_path / "set"
    args = ["synth", "calib", "--camera", "webcam", "--pattern", "charuco", "--cols", "5", "--rows", "4",
            "--spacing", "0.03", "--views", "2", "--seed", "1", "--supersample", "2", "--out", str(out),
            "--jpeg", "90", "--interlace"]
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    assert "wrote 2 charuco images" in res.output
    assert sorted(p.name for p in out.iterdir()) == ["0001.png", "0002.png", "truth.json"]
    before = (out / "truth.json").read_bytes()
    res = runner.invoke(app, args)
    assert res.exit_code == 2 and "--force" in res.output
    assert (out / "truth.json").read_bytes() == before
    res = runner.invoke(app, args + ["--force", "--json"])
    assert res.exit_code == 0 and json.loads(res.output)["views"] == 2
    res = runner.invoke(app, ["synth", "calib", "--camera", "nope", "--out", str(tmp_path / "x")])
    assert res.exit_code == 2 and "unknown camera preset" in res.output
    assert not (tmp_path / "x").exists()


def test_jpeg_files_and_partial_truth(tmp_path):
    cam = preset_camera("webcam")
    board = Board("charuco", 5, 4, 0.03)
    truth = render_calibration_set(cam, board, 3, seed=2, out_dir=tmp_path, supersample=1, partial=True,
                                   image_format="jpg", settings=RenderSettings(jpeg_quality=80))
    assert sorted(p.suffix for p in tmp_path.iterdir()) == [".jpg", ".jpg", ".jpg", ".json"]
    assert cv2.imread(str(tmp_path / "0001.jpg"), cv2.IMREAD_UNCHANGED).shape == (480, 640)
    assert truth.render["jpeg_quality"] == 80 and truth.render["partial"] is True
    vis = [int(v["visible"].sum()) for v in load_truth(tmp_path).views]
    assert vis[2] < board.n_points and vis[0] == vis[1] == board.n_points
