"""Fitting OpenCV-family lens models to the rays of another central model (imagecal -> OpenCV)."""

from importlib import resources

import numpy as np
import pytest

from camchar.calib import OpenCVFisheye, PinholeBrown, PolyAngle
from camchar.calib.diagnostics import projection_diff
from camchar.calib.formats import read_model
from camchar.calib.formats.imagecal import fit_polyangle
from camchar.calib.rayfit import (
    PINHOLE_MAX_THETA_DEG,
    fit_central_model,
    fit_for_format,
    fit_to_rays,
    ray_fit_error,
    sample_rays,
)
from camchar.errors import InputError
from camchar.synth.cameras import preset_camera

STUDY = resources.files("camchar.pose") / "data" / "yellow_dot_first_order.imagecal.txt"
TRUE = PinholeBrown((768, 576), 520.0, 515.0, 380.2, 290.7, k1=-0.25, k2=0.07, k3=-0.008)


def test_exact_model_recovered_from_its_own_rays():
    px, rays = sample_rays(TRUE, 16.0)
    fit = fit_to_rays("pinhole-brown", px, rays, PinholeBrown((768, 576), 450.0, 450.0, 383.5, 287.5))
    assert np.allclose(fit.params, TRUE.params, atol=1e-7)
    assert ray_fit_error(fit, px, rays)["max_px"] < 1e-6


def test_study_file_to_opencv():
    study = read_model(STUDY)  # first order: 2.2e-3 rad/px across, 2.3e-3 down, origin (383.5, 287.5)
    cam, err = fit_central_model(study, "pinhole-brown", step_px=16.0)
    # least squares over the whole image: near 1 / ifov; the first-order angle model is not a
    # radial lens (rows are cones of constant inclination), so the fit trades some focal length
    # for the corners (measured fx 477, fy 415: 5 % from the axis values)
    assert cam.param("fx") == pytest.approx(1 / 2.2e-3, rel=0.06)
    assert cam.param("fy") == pytest.approx(1 / 2.3e-3, rel=0.06)
    assert (cam.param("cx"), cam.param("cy")) == pytest.approx((383.5, 287.5), abs=0.05)
    assert 20 < err["max_px"] < 60 and 5 < err["rms_px"] < 20 and err["n_failed"] == 0
    # the error is honest: it is the distance of the study's own rays, through the fitted model
    px, rays = sample_rays(study, 24.0)
    assert ray_fit_error(cam, px, rays)["max_px"] <= err["max_px"] + 1e-9
    # the corners dominate: within 100 px of the centre the error is a fraction of the largest
    centre = np.linalg.norm(px - [383.5, 287.5], axis=1) < 100
    assert np.linalg.norm(cam.project(rays[centre]) - px[centre], axis=1).max() < err["max_px"] / 4
    # with the axis held, the first-order scale is kept exactly
    held, err_h = fit_central_model(study, "pinhole-brown", step_px=16.0, hold_axis=True)
    assert held.param("fx") == pytest.approx(1 / 2.2e-3, rel=1e-6)
    assert held.param("fy") == pytest.approx(1 / 2.3e-3, rel=1e-6)
    assert err_h["held"] == ["fx", "fy", "cx", "cy"] and err_h["max_px"] > err["max_px"]


@pytest.mark.parametrize("order, fx_tol", [(7, 0.5), (5, 1.5)])
def test_round_trip_opencv_imagecal_opencv(order, fx_tol):
    poly, e_poly = fit_polyangle(TRUE, order=order, step_px=4.0)
    cam, e_fit = fit_central_model(poly, "pinhole-brown", step_px=8.0)
    assert cam.name == "pinhole-brown"
    # The recovered model can be no closer to the truth than the imagecal file is: its distance
    # from the truth is bounded (triangle inequality) by the polynomial's own approximation error
    # plus the error of the fit back (measured, order 7: 0.55 + 0.24 px max; found 0.32 px).
    d = projection_diff(TRUE, cam, step_px=8, rotate=False)
    assert d["max_px"] <= e_poly["max_px"] + e_fit["max_px"]
    assert d["rms_px"] <= e_poly["rms_px"] + e_fit["rms_px"]
    # fx, fy: an error df moves the image edge (normalised |x| ~ 0.7) by ~0.7 df, so a focal
    # length off by more than the polynomial's edge error would show in the projection above
    # (measured: 0.09 px at order 7, 0.63 px at order 5)
    assert abs(cam.param("fx") - 520.0) < fx_tol and abs(cam.param("fy") - 515.0) < fx_tol
    # the principal point is the polynomial's origin, which fit_polyangle puts on the axis
    assert (cam.param("cx"), cam.param("cy")) == pytest.approx((380.2, 290.7), abs=0.05)
    if order == 7:
        assert d["max_px"] < 0.5 and d["rms_px"] < 0.05


def test_auto_picks_fisheye_for_wide_lenses_and_recovers_kb_exactly():
    kb = preset_camera("fisheye150")  # a Kannala-Brandt lens: OpenCV's fisheye model holds it exactly
    cam, err = fit_central_model(kb, "auto", step_px=16.0)
    assert err["target_model"] == "opencv-fisheye" and isinstance(cam, OpenCVFisheye)
    assert np.allclose(cam.params, kb.params, atol=1e-7) and err["max_px"] < 1e-6
    assert err["candidates"]["pinhole-brown"]["max_px"] > 10  # a pinhole cannot hold 75 deg corners
    # beyond the pinhole limit only the fisheye model is tried (the circular 185-degree lens)
    cam, err = fit_central_model(preset_camera("fisheye185"), "auto", step_px=16.0)
    assert list(err["candidates"]) == ["opencv-fisheye"] and err["field_half_angle_deg"] > PINHOLE_MAX_THETA_DEG
    assert err["max_px"] < 1e-6 and np.allclose(cam.params[4:], 0.0, atol=1e-9)  # equidistant: k = 0
    with pytest.raises(InputError, match="pinhole model"):
        fit_central_model(preset_camera("fisheye185"), "pinhole-brown", step_px=16.0)


def test_format_candidates():
    study = PolyAngle.first_order((768, 576), 2.2e-3, 2.3e-3)
    with pytest.raises(InputError, match="mrcal cannot hold"):
        fit_for_format(study, "mrcal", kind="opencv-fisheye")
    with pytest.raises(InputError, match="no lens model is fitted"):
        fit_for_format(study, "json")
    with pytest.raises(InputError, match="unknown target"):
        fit_central_model(study, "kb9")
