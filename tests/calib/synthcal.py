"""Synthetic calibration data with known truth, shared by the calibration tests (not a test module)."""

from __future__ import annotations

import numpy as np

from camchar.calib.bundle import synthetic_data
from camchar.calib.geometry import rotation_matrix
from camchar.synth.poses import random_rt_cam_board
from camchar.targets import Board

BOARD = Board("chessboard", 9, 6, 0.026)


def random_poses(n_views, seed=0, board=BOARD, dist=(0.25, 0.45), tilt=0.45, spread=(0.1, 0.08)):
    """Board poses looking at the board centre from varied tilts and positions."""
    return random_rt_cam_board(board, n_views, seed, dist_m=dist, spread_m=spread, tilt_rad=tilt)


def make_data(cam, n_views=20, noise_px=0.2, seed=0, board=BOARD, **kw):
    poses = random_poses(n_views, seed, board, **kw)
    return synthetic_data(cam, board, poses, noise_px=noise_px, seed=seed + 1000), poses


def _rotation_between(a, b):
    """Rotation vector turning unit vector ``a`` onto unit vector ``b``."""
    axis = np.cross(a, b)
    s, c = np.linalg.norm(axis), float(np.dot(a, b))
    return np.zeros(3) if s < 1e-12 else axis / s * np.arctan2(s, c)


def wide_poses(n_views, seed=0, board=BOARD, max_angle_deg=60.0, dist=(0.2, 0.35), tilt_deg=25.0):
    """Board poses for a wide lens: board centres in directions up to ``max_angle_deg`` off the
    axis (uniform over the field), each board turned to face the camera, then tilted."""
    from camchar.calib.geometry import rotation_vector

    rng = np.random.default_rng(seed)
    c = board.object_points().mean(axis=0)
    out = []
    for k in range(n_views):
        theta = np.radians(max_angle_deg) * np.sqrt(rng.uniform(0, 1)) if k else 0.0
        phi = rng.uniform(0, 2 * np.pi)
        d = np.array([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)])
        R = rotation_matrix(_rotation_between(np.array([0.0, 0.0, 1.0]), d))
        R = R @ rotation_matrix(np.r_[rng.normal(0, np.radians(tilt_deg), 2), rng.normal(0, 0.3)])
        t = rng.uniform(*dist) * d - R @ c
        out.append(np.r_[rotation_vector(R), t])
    return np.array(out)
