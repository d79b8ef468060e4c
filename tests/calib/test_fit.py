"""Calibration fits recover known cameras from synthetic observations; uncertainties are honest."""

import numpy as np
import pytest
from synthcal import BOARD, make_data

from camchar.calib import OpenCVRational, PinholeBrown
from camchar.calib.bundle import covariance, fit_bundle
from camchar.calib.calibrate import calibrate
from camchar.calib.fisheye import OpenCVFisheye
from camchar.calib.geometry import rotation_matrix, transform_jacobian
from camchar.calib.heikkila1997 import HEIKKILA_FREE, calibrate_heikkila1997
from camchar.calib.opencv_fits import fit_opencv
from camchar.calib.polyfit import fit_polyangle

HEIK_CAM = PinholeBrown((768, 576), fx=420.0, fy=424.0, cx=380.0, cy=291.0, k1=-0.28, k2=0.08, p1=8e-4, p2=-6e-4)


def _within(est, truth, sd, k=4.0):
    z = np.abs(est - truth) / sd
    assert np.all(z < k), f"z-scores {np.round(z, 2)}"


def test_pose_jacobian_matches_finite_differences():
    rng = np.random.default_rng(0)
    poses = np.c_[rng.normal(0, 1.0, (3, 3)), rng.normal(0, 1, (3, 3))]
    view = np.repeat(np.arange(3), 4)
    pts = rng.normal(0, 1, (12, 3))
    _, d = transform_jacobian(poses, view, pts)
    for j in range(6):
        a, b = poses.copy(), poses.copy()
        a[:, j] += 1e-6
        b[:, j] -= 1e-6
        fa = (rotation_matrix(a[:, :3])[view] @ pts[:, :, None])[:, :, 0] + a[view, 3:]
        fb = (rotation_matrix(b[:, :3])[view] @ pts[:, :, None])[:, :, 0] + b[view, 3:]
        np.testing.assert_allclose(d[:, :, j], (fa - fb) / 2e-6, atol=1e-7)


def test_joint_schur_and_sparse_solvers_agree():
    data, poses = make_data(HEIK_CAM, 8, 0.2, seed=3)
    start = HEIK_CAM.with_params(HEIK_CAM.params * [1.02, 1.02, 1, 1, 0, 0, 0, 0, 0])
    a, pa, ia = fit_bundle(start, poses, data, free=HEIKKILA_FREE, method="joint")
    b, pb, ib = fit_bundle(start, poses, data, free=HEIKKILA_FREE, method="schur")
    c, pc, ic = fit_bundle(start, poses, data, free=HEIKKILA_FREE, method="sparse")
    assert (ia["method"], ia["status"]) == ("joint", 1)
    assert ia["cost"] == pytest.approx(ib["cost"], rel=1e-9)
    assert ib["cost"] == pytest.approx(ic["cost"], rel=1e-7)
    cov, _, _ = covariance(a, pa, data, "pixel", HEIKKILA_FREE)
    sd = np.sqrt(np.diag(cov))[:8]
    assert np.all(np.abs(a.params[:8] - b.params[:8]) < 1e-3 * sd)
    assert np.all(np.abs(b.params[:8] - c.params[:8]) < 0.02 * sd)
    np.testing.assert_allclose(pa, pb, atol=1e-7)


def test_joint_solver_on_angle_residuals_of_a_lens_outside_the_family():
    """A polynomial angle model fitted to an equisolid 150 deg lens: the joint LM reaches the
    optimum the variable-projection solver finds."""
    from camchar.synth.lenses import RadialLens

    lens = RadialLens((800, 600), "equisolid", 260.0, 261.0, 404.0, 297.0)
    data, poses = make_data(lens, 10, 0.2, seed=4)
    heik = calibrate_heikkila1997(data)
    a = fit_polyangle(data, 3, start=(heik.model, heik.rt_cam_board))
    sa = a.extra["solver"]
    assert sa["method"] == "joint" and sa["status"] == 1
    seed_model = a.model.with_params(a.model.params * 1.01)
    b, pb, ib = fit_bundle(seed_model, a.rt_cam_board, data, "angle", a.free, method="schur")
    assert sa["cost"] == pytest.approx(ib["cost"], rel=1e-6)


def test_joint_solver_hands_over_when_its_steps_keep_failing(monkeypatch):
    """Steps that never lower the cost (here every step 1000 times too long) make the damping
    run away; the fit then goes on with variable projection and still reaches the optimum."""
    import camchar.calib.bundle as B

    data, poses = make_data(HEIK_CAM, 8, 0.2, seed=3)
    start = HEIK_CAM.with_params(HEIK_CAM.params * [1.05, 1.05, 1, 1, 0, 0, 0, 0, 0])
    _, _, iref = fit_bundle(start, poses, data, free=HEIKKILA_FREE)
    true_step = B._damped_step

    def too_long(nb, lam, dp, dc):
        step_p, step_c = true_step(nb, lam, dp, dc)
        return 1e3 * step_p, 1e3 * step_c

    monkeypatch.setattr(B, "_damped_step", too_long)
    m, _, info = B.fit_bundle(start, poses, data, free=HEIKKILA_FREE)
    assert info["method"] == "schur"
    assert info["cost"] == pytest.approx(iref["cost"], rel=1e-5)  # MINPACK stops a little sooner


def test_a_fit_that_runs_out_of_steps_says_so(monkeypatch):
    import camchar.calib.bundle as B

    data, poses = make_data(HEIK_CAM, 8, 0.2, seed=3)
    start = HEIK_CAM.with_params(HEIK_CAM.params * [1.05, 1.05, 1, 1, 0, 0, 0, 0, 0])
    monkeypatch.setattr(B, "LM_MAX_ITERS", 2)
    _, _, info = B.fit_bundle(start, poses, data, free=HEIKKILA_FREE)
    assert (info["method"], info["status"], info["nfev"]) == ("joint", 0, 3)
    fit = calibrate_heikkila1997(data)
    assert fit.extra["solver"]["status"] == 0
    res = calibrate(data, ["heikkila"])
    fr = res.fits["heikkila"]
    assert any("did not converge" in w for w in fr.warnings)
    assert fr.cv_rms_px is None and fr.cv_folds == 0  # its folds would not converge either


def test_heikkila_recovers_truth_within_its_uncertainty():
    data, _ = make_data(HEIK_CAM, 20, 0.2, seed=1)
    fit = calibrate_heikkila1997(data)
    cov, s2, _ = covariance(fit.model, fit.rt_cam_board, fit.data, "pixel", fit.free)
    sd = np.sqrt(np.diag(cov))[:8]
    _within(fit.model.params[:8], HEIK_CAM.params[:8], sd)
    assert np.sqrt(s2) == pytest.approx(0.2, rel=0.1)  # residual at the noise floor
    assert fit.extra["start"]["method"] == "zhang"
    # the eight-parameter inverse is approximate: fine for moderate distortion, worse at k1 = -0.28
    assert 0.05 < fit.extra["inverse_model"]["rms_px"] < 1.0
    from camchar.calib.heikkila1997 import fit_inverse_model

    moderate = HEIK_CAM.with_params([420, 424, 380, 291, -0.1, 0.02, 8e-4, -6e-4, 0])
    inv = fit_inverse_model(moderate)
    assert inv["rms_px"] < 0.02 and len(inv["a"]) == 8


def test_heikkila_agrees_with_opencv_same_model():
    import cv2

    data, _ = make_data(HEIK_CAM, 20, 0.2, seed=2)
    fit = calibrate_heikkila1997(data)
    obj = [data.object_points[m].astype(np.float32) for _, m in data.views()]
    img = [data.pixels[m].astype(np.float32) for _, m in data.views()]
    K0 = np.array(fit.extra["start"]["K"])
    _, K, D, _, _ = cv2.calibrateCamera(obj, img, data.image_size, K0, np.zeros(5),
                                        flags=cv2.CALIB_USE_INTRINSIC_GUESS | cv2.CALIB_FIX_K3)
    ours = fit.model.params[:4]
    theirs = np.array([K[0, 0], K[1, 1], K[0, 2], K[1, 2]])
    np.testing.assert_allclose(ours, theirs, rtol=1e-3)  # the target: 0.1 %
    np.testing.assert_allclose(ours, theirs, rtol=1e-5)  # in fact they reach the same minimum


def test_dlt_start_for_a_3d_target():
    rng = np.random.default_rng(5)
    pts = np.c_[rng.uniform(0, 0.3, (40, 2)), rng.uniform(0, 0.1, 40)]
    from camchar.calib.bundle import synthetic_data

    cam = PinholeBrown((640, 480), fx=520.0, fy=520.0, cx=318.0, cy=242.0, k1=-0.05)
    poses = np.array([[0.1, -0.2, 0.05, -0.15, -0.15, 0.9], [-0.2, 0.1, 0.0, -0.15, -0.1, 1.0],
                      [0.05, 0.3, -0.1, -0.1, -0.15, 0.8]])
    data = synthetic_data(cam, pts, poses, noise_px=0.1, seed=1)
    assert not data.planar
    fit = calibrate_heikkila1997(data)
    assert fit.extra["start"]["method"] == "dlt"
    np.testing.assert_allclose(fit.model.params[:4], cam.params[:4], rtol=5e-3)


def test_circle_bias_correction_removes_ellipse_centroid_bias():
    from camchar.calib.bundle import CalibData
    from camchar.calib.heikkila1997 import circle_centre_bias
    from camchar.targets import Board

    board = Board("dots", 7, 5, 0.03, dot_diameter_m=0.02)
    cam = PinholeBrown((768, 576), fx=600.0, fy=600.0, cx=383.5, cy=287.5, k1=-0.15)
    data, poses = make_data(cam, 12, 0.0, seed=4, board=board, dist=(0.2, 0.3))
    bias = circle_centre_bias(cam, poses, data, board.dot_diameter)
    assert np.abs(bias).max() > 0.1  # large dots close up: a visible bias
    # observed centroids = true centres + bias (+ small noise)
    rng = np.random.default_rng(0)
    obs = CalibData(data.image_size, data.view, data.point, data.object_points,
                    data.pixels + bias + rng.normal(0, 0.02, data.pixels.shape), data.view_names, True)
    naive = calibrate_heikkila1997(obs, circular=False)
    obs.meta["board"] = board
    corrected = calibrate_heikkila1997(obs)
    err_naive = np.abs(naive.model.params[:4] - cam.params[:4]).max()
    err_corr = np.abs(corrected.model.params[:4] - cam.params[:4]).max()
    assert err_corr < 0.2 * err_naive and err_corr < 0.15
    assert corrected.extra["circle_bias"]["max_px"] > 0.1


def test_poly3_recovers_angles_and_beats_poly1_tenfold_on_wide_lens():
    from camchar.synth.cameras import preset_camera

    cam = preset_camera("eyecam")
    data, poses = make_data(cam, 20, 0.2, seed=6, dist=(0.18, 0.35), spread=(0.15, 0.12))
    h = calibrate_heikkila1997(data)
    rms = {}
    for order in (1, 3):
        fit = fit_polyangle(data, order, (h.model, h.rt_cam_board))
        grid = cam.pixel_grid(16)
        # angle between true and fitted rays over the image, after the best rotation
        from camchar.calib.diagnostics import projection_diff

        rms[order] = projection_diff(fit.model, cam)["rms_px"]
    assert rms[3] * 10 < rms[1], rms
    assert grid.shape[0] > 1000


@pytest.mark.parametrize("method,truth", [
    ("opencv5", PinholeBrown((640, 480), fx=500.0, fy=502.0, cx=322.0, cy=236.0, k1=-0.2, k2=0.08, p1=1e-3, p2=-5e-4,
                             k3=-0.01)),
    ("opencv8", OpenCVRational((640, 480), fx=500.0, fy=500.0, cx=320.0, cy=240.0, k1=0.3, k2=-0.05, k4=0.6, k5=-0.1)),
    ("fisheye", OpenCVFisheye((1000, 750), fx=330.0, fy=331.0, cx=501.0, cy=372.0, k1=0.02, k2=-0.01, k3=0.003,
                              k4=-0.001)),
])
def test_opencv_fits_recover_truth(method, truth):
    data, poses = make_data(truth, 25, 0.2, seed=7, dist=(0.18, 0.35), spread=(0.15, 0.12))
    h = calibrate_heikkila1997(data)
    fit = fit_opencv(data, method, (h.model, h.rt_cam_board))
    cov, s2, _ = covariance(fit.model, fit.rt_cam_board, fit.data, "pixel", fit.free)
    sd = np.sqrt(np.diag(cov))
    _within(fit.model.params[:4], truth.params[:4], sd[:4], k=5.0)
    assert np.sqrt(s2) == pytest.approx(0.2, rel=0.15)
    # projections agree with the truth where there were observations
    from camchar.calib.diagnostics import projection_diff

    assert projection_diff(fit.model, truth, observed=data.pixels)["rms_observed_px"] < 0.6


def test_uncertainty_is_honest_monte_carlo():
    # 12 trials: the focal length and principal point errors, scaled by their reported sigma,
    # must have a spread near 1 (not several times larger or smaller).
    z = []
    for trial in range(12):
        data, _ = make_data(HEIK_CAM, 10, 0.3, seed=100 + trial)
        fit = calibrate_heikkila1997(data)
        cov, _, _ = covariance(fit.model, fit.rt_cam_board, fit.data, "pixel", fit.free)
        z.append((fit.model.params[:4] - HEIK_CAM.params[:4]) / np.sqrt(np.diag(cov))[:4])
    z = np.array(z)
    rms_z = np.sqrt(np.mean(z**2))
    assert 0.6 < rms_z < 1.5, rms_z
    assert np.mean(np.abs(z) < 3) > 0.95


def test_calibrate_reports_outliers_and_warnings():
    data, _ = make_data(HEIK_CAM, 10, 0.2, seed=9)
    data.pixels[5] += [8.0, -6.0]  # one gross mis-detection
    res = calibrate(data, ["heikkila", "poly3"], cross_validate=False)
    h = res.fits["heikkila"]
    assert len(h.outliers) == 1 and h.outliers[0]["point"] == int(data.point[5])
    assert "robust sigma" in h.outliers[0]["reason"]
    assert h.rms_per_coordinate_px == pytest.approx(0.2, rel=0.15)
    assert h.rms_per_point_px == pytest.approx(np.sqrt(2) * h.rms_per_coordinate_px)
    d = res.to_dict()
    assert d["data"]["n_outliers"] == 1 and d["models"]["poly3"]["rms_angle_rad"] > 0


def test_fronto_parallel_boards_warn_about_focal_distance_tradeoff():
    data, _ = make_data(HEIK_CAM, 8, 0.2, seed=11, tilt=0.03)
    res = calibrate(data, ["heikkila"], cross_validate=False)
    w = " ".join(res.fits["heikkila"].warnings)
    assert "fronto-parallel" in w


def test_cross_validation_and_model_diff():
    data, _ = make_data(HEIK_CAM, 10, 0.2, seed=12)
    res = calibrate(data, ["heikkila", "poly1", "opencv5"])
    h = res.fits["heikkila"]
    assert h.cv_folds == 5 and h.cv_rms_px == pytest.approx(h.rms_per_point_px, rel=0.3)
    # poly1 cannot hold this distortion: it differs from heikkila by pixels, opencv5 does not
    rows = {r["model"]: r for r in res.comparison}
    obs = rows["heikkila"]["max_diff_observed_px"]
    assert obs["poly1"] > 2.0 and obs["opencv5"] < 0.5 and obs["poly1"] > 10 * obs["opencv5"]
    # outside the observed area opencv5's k3 extrapolates: the whole-image figure shows it
    assert rows["heikkila"]["max_diff_px"]["opencv5"] > obs["opencv5"]
    assert res.fits["poly1"].cv_rms_px > 3 * h.cv_rms_px
    assert res.recommended["model"] in ("heikkila", "opencv5")


def test_heikkila_reaches_the_optimum_on_close_wide_angle_views():
    # Regression: close boards seen through a 92-degree lens once left the variable-projection
    # solver 3.7 px short of the optimum (poses not converged inside each evaluation).
    from synthcal import random_poses

    from camchar.calib.bundle import synthetic_data
    from camchar.synth import preset_camera

    cam = preset_camera("eyecam")
    from camchar.calib.inputs import screen_views

    data, _ = screen_views(synthetic_data(cam, BOARD, random_poses(25, seed=11, dist=(0.15, 0.32), spread=(0.2, 0.15))))
    assert data.n_views >= 10
    fit = calibrate_heikkila1997(data)
    np.testing.assert_allclose(fit.model.params[:6], cam.params[:6], rtol=1e-6, atol=1e-8)


def test_warm_cross_validation_matches_cold_refits():
    # leave-views-out refits started at the full optimum reach the same optimum as the
    # registry's cold fits of each subset (the cross-validation error agrees)
    import numpy as np

    from camchar.calib import PinholeBrown
    from camchar.calib.bundle import synthetic_data
    from camchar.calib.calibrate import _cross_validate, _fitter, _residuals, calibrate
    from camchar.calib.bundle import fit_poses
    from camchar.calib.heikkila1997 import Fitted
    from camchar.targets import Board

    cam = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=321.0, cy=238.0, k1=-0.2, k2=0.05)
    rng = np.random.default_rng(4)
    poses = np.array([[*rng.normal(0, 0.35, 3), -0.1, -0.07, rng.uniform(0.35, 0.6)] for _ in range(12)])
    data = synthetic_data(cam, Board("chessboard", 9, 6, 0.026), poses, noise_px=0.2, seed=3)
    res = calibrate(data, ["heikkila", "poly3"], cross_validate=False)
    for name in ("heikkila", "poly3"):
        fr = res.fits[name]
        f = Fitted(fr.model, fr.rt_cam_board, fr.data, fr.kind, fr.free)
        warm, n = _cross_validate(name, f, {})
        assert n == 5
        # cold: the registry fit of each training subset from the Heikkilä start
        V, errs = f.data.n_views, []
        for k in range(5):
            test = np.arange(V)[k::5]
            train = np.setdiff1d(np.arange(V), test)
            dtr = f.data.subset_views(train)
            h = res.fits["heikkila"]
            ft = _fitter(name)(dtr, (h.model, h.rt_cam_board[train]), {})
            dte = f.data.subset_views(test)
            held = Fitted(ft.model, fit_poses(ft.model, f.rt_cam_board[test], dte, ft.kind), dte, ft.kind, ft.free)
            errs.append(np.sum(_residuals(held)[0] ** 2, axis=1))
        cold = float(np.sqrt(np.mean(np.concatenate(errs))))
        assert abs(warm - cold) < 1e-3 * cold, (name, warm, cold)


def test_refit_subsets_one_step_and_fallback():
    # from the full optimum one step reaches each subset's optimum; from a poor start the
    # gain-ratio check rejects the step and the subset is refitted: both match fit_bundle
    import numpy as np

    from camchar.calib import PinholeBrown
    from camchar.calib.bundle import fit_bundle, fit_poses, refit_subsets, residuals, synthetic_data
    from camchar.calib.calibrate import calibrate
    from camchar.targets import Board

    cam = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=321.0, cy=238.0, k1=-0.2, k2=0.05)
    rng = np.random.default_rng(8)
    poses = np.array([[*rng.normal(0, 0.35, 3), -0.1, -0.07, rng.uniform(0.35, 0.6)] for _ in range(10)])
    data = synthetic_data(cam, Board("chessboard", 9, 6, 0.026), poses, noise_px=0.2, seed=2)
    fr = calibrate(data, ["opencv5"], cross_validate=False).fits["opencv5"]
    sub = [np.arange(0, 8), np.arange(2, 10)]
    sd = np.sqrt(np.diag(fr.cov))[fr.free]
    for start, want in ((fr.model, "one-step"), (fr.model.with_params(fr.model.params * [1.03, 1.03, 1, 1, 0.5, 0.5,
                                                                                       1, 1, 1]), "refit")):
        held = [np.setdiff1d(np.arange(10), s) for s in sub]
        out = refit_subsets(start, fr.rt_cam_board, fr.data, "pixel", fr.free, sub, held_out=held)
        for (m, how, test_poses), s, t in zip(out, sub, held):
            assert how == want
            ref, _, _ = fit_bundle(fr.model, fr.rt_cam_board[s], fr.data.subset_views(s), "pixel", fr.free)
            # within a fifth of a standard deviation of the subset's optimum (one step is not
            # iterated to convergence; a refit is)
            assert np.all(np.abs(m.params - ref.params)[fr.free] < (0.2 if how == "one-step" else 1e-3) * sd)
            # the held-out views' poses: those fit_poses finds for that model from the full fit's
            dt = fr.data.subset_views(t)
            want_poses = fit_poses(m, fr.rt_cam_board[t], dt, "pixel")
            np.testing.assert_allclose(test_poses, want_poses, atol=1e-7)
            assert np.sum(residuals(m, test_poses, dt) ** 2) <= np.sum(residuals(m, want_poses, dt) ** 2) * (1 + 1e-9)


def test_a_model_whose_solver_fails_is_left_out_and_the_others_go_on(monkeypatch):
    import cv2

    import camchar.calib.calibrate as cc

    def broken(*a, **k):
        raise cv2.error("calibrateCamera: simulated failure")

    monkeypatch.setitem(cc.FITS, "opencv5", broken)
    data = make_data(HEIK_CAM, 8, 0.2, seed=4)[0]
    res = calibrate(data, ["heikkila", "opencv5", "poly3"], cross_validate=True)
    assert sorted(res.fits) == ["heikkila", "poly3"]
    assert any(w.startswith("opencv5: not fitted: error") and "simulated failure" in w for w in res.warnings)
    assert res.fits["poly3"].cv_rms_px is not None


def test_fisheye_fit_is_cv2_fisheye_calibrates_optimum_and_recovers_truth():
    """camchar's bundle fit of OpenCV's fisheye model against cv2.fisheye.calibrate (an
    independent implementation) on a 150 deg Kannala-Brandt lens, both from Heikkilä's start."""
    from camchar.calib.fisheye import fit_fisheye

    lens = OpenCVFisheye((1000, 750), fx=420.0, fy=421.0, cx=503.0, cy=371.0, k1=0.03, k2=-0.01, k3=0.002)
    data, _ = make_data(lens, 14, 0.2, seed=6)
    heik = calibrate_heikkila1997(data)
    ours = fit_fisheye(data, (heik.model, heik.rt_cam_board))
    theirs = fit_opencv(data, "fisheye", (heik.model, heik.rt_cam_board))
    assert ours.extra["solver"]["status"] == 1
    np.testing.assert_allclose(ours.model.params[:4], theirs.model.params[:4], rtol=1e-6)
    np.testing.assert_allclose(ours.model.params[4:], theirs.model.params[4:], atol=1e-5)
    cov, _, _ = covariance(ours.model, ours.rt_cam_board, data, "pixel", ours.free)
    _within(ours.model.params, lens.params, np.sqrt(np.diag(cov)))


def test_first_order_angle_fit_holds_its_scale(monkeypatch):
    """Raw angle residuals fall with the model's scale, so a fit to them trades pixel error for
    a smaller angle per pixel and farther boards (on the real rosi, jevois and fish_1 sets it
    slid all the way: boards kilometres away). In units of the central angle per pixel the
    first-order fit of a 146 deg lens keeps a lower pixel error and nearer boards."""
    from synthcal import wide_poses

    from camchar.calib.bundle import synthetic_data
    from camchar.calib.polyangle import PolyAngle

    lens = OpenCVFisheye((1000, 750), fx=480.0, fy=480.0, cx=502.0, cy=371.0, k1=0.02, k2=-0.005)
    poses = wide_poses(16, seed=2, max_angle_deg=65)
    data = synthetic_data(lens, BOARD, poses, noise_px=0.1, seed=5)
    fit = calibrate(data, ["poly1"], cross_validate=False).fits["poly1"]
    assert fit.extra["solver"]["status"] == 1
    monkeypatch.setattr(PolyAngle, "central_ifov", lambda self: (1.0, np.zeros(self.params.size)))
    raw = calibrate(data, ["poly1"], cross_validate=False).fits["poly1"]
    assert fit.rms_per_point_px < 0.97 * raw.rms_per_point_px
    assert fit.model.params[0] > 1.05 * raw.model.params[0]
    assert np.median(fit.rt_cam_board[:, 5]) < np.median(raw.rt_cam_board[:, 5])
