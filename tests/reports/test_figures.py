"""Report figure helpers against independent truths."""

from __future__ import annotations

import numpy as np

from camchar.calib import PinholeBrown
from camchar.reports.figures import best_rotation, coverage_grid, distortion_field, model_difference


def test_coverage_grid_counts_cells():
    px = np.array([[0, 0], [99, 79], [99, 79], [50, 40], [np.nan, 3]])
    c = coverage_grid(px, (100, 80), (2, 2))
    assert c.tolist() == [[1, 0], [0, 3]]


def test_distortion_field_zero_for_pinhole_and_barrel_for_negative_k1():
    cam = PinholeBrown((200, 150), fx=120.0, fy=120.0, cx=99.5, cy=74.5)
    _, d = distortion_field(cam, step=20)
    assert np.nanmax(np.abs(d)) < 1e-6
    barrel = PinholeBrown((200, 150), fx=120.0, fy=120.0, cx=99.5, cy=74.5, k1=-0.2)
    g, d = distortion_field(barrel, step=20)
    # barrel: the distorted pixel lies nearer the centre than the pinhole's, by f * k1 * r^3 at the edge
    c = np.array([99.5, 74.5])
    ok = np.all(np.isfinite(d), axis=1) & (np.hypot(*(g - c).T) > 10)
    pin = g - d
    assert np.all(np.hypot(*(pin - c)[ok].T) > np.hypot(*(g - c)[ok].T))


def test_model_difference_ignores_a_pure_rotation_of_the_frame():
    a = PinholeBrown((160, 120), fx=100.0, fy=100.0, cx=79.5, cy=59.5, k1=-0.1)
    _, d0 = model_difference(a, a)
    assert np.nanmax(d0) < 1e-6
    # the same lens with the principal point moved 2 px: within the central region a rotation
    # explains most of it, so the difference is far below 2 px there
    b = PinholeBrown((160, 120), fx=100.0, fy=100.0, cx=81.5, cy=59.5, k1=-0.1)
    g, d = model_difference(a, b, radius_frac=0.5)
    centre = np.hypot(g[:, 0] - 79.5, g[:, 1] - 59.5) < 20
    assert np.nanmax(d[centre]) < 0.5


def test_best_rotation_recovers_a_known_rotation():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(50, 3))
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    th = 0.3
    R = np.array([[np.cos(th), 0, np.sin(th)], [0, 1, 0], [-np.sin(th), 0, np.cos(th)]])
    assert np.allclose(best_rotation(a, a @ R.T), R, atol=1e-12)
