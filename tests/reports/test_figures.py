"""Report figure helpers against independent truths."""

from __future__ import annotations

import numpy as np

from camchar.calib import PinholeBrown
from camchar.reports.figures import coverage_grid, distortion_field, model_difference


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
    _, d0, _ = model_difference(a, a)
    assert np.nanmax(d0) < 1e-6
    # the same lens with the principal point moved 2 px: with the rotation fitted where there were
    # observations (the centre), a rotation explains most of it, so the difference is small there
    b = PinholeBrown((160, 120), fx=100.0, fy=100.0, cx=81.5, cy=59.5, k1=-0.1)
    obs = np.array([[x, y] for x in np.linspace(50, 110, 7) for y in np.linspace(35, 85, 6)])
    g, d, inside = model_difference(a, b, observed=obs)
    centre = np.hypot(g[:, 0] - 79.5, g[:, 1] - 59.5) < 20
    assert inside[centre].all() and not inside.all()
    assert np.nanmax(d[centre]) < 0.5


def test_model_difference_map_gives_calibration_json_numbers():
    """The map's maxima are what camchar.calib's projection_diff writes into model_diff."""
    from camchar.calib import PolyAngle
    from camchar.calib.diagnostics import projection_diff

    a = PinholeBrown((320, 240), fx=170.0, fy=171.0, cx=161.0, cy=118.0, k1=-0.3, k2=0.08)
    b = PolyAngle.first_order((320, 240), 5.9e-3, 5.8e-3)
    rng = np.random.default_rng(2)
    obs = rng.uniform([20, 30], [250, 200], (300, 2))  # one corner region never observed
    ref = projection_diff(a, b, observed=obs)
    g, d, inside = model_difference(a, b, observed=obs)
    assert np.isclose(np.nanmax(d), ref["max_px"], rtol=1e-9)
    assert np.isclose(np.nanmax(d[inside]), ref["max_observed_px"], rtol=1e-9)
    assert ref["max_px"] > ref["max_observed_px"] + 1  # extrapolation differs, so the two are told apart
