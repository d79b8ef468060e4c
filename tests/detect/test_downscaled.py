"""Detectors on a downscaled board region: corners as accurate as at full resolution."""

import numpy as np
import pytest

import camchar.detect.chessboard as cb
from camchar.calib import PinholeBrown
from camchar.detect.chessboard import detect_chessboard
from camchar.synth.poses import sample_poses
from camchar.synth.render import Renderer, RenderSettings
from camchar.synth.truth import feature_truth
from camchar.targets import Board

BOARD = Board("chessboard", 9, 6, 0.026)


@pytest.fixture(scope="module")
def large_squares():
    """Four 640x480 renders with squares of about 25-45 px, and their true corners."""
    cam = PinholeBrown((640, 480), fx=520.0, fy=520.0, cx=319.5, cy=239.5, k1=-0.15)
    r = Renderer(cam, 3)
    rng = np.random.default_rng(4)
    return [(r.render(BOARD, p, RenderSettings(noise_dn=2.0), rng), feature_truth(cam, BOARD, p)["pixels"])
            for p in sample_poses(cam, BOARD, 4, seed=4, fill=(0.55, 0.7), max_tilt_deg=30)]


def _full_resolution_steps():
    return tuple((step, det, flags, None) for step, det, flags, _ in cb._REGION_STEPS)


@pytest.mark.parametrize("classic", [True, False], ids=["classic", "sb"])
def test_downscaled_region_matches_full_resolution(large_squares, classic, monkeypatch):
    down, full = [], []
    for img, truth in large_squares:
        det = detect_chessboard(img, BOARD.cols, BOARD.rows, BOARD.spacing_m, classic_fallback=classic)
        assert det.status == "found"
        assert det.meta["detector"].endswith("(board region, downscaled)") and det.meta["detector_scale"] < 0.85
        assert det.meta["detector"].startswith("findChessboardCorners+" if classic else "findChessboardCornersSB")
        down.append(np.linalg.norm(det.pixels - truth, axis=1))
    monkeypatch.setattr(cb, "_REGION_STEPS", _full_resolution_steps())
    for img, truth in large_squares:
        det = detect_chessboard(img, BOARD.cols, BOARD.rows, BOARD.spacing_m, classic_fallback=classic)
        assert det.meta["detector_scale"] == 1.0
        full.append(np.linalg.norm(det.pixels - truth, axis=1))
    d, f = np.concatenate(down), np.concatenate(full)
    # the bound of the full-resolution path (test_accuracy), and no worse than it here
    assert np.median(d) < 0.06 and np.percentile(d, 95) < 0.2
    assert np.median(d) <= np.median(f) + 0.002 and d.max() <= f.max() + 0.01


def test_crop_maps_back_to_full_resolution():
    # a corner at a known crop pixel lands on its full-resolution pixel (area-averaging geometry)
    img = np.zeros((200, 300), np.uint8)
    crop = cb._crop(img, (40, 20, 240, 180), spacing_px=40.0, min_square_px=20.0)
    assert crop.image.shape == (80, 100) and crop.scale == 0.5
    # crop pixel centre k covers full pixels 2k, 2k+1: its centre is 2k + 0.5, plus the offset
    assert np.allclose(crop.to_full(np.array([[0.0, 0.0], [10.0, 5.0]])), [[40.5, 20.5], [60.5, 30.5]])
    assert cb._crop(img, (0, 0, 300, 200), spacing_px=22.0, min_square_px=20.0).scale == 1.0  # too little gain
