"""The Experiment-3 data of the 2008 Cranfield MSc thesis with its first-order Yellow dot calibration.

The study reported Mfitvid's X 0.3 to 0.55 m short of the tape-measured X, good results for
square-on views, failure for the sideways ones, and under 0.02 m change for 2 px pixel shifts.
Figures camchar gets (printed by the tests with -s): square-on X short by 0.39 to 0.62 m,
|dY| <= 0.36 m (within 3 fitted sd), dZ +0.20 to +0.48 m (mean +0.32; one image at 3.2 sd).
"""

import numpy as np
import pytest

from camchar.pose import fit_pose, load_study_experiment3
from camchar.pose.batch import fit_poses, pose_table
from camchar.pose.sensitivity import monte_carlo, pixel_sensitivity, scale_sensitivity, shift_test

TYPO = "17jul-0000"  # its D row 288 is a typing slip for about 238


@pytest.fixture(scope="module")
def study():
    return load_study_experiment3()


@pytest.fixture(scope="module")
def fits(study):
    obs = {k: o for k, o in study.observations.items() if k != TYPO}
    return fit_poses(study.model, obs, truth=study.truth)


def test_square_on_fits_match_measured_positions_like_the_study(study, fits):
    rows = [r for r in pose_table(fits, study.truth) if study.views[r["image"]] == "square-on"]
    assert len(rows) == 19
    dX = np.array([r["dX"] for r in rows])
    dY = np.array([r["dY"] for r in rows])
    dZ = np.array([r["dZ"] for r in rows])
    print(f"\nsquare-on: dX {dX.min():+.2f}..{dX.max():+.2f}  |dY| <= {np.abs(dY).max():.2f}  "
          f"|dZ| <= {np.abs(dZ).max():.2f}")
    # X comes out short (the fitted camera is too close), by about what the study found
    assert np.all(dX > 0.25) and np.all(dX < 0.7)
    assert 0.3 < np.median(dX) < 0.6
    # Y and Z: no better than the study's hand-measured pixels allow; within 3 sd of the fit
    assert np.all(np.abs(dY) < 0.4) and np.all(np.abs(dZ) < 0.5)
    zY = np.array([r["dY"] / r["sd_Y"] for r in rows])
    zZ = np.array([r["dZ"] / r["sd_Z"] for r in rows])
    print(f"normalised |dY|/sd <= {np.abs(zY).max():.2f}, |dZ|/sd <= {np.abs(zZ).max():.2f}, "
          f"mean dZ {dZ.mean():+.2f} m")
    assert np.all(np.abs(zY) < 3)
    # Z is biased high (camera fitted lower than measured) - see the notebook: the wing-tip
    # z (-0.02 in the fits, 0.00 in the appendix) alone moves it by 0.16 m
    assert 0.15 < dZ.mean() < 0.45 and np.sum(np.abs(zZ) > 3) <= 2
    for r in fits.values():
        assert r.rms_px < 1.5 and r.converged


def test_sideways_views_are_worse_in_y(study, fits):
    side = [k for k in fits if study.views[k] == "sideways"]
    assert side == ["17jul-0011", "17jul-0012", "17jul-0013"]
    dY = np.array([fits[k].params[1] - study.truth[k][1] for k in side])
    assert np.all(dY > 0.25)  # fitted camera 0.3-0.4 m nearer the centre line than measured


def test_first_order_scale_explains_the_short_x(study):
    """Shrinking the study's 2.2/2.3 mrad per pixel by 10 % (the far-range ruler results are
    ~12 % lower than the close-range ones) removes the X bias."""
    scaled = study.model.with_params(study.model.params * 0.9)
    d = []
    for k, o in study.observations.items():
        if study.views[k] == "square-on" and k != TYPO:
            r = fit_pose(scaled, o.xyz, o.pixels, start_xyz=study.truth[k])
            d.append(r.params[0] - study.truth[k][0])
    assert abs(np.mean(d)) < 0.1


def test_typo_image_is_flagged(study):
    o = study.observations[TYPO]
    r = fit_pose(study.model, o.xyz, o.pixels, start_xyz=study.truth[TYPO])
    assert any("x sigma" in w for w in r.warnings)
    px = o.pixels.copy()
    px[3, 1] = 238
    r2 = fit_pose(study.model, o.xyz, px, start_xyz=study.truth[TYPO])
    assert r2.chi2 < r.chi2 / 5


def test_sensitivity_two_pixel_shift_and_noise(study, fits):
    k = "17jul-0009"
    o, r = study.observations[k], fits[k]
    for shift in ((2.0, 0.0), (0.0, 2.0), (2.0, 2.0)):
        d = shift_test(study.model, o.xyz, o.pixels, shift, start_xyz=r.params[:3])
        assert np.all(np.abs(d[:3]) < 0.02)  # the study: under 0.02 m
        assert np.any(np.abs(d[3:]) > 1e-3)  # the shift goes into the attitude
    lin = pixel_sensitivity(study.model, o.xyz, o.pixels, r.params, sigma_px=1.0)
    mc = monte_carlo(study.model, o.xyz, o.pixels, sigma_px=1.0, n=150, start=r.params)
    np.testing.assert_allclose(mc["std"], lin["std"], rtol=0.3)
    sc = scale_sensitivity(study.model, o.xyz, o.pixels, eps=0.02, start=r.params)
    assert 0.08 < sc[0] < 0.15  # angles 2 % too big -> target looks nearer: X up by ~2 % of 5.3 m


def test_covariance_of_17jul_0013_like_mfitvids(study):
    """Mfitvid's printed covariance eigenvalues for 17jul-0013 (the thesis' Mfitvid output) against
    camchar's fit of the same image with the same sigma: each within a factor of 2, and the
    Y-yaw correlation near the study's -0.997 (camchar: -0.976). The study's curvature matrix
    is not comparable element by element (its parameter scaling is not documented)."""
    k = "17jul-0013"
    o = study.observations[k]
    r = fit_pose(study.model, o.xyz, o.pixels, start_xyz=study.truth[k])
    printed = np.sort([0.046283, 0.023172, 0.038283, 0.000555, 0.000003, 0.000003])[::-1]
    ours = np.sort(np.linalg.eigvalsh(r.covariance))[::-1]
    ratio = ours / printed
    print("\ncovariance eigenvalues camchar / Mfitvid:", np.round(ratio, 2))
    assert np.all((ratio > 0.5) & (ratio < 2.0))
    assert -1.0 < r.correlation[1, 3] < -0.95
