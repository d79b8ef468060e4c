"""Projection uncertainty (camchar.calib.uncertainty): against finite differences, the fits'
own covariance, mrcal's implementation and Monte-Carlo scatter on synthetic data with truth."""

from __future__ import annotations

import json

import numpy as np
import pytest

from camchar.calib import OpenCVFisheye, PinholeBrown
from camchar.calib.bundle import synthetic_data
from camchar.calib.calibrate import calibrate
from camchar.calib.geometry import rotation_matrix
from camchar.calib.uncertainty import (
    _dq_db, projection_uncertainty, state_covariance, uncertainty_map, uncertainty_summary, working_distance)
from camchar.errors import InputError

from synthcal import BOARD, make_data, random_poses

CAM = PinholeBrown((640, 480), fx=500.0, fy=502.0, cx=321.0, cy=238.0, k1=-0.2, k2=0.05)


def _corners(cam):
    w, h = cam.image_size
    return np.array([[(w - 1) / 2, (h - 1) / 2], [0, 0], [w - 1, 0], [0, h - 1], [w - 1, h - 1]], float)


@pytest.fixture(scope="module")
def fits():
    data, _ = make_data(CAM, 10, 0.3, seed=3)
    data.meta["board"] = BOARD
    return calibrate(data, ["heikkila", "poly3"], cross_validate=False).fits


def _mean_frames(fit, x, p_cam, at_inf):
    """The mean-frames reprojection with the state perturbed to ``x`` (free intrinsics, poses)."""
    free = fit.free
    nf = int(free.sum())
    par = fit.model.params.copy()
    par[free] = x[:nf]
    m1 = fit.model.with_params(par)
    P0, P1 = np.asarray(fit.rt_cam_board), x[nf:].reshape(-1, 6)
    R0, R1 = rotation_matrix(P0[:, :3]), rotation_matrix(P1[:, :3])
    rel = p_cam[None, :] - (0.0 if at_inf else P0[:, 3:])
    pf = np.einsum("vji,vj->vi", R0, rel)
    p1 = np.einsum("vij,vj->vi", R1, pf) + (0.0 if at_inf else P1[:, 3:])
    return m1.project(p1.mean(axis=0)[None])[0]


@pytest.mark.parametrize("name", ["heikkila", "poly3"])
@pytest.mark.parametrize("distance_m", [0.4, np.inf])
def test_sensitivity_matches_finite_differences(fits, name, distance_m):
    fit = fits[name]
    q = np.array([[40.0, 30.0], [500.0, 300.0]])
    G, ok = _dq_db(fit, q, distance_m)
    assert ok.all()
    x0 = np.r_[fit.model.params[fit.free], np.asarray(fit.rt_cam_board).ravel()]
    for i, qi in enumerate(q):
        ray = fit.model.unproject(qi[None])[0]
        p = ray if not np.isfinite(distance_m) else ray * distance_m
        num = np.empty((2, x0.size))
        for j in range(x0.size):
            g = np.abs(G[i, :, j]).max()
            h = 1e-3 / g if g > 1e-9 else 1e-6  # a step that moves the pixel by about 1e-3 px
            a, b = x0.copy(), x0.copy()
            a[j] += h
            b[j] -= h
            num[:, j] = (_mean_frames(fit, a, p, not np.isfinite(distance_m))
                         - _mean_frames(fit, b, p, not np.isfinite(distance_m))) / (2 * h)
        scale = np.abs(num).max()
        assert np.abs(G[i] - num).max() < 1e-4 * scale


@pytest.mark.parametrize("name", ["heikkila", "poly3"])
def test_intrinsics_block_is_the_fits_covariance(fits, name):
    fit = fits[name]
    C = state_covariance(fit)
    nf = int(fit.free.sum())
    ref = fit.cov[np.ix_(fit.free, fit.free)]
    assert C.shape == (nf + 6 * fit.data.n_views,) * 2
    assert np.allclose(C[:nf, :nf], ref, rtol=1e-6, atol=0)


def test_summary_layout_and_values(fits):
    fit = fits["heikkila"]
    s = uncertainty_summary(fit)
    json.dumps(s, allow_nan=False)
    assert s["what"] == "worstdirection-stdev" and s["distance_source"] == "median board distance"
    assert s["distance_m"] == pytest.approx(working_distance(fit))
    sd_near = projection_uncertainty(fit, _corners(CAM))
    sd_far = projection_uncertainty(fit, _corners(CAM), distance_m=np.inf)
    for key, sd in (("at_distance", sd_near), ("at_infinity", sd_far)):
        at = s[key]
        got = [at["centre_px"]] + [at["corners_px"][k]
                                   for k in ("top_left", "top_right", "bottom_left", "bottom_right")]
        assert np.allclose(got, sd, rtol=1e-9)
        assert at["corner_max_px"] == pytest.approx(max(got[1:]))
        assert at["centre_px"] < at["corner_max_px"]  # the boards cover the centre best
    given = uncertainty_summary(fit, distance_m=2.0)
    assert given["distance_m"] == 2.0 and given["distance_source"] == "given"


def test_working_distance_is_the_median_board_distance():
    poses = random_poses(5, seed=2)
    data = synthetic_data(CAM, BOARD, poses)
    fit = calibrate(data, ["heikkila"], cross_validate=False).fits["heikkila"]
    c = BOARD.object_points().mean(axis=0)
    ranges = np.linalg.norm((rotation_matrix(poses[:, :3]) @ c) + poses[:, 3:], axis=1)
    assert working_distance(fit) == pytest.approx(np.median(ranges), rel=1e-3)


def test_covariance_and_worst_direction(fits):
    fit = fits["poly3"]
    sd, cov = projection_uncertainty(fit, _corners(CAM).reshape(5, 1, 2), return_covariance=True)
    assert sd.shape == (5, 1) and cov.shape == (5, 1, 2, 2)
    assert np.allclose(cov, np.swapaxes(cov, -1, -2))
    assert np.allclose(sd, np.sqrt(np.linalg.eigvalsh(cov)[..., -1]))


def test_map_and_invalid_pixels_are_nan(fits):
    fit = fits["heikkila"]
    u = uncertainty_map(fit, grid=(9, 7), distance_m=0.5)
    assert u["stdev_px"].shape == (7, 9) and u["distance_m"] == 0.5
    assert np.all(np.isfinite(u["stdev_px"]))
    assert u["stdev_px"][-1, -1] == pytest.approx(float(projection_uncertainty(fit, [[639.0, 479.0]], 0.5)[0]))
    with pytest.raises(InputError):
        projection_uncertainty(fit, [[1.0, 2.0]], distance_m=-1.0)


def test_fisheye_beyond_its_field_is_nan():
    """Pixels where the model has no ray (this fisheye's theta_d(theta) peaks at about 670 px)."""
    from camchar.calib.heikkila1997 import Fitted

    cam = OpenCVFisheye((800, 600), fx=330.0, fy=330.0, cx=401.0, cy=298.0, k1=0.03, k2=-0.01)
    poses = random_poses(8, seed=4, spread=(0.3, 0.2))
    data = synthetic_data(cam, BOARD, poses, noise_px=0.2, seed=4)
    fit = Fitted(cam, poses, data, "pixel", np.ones(8, bool))
    q = np.array([[401.0 + 1000.0, 298.0], [401.0 + 600.0, 298.0], [401.0, 298.0]])
    sd = projection_uncertainty(fit, q, distance_m=np.inf)
    assert np.isnan(sd[0]) and np.all(np.isfinite(sd[1:])) and sd[2] < sd[1]


def _mrcal_check(name, n_views):
    mrcal = pytest.importorskip("mrcal")
    from camchar.calib.uncertainty import _mrcal_inputs

    data, _ = make_data(CAM, n_views, 0.3, seed=5)
    data.meta["board"] = BOARD
    fit = calibrate(data, [name], cross_validate=False).fits[name]
    cm = mrcal.cameramodel(optimization_inputs=_mrcal_inputs(fit), icam_intrinsics=0)
    q = _corners(CAM)
    v = fit.model.unproject(q)
    d = working_distance(fit)
    for dist in (d, np.inf):
        ours = projection_uncertainty(fit, q, distance_m=dist)
        p = v if not np.isfinite(dist) else v * dist
        theirs = mrcal.projection_uncertainty(p, model=cm, atinfinity=not np.isfinite(dist),
                                              what="worstdirection-stdev")
        assert np.all(np.abs(ours / theirs - 1) < 0.10), (dist, ours, theirs)


def test_matches_mrcal_opencv8():
    _mrcal_check("mrcal-opencv8", 8)


@pytest.mark.slow
def test_matches_mrcal_splined():
    _mrcal_check("mrcal-splined", 10)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["heikkila", "poly3"])
def test_monte_carlo_scatter(name):
    """Refit noisy copies of the same views: the predicted 1-sigma holds the reprojection
    scatter of fixed points (a small run: 30 trials, 35 %; the benchmark runs 100 trials, 20 %)."""
    poses = random_poses(12, seed=8)
    names = [f"v{i}" for i in range(12)]
    q = _corners(CAM)
    d = 0.35
    v = CAM.unproject(q) * d
    R0 = rotation_matrix(poses[:, :3])
    pf = np.einsum("vji,nvj->nvi", R0, v[:, None, :] - poses[None, :, 3:])
    got, pred = [], []
    for t in range(30):
        data = synthetic_data(CAM, BOARD, poses, noise_px=0.3, seed=50 + t, names=names)
        fit = calibrate(data, [name], cross_validate=False).fits[name]
        assert fit.data.view_names == names
        P1 = np.asarray(fit.rt_cam_board)
        p1 = np.einsum("vij,nvj->nvi", rotation_matrix(P1[:, :3]), pf) + P1[None, :, 3:]
        got.append(fit.model.project(p1.mean(axis=1)))
        pred.append(projection_uncertainty(fit, q, distance_m=d, return_covariance=True)[1])
    x = np.array(got)
    emp = np.array([np.sqrt(np.linalg.eigvalsh(np.cov(x[:, i].T))[-1]) for i in range(len(q))])
    prd = np.sqrt(np.linalg.eigvalsh(np.mean(pred, axis=0))[:, -1])
    assert np.all(np.abs(prd / emp - 1) < 0.35), (prd, emp)
