"""Regressions for the dot-grid labelling: corrupt OpenCV grids and the 180-degree ambiguity."""

import numpy as np
import pytest

from camchar.detect.chessboard import detect_chessboard
from camchar.detect.dots import detect_dots
from camchar.detect.ordering import grid_inconsistency, order_with_info, symmetry_permutations
from camchar.synth.cameras import preset_camera
from camchar.synth.poses import Pose, sample_poses
from camchar.synth.render import Renderer, RenderSettings
from camchar.synth.truth import feature_truth
from camchar.targets import Board


@pytest.fixture(scope="module")
def eyecam():
    cam = preset_camera("eyecam")
    return cam, Renderer(cam, 3)


def test_demo_dots_view16_matches_truth(eyecam):
    # `camchar synth calib --pattern dots --cols 7 --rows 5 --spacing 0.03 --views 16 --seed 1`,
    # view 0016 (strongly foreshortened): plain findCirclesGrid returns a grid with duplicated
    # centres, which was reported as 82 px off the truth ("turned 180 degrees")
    cam, r = eyecam
    board = Board("dots", 7, 5, 0.03)
    pose = sample_poses(cam, board, 16, seed=1)[15]
    img = r.render(board, pose, RenderSettings(noise_dn=2.0), np.random.default_rng(3))
    truth = feature_truth(cam, board, pose)["pixels"]
    det = detect_dots(img, board)
    assert det.status == "found"
    assert np.array_equal(det.object_points, board.object_points())
    assert np.abs(det.pixels - truth).max() < 0.5
    assert det.meta["rejected"] and "findCirclesGrid:" in det.meta["rejected"][0]


def test_grid_inconsistency_catches_duplicates_and_swaps():
    board = Board("dots", 7, 5, 0.03)
    th = np.radians(35)
    rot = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    px = board.object_points()[:, :2] @ rot.T * 2000 + 300
    # perspective-like gradual change in spacing is fine
    warped = px * (1 + 0.004 * (px[:, :1] - 300))
    assert grid_inconsistency(board, px) == "" and grid_inconsistency(board, warped) == ""
    for p in symmetry_permutations(board):
        assert grid_inconsistency(board, px[p]) == ""
    dup = px.copy()
    dup[13] = dup[12]
    swap = px.copy()
    swap[[8, 15]] = swap[[15, 8]]
    assert grid_inconsistency(board, dup) and grid_inconsistency(board, swap)
    ac = Board("acircles", 4, 11, 0.02)
    apx = ac.object_points()[:, :2] * 3000
    assert grid_inconsistency(ac, apx) == ""
    apx[[5, 9]] = apx[[9, 5]]
    assert grid_inconsistency(ac, apx)


@pytest.mark.parametrize("roll_deg,ambiguous", [(0, False), (60, False), (-60, False), (88, True), (-92, True)])
def test_orientation_rule_flags_near_vertical_x(roll_deg, ambiguous):
    board = Board("dots", 7, 5, 0.03)
    th = np.radians(roll_deg)
    rot = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    px = board.object_points()[:, :2] @ rot.T * 2000 + 300
    for p in symmetry_permutations(board):
        got, info = order_with_info(board, px[p])
        assert bool(info["ambiguous"]) is ambiguous
        if not ambiguous:  # the rule decides: the labelling whose +x points along image +x
            assert np.allclose(got, px if abs(roll_deg) < 90 else px[::-1])
        else:
            assert "ambiguous orientation" in info["ambiguous"]


def test_rolled_symmetric_chessboard_is_flagged(eyecam):
    # 8x6 inner corners: corner squares of one colour, so only the orientation rule applies;
    # a roll of 90 degrees cannot be decided from one image and must say so
    cam, r = eyecam
    board = Board("chessboard", 8, 6, 0.026)
    centre = board.object_points().mean(0)
    R = np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]])
    pose = Pose(np.array([0.0, 0.0, np.pi / 2]), np.array([0, 0, 0.4]) - R @ centre)
    det = detect_chessboard(r.render(board, pose, RenderSettings(noise_dn=1.0)), 8, 6, 0.026)
    assert det.status == "found"
    assert "ambiguous orientation" in det.meta["ambiguous_orientation"]
    truth = feature_truth(cam, board, pose)["pixels"]
    err = min(np.abs(det.pixels - truth).max(), np.abs(det.pixels[::-1] - truth).max())
    assert err < 0.5  # one of the two labellings, not a corrupt one
