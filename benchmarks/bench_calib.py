"""Calibration benchmark: uncertainty honesty, accuracy against OpenCV, polynomial orders, speed.

Prints figures; exits 0. Runs in well under 2 minutes on one core.

    .venv/bin/python benchmarks/bench_calib.py [--quick]
"""

from __future__ import annotations

import sys
import time

import cv2
import numpy as np

from camchar.calib import PinholeBrown
from camchar.calib.bundle import covariance, synthetic_data
from camchar.calib.diagnostics import projection_diff
from camchar.calib.heikkila1997 import calibrate_heikkila1997, closed_form_start
from camchar.calib.inputs import screen_views
from camchar.calib.polyfit import fit_polyangle
from camchar.synth.poses import random_rt_cam_board
from camchar.targets import Board

BOARD = Board("chessboard", 9, 6, 0.026)
QUICK = "--quick" in sys.argv


def eyecam():
    try:
        from camchar.synth.cameras import preset_camera

        return preset_camera("eyecam")
    except Exception:  # noqa: BLE001 - fall back to an equivalent camera
        return PinholeBrown((768, 576), fx=609.6, fy=609.6, cx=383.5, cy=287.5, k1=-0.32, k2=0.09)


ORDINARY = PinholeBrown((640, 480), fx=520.0, fy=522.0, cx=322.0, cy=236.0, k1=-0.12, k2=0.05, p1=5e-4, p2=-3e-4)


def poses_for(n, seed, dist=(0.18, 0.35), spread=(0.15, 0.12), tilt=0.45):
    """Board poses looking at the board centre from varied tilts, spread over the image."""
    return random_rt_cam_board(BOARD, n, seed, dist_m=dist, spread_m=spread, tilt_rad=tilt)


def cv_lists(data):
    obj = [data.object_points[m].astype(np.float32) for _, m in data.views()]
    img = [data.pixels[m].astype(np.float32) for _, m in data.views()]
    return obj, img


def _fit_heikkila(data, cam):
    fit = calibrate_heikkila1997(data)
    return fit


def _fit_opencv5(data, cam):
    from camchar.calib.opencv_fits import fit_opencv

    h = calibrate_heikkila1997(data)
    return fit_opencv(data, "opencv5", (h.model, h.rt_cam_board))


def _fit_poly3(data, cam):
    h = calibrate_heikkila1997(data)
    return fit_polyangle(data, 3, (h.model, h.rt_cam_board))


#: model -> fit(data, truth) -> Fitted; the truth camera is in the model's family.
HONESTY_FITS = {"heikkila": _fit_heikkila, "opencv5": _fit_opencv5, "poly3": _fit_poly3}


def poly3_truth(cam):
    """A polynomial-angle camera in the poly3 family (the cubic fitted to ``cam``'s rays), roll gauge el_10 = 0."""
    from camchar.calib.polyfit import poly_from_model

    p = poly_from_model(cam, 3)
    q = p.params.copy()
    q[p.n_terms] = 0.0
    return p.with_params(q)


def honesty(cam, name, trials, views, noise, model="heikkila"):
    """Fraction of free parameters within 3 sigma of truth over Monte-Carlo trials."""
    inside, z_all, rms_ratio = [], [], []
    for t in range(trials):
        data = synthetic_data(cam, BOARD, poses_for(views, 1000 + t), noise_px=noise, seed=t)
        fit = HONESTY_FITS[model](data, cam)
        cov, s2, _ = covariance(fit.model, fit.rt_cam_board, fit.data, fit.kind, fit.free)
        free = fit.free
        z = (fit.model.params[free] - cam.params[free]) / np.sqrt(np.diag(cov))[free]
        z_all.append(z)
        inside.append(np.abs(z) < 3)
        if fit.kind == "pixel":
            rms_ratio.append(np.sqrt(s2) / noise)
    z_all = np.array(z_all)
    frac = np.mean(inside)
    worst = np.mean(np.abs(z_all) < 3, axis=0).min()
    rr = (f", fit RMS / noise floor {np.mean(rms_ratio):.3f} (target 0.9-1.1)" if rms_ratio else
          " (angle residuals: no pixel noise floor)")
    print(f"  {model:8s} on {name:9s} {trials} trials x {views} views, noise {noise} px, {z_all.shape[1]} free "
          f"parameters: within 3 sigma {100 * frac:.1f} % (target >= 95 %; worst parameter {100 * worst:.0f} %), "
          f"RMS(z) {np.sqrt(np.mean(z_all**2)):.2f} (ideal 1){rr}")
    return frac


def poly_analysis(orders=(1, 3, 5, 7), noise=0.2):
    """Polynomial angle models on the eyecam: systematic error with the noise floor removed,
    over the board points, the covered region and the whole image; the basis' own limit."""
    from camchar.calib.calibrate import _residuals
    from camchar.calib.formats.imagecal import fit_polyangle as approximate

    cam = eyecam()
    print("== Polynomial angle models on the eyecam (768x576, 92 deg diagonal, k1 -0.32 k2 0.09), 25 views")
    print("  (a) the basis' own limit: least-squares angle polynomial of the TRUE camera over the whole image")
    for o in orders:
        _, e = approximate(cam, o, step_px=8)
        print(f"      order {o}: RMS {e['rms_px']:.3f} px, max {e['max_px']:.2f} px")
    poses = poses_for(25, 11, dist=(0.15, 0.32), spread=(0.2, 0.15))
    out = {}
    for nz in (0.0, noise):
        data, _ = screen_views(synthetic_data(cam, BOARD, poses, noise_px=nz, seed=5))
        h = calibrate_heikkila1997(data)
        reach = np.max(np.linalg.norm(data.pixels - [383.5, 287.5], axis=1)) / np.hypot(383.5, 287.5)
        label = "noise-free points (systematic error only)" if nz == 0 else f"{nz} px noise per coordinate"
        print(f"  (b) calibrated on {label}; observations reach {100 * reach:.0f} % of the centre-corner radius")
        for o in orders:
            t0 = time.perf_counter()
            fit = fit_polyangle(data, o, (h.model, h.rt_cam_board))
            dt = time.perf_counter() - t0
            rpx, _ = _residuals(fit)
            m, n = rpx.size, int(fit.free.sum()) + 6 * data.n_views
            board = float(np.sqrt(np.mean(np.sum(rpx**2, axis=1))))
            floor = nz * np.sqrt(2 * (m - n) / m)  # expected per-point RMS of pure noise after the fit
            syst = float(np.sqrt(max(board**2 - floor**2, 0.0)))
            d = projection_diff(fit.model, cam, step_px=8, observed=data.pixels)
            out[(nz, o)] = (syst, d["rms_observed_px"], d["rms_px"])
            print(f"      poly{o}: board RMS/pt {board:.3f} px" + (f" (noise floor {floor:.3f}, systematic {syst:.3f})"
                                                                   if nz else "") +
                  f"; vs truth: covered cells RMS {d['rms_observed_px']:.3f} / max {d['max_observed_px']:.2f} px, "
                  f"whole image RMS {d['rms_px']:.3f} / max {d['max_px']:.2f} px; fit {dt * 1e3:.0f} ms")
    s1, s3 = out[(noise, 1)], out[(noise, 3)]
    print(f"  poly1 / poly3 ({noise} px noise, noise floor removed): board {s1[0] / s3[0]:.1f}x, covered region vs "
          f"truth {s1[1] / s3[1]:.1f}x, whole image {s1[2] / s3[2]:.1f}x (target >= 10x)")
    p3 = out[(0.0, 3)]
    verdict = ("a cubic holds this lens to < 0.3 px" if max(p3) < 0.3 else
               f"a cubic does NOT hold this 92 deg lens to 0.3 px (systematic {p3[0]:.2f} px on the board, "
               f"{p3[2]:.2f} px RMS over the image): use --order 5 or better --order 7")
    best = min((o for o in orders if max(out[(0.0, o)]) < 0.3), default=None)
    print(f"  verdict: {verdict}; lowest order under 0.3 px everywhere (noise-free): "
          f"{'poly' + str(best) if best else 'none of ' + str(orders)}")
    print("  origin: fitting it (principal point instead of the image centre) changes nothing for this centred lens;\n"
          "  constant terms are the camera frame's yaw/pitch, which the free poses absorb (not identifiable).")


def main():
    t_start = time.perf_counter()
    print("== Monte-Carlo honesty: fitted parameters against truth, z = (fit - truth) / reported sigma")
    trials = 8 if QUICK else 20
    honesty(ORDINARY, "ordinary", trials, 25, 0.2)
    honesty(eyecam(), "eyecam", trials, 25, 0.3)
    o5 = ORDINARY.with_params(np.r_[ORDINARY.params[:8], 0.01])  # k3 free in opencv5: give it a value
    honesty(o5, "ordinary", trials, 25, 0.2, "opencv5")
    honesty(eyecam(), "eyecam", trials, 25, 0.3, "opencv5")
    honesty(poly3_truth(eyecam()), "eyecam-p3", trials, 25, 0.3, "poly3")

    print("== Heikkilä vs OpenCV calibrateCamera (same model: CALIB_FIX_K3), 30 views, 0.2 px")
    for name, cam in (("ordinary", ORDINARY), ("eyecam", eyecam())):
        data = synthetic_data(cam, BOARD, poses_for(30, 7), noise_px=0.2, seed=3)
        fit = calibrate_heikkila1997(data)
        obj, img = cv_lists(data)
        K0 = np.array(fit.extra["start"]["K"])
        _, K, D, _, _ = cv2.calibrateCamera(obj, img, data.image_size, K0, np.zeros(5),
                                            flags=cv2.CALIB_USE_INTRINSIC_GUESS | cv2.CALIB_FIX_K3)
        ours = fit.model.params[:4]
        theirs = np.array([K[0, 0], K[1, 1], K[0, 2], K[1, 2]])
        rel = np.abs(ours / theirs - 1)
        print(f"  {name:9s} max relative difference fx fy cx cy: {rel.max():.2e} (target < 1e-3) "
              f"{'OK' if rel.max() < 1e-3 else 'FAIL'}")

    poly_analysis()

    print("== Fit speed: 30 views x 54 corners, 0.2 px (median of 5)")
    cam = ORDINARY
    data = synthetic_data(cam, BOARD, poses_for(30, 21, dist=(0.35, 0.55), spread=(0.05, 0.04)), noise_px=0.2, seed=9)
    assert data.n_points == 30 * 54, data.n_points
    obj, img = cv_lists(data)

    def med(f, n=5):
        ts = []
        for _ in range(n):
            t0 = time.perf_counter()
            f()
            ts.append(time.perf_counter() - t0)
        return float(np.median(ts))

    start = closed_form_start(data)
    t_h = med(lambda: calibrate_heikkila1997(data))
    t_cv = med(lambda: cv2.calibrateCamera(obj, img, data.image_size, start[0].copy(), np.zeros(5),
                                           flags=cv2.CALIB_USE_INTRINSIC_GUESS | cv2.CALIB_FIX_K3))
    t_cv_own = med(lambda: cv2.calibrateCamera(obj, img, data.image_size, None, None))
    h = calibrate_heikkila1997(data)
    t_p1 = med(lambda: fit_polyangle(data, 1, (h.model, h.rt_cam_board)))
    t_p3 = med(lambda: fit_polyangle(data, 3, (h.model, h.rt_cam_board)))
    try:
        from camchar.calib.mrcal_fit import fit_mrcal

        data.meta["board"] = BOARD
        t_m = med(lambda: fit_mrcal(data, "opencv8", (h.model, h.rt_cam_board), uncertainty_step_px=10**6), 3)
        mr = f"{t_m * 1e3:.0f} ms (mrcal.optimize LENSMODEL_OPENCV8)"
    except Exception as e:  # noqa: BLE001
        mr = f"unavailable ({e})"
    print(f"  Heikkilä (4 steps, incl. closed-form start and inverse model): {t_h * 1e3:.0f} ms")
    print(f"  cv2.calibrateCamera (guess, FIX_K3): {t_cv * 1e3:.0f} ms; without a guess: {t_cv_own * 1e3:.0f} ms")
    print(f"  ratio Heikkilä / OpenCV: {t_h / t_cv:.2f}x (target <= 3x); mrcal: {mr}")
    tot = t_h + t_p1 + t_p3
    print(f"  Heikkilä + poly1 + poly3: {tot * 1e3:.0f} ms (poly1 {t_p1 * 1e3:.0f}, poly3 {t_p3 * 1e3:.0f}) "
          f"(target < 1000 ms) {'OK' if tot < 1 else 'FAIL'}")
    print(f"== done in {time.perf_counter() - t_start:.1f} s")


if __name__ == "__main__":
    main()
