"""Pose sampling: deterministic, in front of the camera, covering the image, tilted."""

import numpy as np

from camchar.synth.cameras import preset_camera
from camchar.synth.poses import project_board_points, sample_poses
from camchar.targets import Board

CAM = preset_camera("eyecam")
BOARD = Board("chessboard", 9, 6, 0.026)


def test_deterministic_from_seed():
    a = sample_poses(CAM, BOARD, 6, seed=3)
    b = sample_poses(CAM, BOARD, 6, seed=3)
    c = sample_poses(CAM, BOARD, 6, seed=4)
    assert a == b
    assert a != c


def test_full_views_inside_in_front_and_covering():
    poses = sample_poses(CAM, BOARD, 18, seed=1)
    w, h = CAM.image_size
    allpx = []
    tilts = []
    for p in poses:
        px, front = project_board_points(CAM, p, BOARD.object_points())
        assert front.all()
        assert np.all((px[:, 0] > 0) & (px[:, 0] < w - 1) & (px[:, 1] > 0) & (px[:, 1] < h - 1))
        allpx.append(px)
        tilts.append(np.degrees(np.arccos(abs(p.rotation_matrix[2, 2]))))  # board normal vs optical axis
    allpx = np.concatenate(allpx)
    # every image corner region (within 15 % of width/height) holds features of some view
    for cx, cy in [(0, 0), (w, 0), (0, h), (w, h)]:
        near = (np.abs(allpx[:, 0] - cx) < 0.15 * w) & (np.abs(allpx[:, 1] - cy) < 0.15 * h)
        assert near.any(), (cx, cy)
    assert 35 < max(tilts) <= 50.0 + 1e-9


def test_partial_views():
    poses = sample_poses(CAM, Board("charuco", 7, 5, 0.03), 9, seed=2, partial=True)
    fracs = []
    for p in poses:
        px, front = project_board_points(CAM, p, Board("charuco", 7, 5, 0.03).object_points())
        w, h = CAM.image_size
        inside = front & (px[:, 0] >= -0.5) & (px[:, 0] <= w - 0.5) & (px[:, 1] >= -0.5) & (px[:, 1] <= h - 0.5)
        fracs.append(inside.mean())
    fracs = np.array(fracs)
    assert (fracs < 0.9).sum() == 3 and (fracs == 1).sum() == 6
    assert fracs.min() >= 0.45
