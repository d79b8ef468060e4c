"""Pose fit: exact recovery without noise, honest uncertainties with noise, conventions, ambiguity."""

import numpy as np
import pytest

from camchar.calib import PinholeBrown, PolyAngle
from camchar.errors import InputError
from camchar.pose import PARAM_NAMES, dcm_target_to_body, fit_pose, marker_angles, synthetic_pixels
from camchar.pose.geometry import BODY_TO_OPENCV, euler_from_dcm

LEDS = np.array([[-0.67, 0, -0.13], [-0.12, 0.76, -0.02], [-0.67, 0, 0.07], [-0.12, -0.76, -0.02]])
POLY3 = PolyAngle((768, 576), [2.2e-3, 0, 1e-7, 0, 2e-7, -1e-9, 0, -1e-9, 0],
                  [0, 2.3e-3, 0, 1e-7, 0, 0, -1e-9, 0, -1e-9])
BROWN = PinholeBrown((768, 576), fx=430.0, fy=435.0, cx=380.0, cy=290.0, k1=-0.3, k2=0.1)
POSES = [
    np.array([-5.6, 0.0, -0.3, 0.0, -0.03, 0.0]),
    np.array([-5.86, -2.0, -0.5, 0.15, -0.05, 0.04]),
    np.array([-3.0, 0.4, 0.2, -0.1, 0.08, -0.3]),
]


def test_convention_forward_starboard_up():
    p0 = np.zeros(6)
    ang = marker_angles(p0, np.array([[5.0, 0, 0], [5.0, 1.0, 0], [5.0, 0, -1.0]]))
    np.testing.assert_allclose(ang[0], [0, 0], atol=1e-15)
    assert ang[1, 0] > 0 and abs(ang[1, 1]) < 1e-15  # starboard -> azimuth positive (image right)
    assert ang[2, 1] > 0 and abs(ang[2, 0]) < 1e-15  # up (-z) -> inclination positive
    # and a camera model images them accordingly: right of and above the centre
    px = synthetic_pixels(POLY3, np.array([[5.0, 1.0, 0], [5.0, 0, -1.0]]), p0)
    assert px[0, 0] > 383.5 and px[1, 1] < 287.5
    # yaw to starboard moves a dead-ahead marker to port (negative azimuth)
    assert marker_angles(np.array([0, 0, 0, 0.1, 0, 0]), np.array([[5.0, 0, 0]]))[0, 0] < 0
    # 3-2-1 composition and inverse
    C = dcm_target_to_body(0.3, -0.2, 0.1)
    np.testing.assert_allclose(C @ C.T, np.eye(3), atol=1e-15)
    np.testing.assert_allclose(euler_from_dcm(C), [0.3, -0.2, 0.1], atol=1e-14)
    np.testing.assert_array_equal(BODY_TO_OPENCV @ [1, 2, 3], [2, 3, 1])


@pytest.mark.parametrize("cam", [POLY3, BROWN], ids=["poly3", "brown"])
@pytest.mark.parametrize("k", range(len(POSES)))
def test_recovers_pose_without_noise(cam, k):
    truth = POSES[k]
    px = synthetic_pixels(cam, LEDS, truth)
    assert np.all(np.isfinite(px))
    r = fit_pose(cam, LEDS, px)  # no start given: PnP and the other automatic starts
    np.testing.assert_allclose(r.params, truth, atol=1e-6)
    assert r.chi2 < 1e-12 and r.converged and r.dof == 2
    assert r.rms_px < 1e-6


def test_uncertainties_are_honest_with_noise():
    truth = POSES[0]
    cam = POLY3
    clean = synthetic_pixels(cam, LEDS, truth)
    sigma_px = 0.5
    sigma_rad = sigma_px * 2.25e-3  # angle noise equivalent to the pixel noise
    rng = np.random.default_rng(7)
    z = []
    for _ in range(120):
        r = fit_pose(cam, LEDS, clean + rng.normal(0, sigma_px, clean.shape), sigma_rad=sigma_rad,
                     starts=[("truth", truth)])
        z.append((r.params - truth) / r.std)
    z = np.array(z)
    # normalised errors: mean ~0, spread ~1 (the reported std is what the scatter is)
    assert np.all(np.abs(z.mean(axis=0)) < 0.35)
    np.testing.assert_allclose(z.std(axis=0), 1.0, atol=0.25)
    assert np.mean(np.all(np.abs(z) < 3, axis=1)) > 0.95


def test_study_roll_pi_start_is_upside_down_in_camchar_axes():
    """The study started Mfitvid at roll 3.14; in camchar's FRD camera axes that start is an
    upside-down camera, from which LM runs away (the target shrinks to a point): it is
    rejected, and the other starts find the pose."""
    truth = POSES[0]
    px = synthetic_pixels(POLY3, LEDS, truth)
    with pytest.raises(InputError, match="no start converged"):
        fit_pose(POLY3, LEDS, px, starts=[("study-roll-pi", np.r_[truth[:3], 0, 0, 3.14])])
    r = fit_pose(POLY3, LEDS, px, start_xyz=truth[:3])
    np.testing.assert_allclose(r.params, truth, atol=1e-6)
    assert r.start == "given"
    # the rolled-over "mirror" pose found from some P3P starts fits far worse: not ambiguous
    assert not r.ambiguous and all(a["chi2"] > 100 for a in r.alternatives)


def test_three_markers_are_ambiguous():
    truth = POSES[0]
    px = synthetic_pixels(POLY3, LEDS, truth)
    r3 = fit_pose(POLY3, LEDS[:3], px[:3], start_xyz=truth[:3])
    assert r3.dof == 0 and r3.chi2 < 1e-12
    # with as many residuals as unknowns P3P has several exact solutions
    assert r3.ambiguous and any(w.startswith("ambiguous") for w in r3.warnings)
    assert len(r3.alternatives) >= 1 and r3.alternatives[0]["chi2"] < 1e-6


def test_correlation_warning_for_coplanar_like_layout():
    r = fit_pose(POLY3, LEDS, synthetic_pixels(POLY3, LEDS, POSES[0]))
    i, j = PARAM_NAMES.index("Y"), PARAM_NAMES.index("yaw")
    assert r.correlation[i, j] < -0.95
    assert any(w.startswith("Y and yaw are correlated") for w in r.warnings)
    np.testing.assert_allclose(np.diag(r.correlation), 1.0)
    np.testing.assert_allclose(r.covariance @ r.curvature, np.eye(6), atol=1e-6)


def test_bad_input():
    px = synthetic_pixels(POLY3, LEDS, POSES[0])
    with pytest.raises(InputError, match="at least 3 markers"):
        fit_pose(POLY3, LEDS[:2], px[:2])
    with pytest.raises(InputError, match="matching"):
        fit_pose(POLY3, LEDS, px[:3])
    with pytest.raises(InputError, match="finite"):
        fit_pose(POLY3, LEDS, np.where(np.eye(4, 2) > 0, np.nan, px))
