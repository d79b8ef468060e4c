"""Synthetic calibration data with known truth, shared by the calibration tests (not a test module)."""

from __future__ import annotations

import numpy as np

from camchar.calib.bundle import synthetic_data
from camchar.calib.geometry import rotation_matrix
from camchar.targets import Board

BOARD = Board("chessboard", 9, 6, 0.026)


def random_poses(n_views, seed=0, board=BOARD, dist=(0.25, 0.45), tilt=0.45, spread=(0.1, 0.08)):
    """Board poses looking at the board centre from varied tilts and positions."""
    rng = np.random.default_rng(seed)
    c = board.object_points().mean(axis=0)
    out = []
    for _ in range(n_views):
        r = rng.normal(0, tilt, 3)
        r[2] = rng.normal(0, 0.2)
        t = -rotation_matrix(r) @ c + np.array([rng.uniform(-spread[0], spread[0]),
                                                 rng.uniform(-spread[1], spread[1]), rng.uniform(*dist)])
        out.append(np.r_[r, t])
    return np.array(out)


def make_data(cam, n_views=20, noise_px=0.2, seed=0, board=BOARD, **kw):
    poses = random_poses(n_views, seed, board, **kw)
    return synthetic_data(cam, board, poses, noise_px=noise_px, seed=seed + 1000), poses
