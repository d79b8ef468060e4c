"""Projection-uncertainty benchmark: predicted 1-sigma against Monte-Carlo scatter and mrcal.

(1) Monte-Carlo: for each model, a truth camera of the model's own family, one set of board
poses, and ``--trials`` noisy copies of the same views refitted by
``camchar.calib.calibrate.calibrate``. A query pixel is unprojected by the truth to the point
at the working distance (and to infinity), carried into each true board frame, back through
each refit's poses (averaged over the frames, as the prediction does) and projected by the
refit model: the worst-direction standard deviation of those pixels over the trials against
the predicted one (the mean of the trials' predicted 2x2 covariances). Target: within 20 %.
(2) mrcal: the mrcal fits' prediction against ``mrcal.projection_uncertainty`` on the same
optimisation inputs. Target: within 10 %. (3) Runtime of ``uncertainty_summary`` per model.
(4) The datasheet figure on a real photo set (every model), when ``../shared/data/real`` is there.
A full run takes about 15 minutes on a busy 2-core machine (``--quick``: 20 trials).

    .venv/bin/python benchmarks/bench_uncertainty.py [--trials N] [--quick] [--models a,b] [--real]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from camchar.calib import OpenCVFisheye, PinholeBrown
from camchar.calib.bundle import synthetic_data
from camchar.calib.calibrate import calibrate
from camchar.calib.geometry import rotation_matrix
from camchar.calib.polyfit import poly_from_model
from camchar.calib.uncertainty import _State, _covariances, _dq_db, _mrcal_inputs, uncertainty_summary
from camchar.synth.poses import random_rt_cam_board
from camchar.targets import Board

BOARD = Board("chessboard", 9, 6, 0.026)
QUICK = "--quick" in sys.argv
TRIALS = int(sys.argv[sys.argv.index("--trials") + 1]) if "--trials" in sys.argv else (20 if QUICK else 100)
MODELS = sys.argv[sys.argv.index("--models") + 1].split(",") if "--models" in sys.argv else None
NOISE_PX = 0.3
NAMES = ("centre", "top_left", "top_right", "bottom_left", "bottom_right", "mid_right")


def poses_for(n, seed, dist=(0.22, 0.42), spread=(0.16, 0.12), tilt=0.45):
    """Board poses looking at the board centre from varied tilts, spread over the image."""
    return random_rt_cam_board(BOARD, n, seed, dist_m=dist, spread_m=spread, tilt_rad=tilt)


EYECAM = PinholeBrown((768, 576), fx=609.6, fy=609.6, cx=383.5, cy=287.5, k1=-0.32, k2=0.09)


def _poly3_truth():
    p = poly_from_model(EYECAM, 3)
    q = p.params.copy()
    q[p.n_terms] = 0.0  # the fit's roll gauge (el_10 = 0)
    return p.with_params(q)


#: model -> (truth camera of its family, pose generator kwargs)
TRUTHS = {
    "heikkila": (EYECAM, {}),
    "opencv5": (EYECAM.with_params(np.r_[EYECAM.params[:8], 0.01]), {}),
    "poly3": (_poly3_truth(), {}),
    # 800 x 600, 141 deg diagonal; the boards seen up to 60 deg off the axis
    "fisheye": (OpenCVFisheye((800, 600), fx=330.0, fy=330.5, cx=401.0, cy=298.0, k1=0.03, k2=-0.01),
                {"spread": (0.34, 0.26), "dist": (0.2, 0.35)}),
}


def query_pixels(cam):
    w, h = cam.image_size
    return np.array([[(w - 1) / 2, (h - 1) / 2], [0, 0], [w - 1, 0], [0, h - 1], [w - 1, h - 1],
                     [w - 1, (h - 1) / 2]], float)


def reprojected(truth, true_poses, names, fit, q, distance_m):
    """The refit's pixels of the points the truth sees at ``q``: truth ray -> true board frames ->
    the refit's poses (mean over frames) -> the refit model."""
    idx = np.array([names.index(n) for n in fit.data.view_names])
    P0, P1 = true_poses[idx], np.asarray(fit.rt_cam_board)
    v = truth.unproject(q)
    R0, R1 = rotation_matrix(P0[:, :3]), rotation_matrix(P1[:, :3])
    if np.isfinite(distance_m):
        pf = np.einsum("vji,nvj->nvi", R0, v[:, None, :] * distance_m - P0[None, :, 3:])
        p1 = np.einsum("vij,nvj->nvi", R1, pf) + P1[None, :, 3:]
    else:
        p1 = np.einsum("vij,nvj->nvi", R1, np.einsum("vji,nvj->nvi", R0, v[:, None, :]))
    return fit.model.project(p1.mean(axis=1))


def worst(cov):
    return np.sqrt(np.linalg.eigvalsh(cov)[..., -1])


def monte_carlo(name, trials=TRIALS, n_views=20):
    truth, kw = TRUTHS[name]
    poses = poses_for(n_views, 7, **kw)
    vnames = [f"view{v:03d}" for v in range(n_views)]
    data0 = synthetic_data(truth, BOARD, poses)
    c = np.stack([data0.object_points[data0.view == v].mean(axis=0) for v in range(n_views)])
    dist = float(np.median(np.linalg.norm((rotation_matrix(poses[:, :3]) @ c[:, :, None])[:, :, 0] + poses[:, 3:],
                                          axis=1)))
    q = query_pixels(truth)
    got = {d: [] for d in (dist, np.inf)}
    pred = {d: [] for d in (dist, np.inf)}
    intr = {d: [] for d in (dist, np.inf)}  # the intrinsics alone, through FitResult.cov (no poses)
    t_fit = 0.0
    for t in range(trials):
        data = synthetic_data(truth, BOARD, poses, noise_px=NOISE_PX, seed=100 + t, names=vnames)
        data.meta["board"] = BOARD
        t0 = time.perf_counter()
        fit = calibrate(data, [name], cross_validate=False).fits[name]
        t_fit += time.perf_counter() - t0
        st = _State(fit)
        for d in got:
            got[d].append(reprojected(truth, poses, vnames, fit, q, d))
            pred[d].append(_covariances(fit, q, d, st))
            G, _ = _dq_db(fit, q, d)
            nf = int(fit.free.sum())
            cf = fit.cov[np.ix_(fit.free, fit.free)]
            intr[d].append(np.einsum("nik,kl,njl->nij", G[:, :, :nf], cf, G[:, :, :nf]))
    print(f"  {name:9s} truth {truth.name} {truth.image_size[0]}x{truth.image_size[1]}, {n_views} views, "
          f"{NOISE_PX} px noise, {trials} trials (fit {t_fit / trials * 1e3:.0f} ms each); "
          f"working distance {dist:.3f} m")
    worst_ratio = 0.0
    for d in got:
        x = np.array(got[d])  # (trials, Q, 2)
        ok = np.all(np.isfinite(x), axis=(0, 2))
        emp = np.full(len(q), np.nan)
        emp[ok] = worst(np.stack([np.cov(x[:, i].T) for i in np.flatnonzero(ok)]))
        prd = worst(np.nanmean(np.array(pred[d]), axis=0))
        ratio = prd / emp
        worst_ratio = max(worst_ratio, float(np.nanmax(np.abs(ratio - 1))))
        label = f"{d:.3f} m" if np.isfinite(d) else "infinity"
        cells = ", ".join(f"{n} {p:.3f}/{e:.3f} ({100 * (r - 1):+.0f}%)" for n, p, e, r in zip(NAMES, prd, emp, ratio))
        print(f"    at {label:8s} predicted/Monte-Carlo px: {cells}")
        io = worst(np.nanmean(np.array(intr[d]), axis=0)) / emp
        print(f"    {'':11s} intrinsics alone (FitResult.cov, poses left out) / Monte-Carlo: "
              + ", ".join(f"{n} {100 * (r - 1):+.0f}%" for n, r in zip(NAMES, io)))
    verdict = "OK" if worst_ratio <= 0.2 else "FAIL"
    print(f"    largest |predicted / Monte-Carlo - 1| = {100 * worst_ratio:.1f} % (target <= 20 %) {verdict}")
    return worst_ratio


def against_mrcal(name, n_views=20):
    import mrcal

    truth = PinholeBrown((640, 480), fx=500.0, fy=502.0, cx=321.0, cy=238.0, k1=-0.2, k2=0.05)
    data = synthetic_data(truth, BOARD, poses_for(n_views, 3), noise_px=NOISE_PX, seed=3)
    data.meta["board"] = BOARD
    fit = calibrate(data, [name], cross_validate=False).fits[name]
    q = query_pixels(truth)[:5]
    s = uncertainty_summary(fit)
    cm = mrcal.cameramodel(optimization_inputs=_mrcal_inputs(fit), icam_intrinsics=0)
    v = fit.model.unproject(q)
    worst_rel = 0.0
    for key, d in (("at_distance", s["distance_m"]), ("at_infinity", np.inf)):
        at = s[key]
        ours = np.array([at["centre_px"]] + [at["corners_px"][k] for k in NAMES[1:5]])
        p = v if not np.isfinite(d) else v * d
        theirs = mrcal.projection_uncertainty(p, model=cm, atinfinity=not np.isfinite(d), what="worstdirection-stdev")
        rel = ours / theirs - 1
        worst_rel = max(worst_rel, float(np.max(np.abs(rel))))
        label = f"{d:.3f} m" if np.isfinite(d) else "infinity"
        print(f"  {name:14s} at {label:8s} camchar/mrcal px: " +
              ", ".join(f"{n} {a:.4f}/{b:.4f}" for n, a, b in zip(NAMES, ours, theirs)) +
              f"; largest relative difference {np.max(np.abs(rel)):.1e}")
    print(f"  {name:14s} {'OK' if worst_rel <= 0.1 else 'FAIL'} (target within 10 %)")
    return fit


REAL = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "real" / "opencv-stereo-9x6"


def _fmt(x):
    return "n/a" if x is None else f"{x:.3f}"


def real_set():
    """The datasheet figure on real photos: OpenCV's stereo-sample left camera (14 views, 9x6
    corners, 30 mm squares), every model; mrcal's own figure beside the mrcal fits'."""
    import cv2

    from camchar.calib.inputs import from_detections
    from camchar.detect import Detection, DetectionSet

    if not REAL.is_dir():
        print(f"== Real photos: {REAL} not present, skipped")
        return
    board = Board("chessboard", 9, 6, 0.030)
    views = []
    for p in sorted(REAL.glob("left*.jpg")):
        img = cv2.imread(str(p), cv2.IMREAD_GRAYSCALE)
        ok, corners = cv2.findChessboardCornersSB(img, (9, 6))
        views.append(Detection(p.name, "found", image_size=(img.shape[1], img.shape[0]), ids=np.arange(54),
                               pixels=corners.reshape(-1, 2), object_points=board.object_points()) if ok else
                     Detection(p.name, "not-found", reason="findChessboardCornersSB failed"))
    data, rejected = from_detections(DetectionSet(board, views), str(REAL))
    names = ["heikkila", "poly3", "opencv5", "opencv8", "fisheye", "mrcal-opencv8", "mrcal-splined"]
    res = calibrate(data, names, rejected=rejected, cross_validate=False)
    print(f"== Real photos: opencv-stereo-9x6 left, {data.n_views} views; worst-direction 1-sigma px "
          "(centre / max of the 4 corners)")
    for name, fit in res.fits.items():
        t0 = time.perf_counter()
        s = uncertainty_summary(fit)
        dt = time.perf_counter() - t0
        a, b = s["at_distance"], s["at_infinity"]
        line = (f"  {name:14s} at {s['distance_m']:.3f} m: {_fmt(a['centre_px'])} / {_fmt(a['corner_max_px'])}; "
                f"at infinity: {_fmt(b['centre_px'])} / {_fmt(b['corner_max_px'])}  ({dt * 1e3:.0f} ms)")
        missing = [k for k, v in a["corners_px"].items() if v is None]
        if missing:
            line += f"; no ray at {', '.join(missing)}"
        mr = fit.extra.get("uncertainty", {})
        if "stdev_px" in mr:  # mrcal's own map at infinity, kept by the fit (grid includes the corners)
            g = np.array(mr["grid_px"])
            sd = np.array([np.nan if v is None else v for v in mr["stdev_px"]])
            w, h = fit.model.image_size
            corner = [sd[np.flatnonzero((g[:, 0] == c) & (g[:, 1] == r))[0]] for c in (0, w - 1) for r in (0, h - 1)]
            line += f"; mrcal's own at infinity: corner max {np.nanmax(corner):.3f}"
        print(line)


def timing(fits):
    print("== Runtime of uncertainty_summary (median of 5; centre + 4 corners, working distance and infinity)")
    for name, fit in fits.items():
        ts = []
        for _ in range(5):
            t0 = time.perf_counter()
            uncertainty_summary(fit)
            ts.append(time.perf_counter() - t0)
        n = int(fit.free.sum()) + 6 * fit.data.n_views
        print(f"  {name:14s} {np.median(ts) * 1e3:7.1f} ms  (state {n}, {fit.data.n_points} points)")


def main():
    t_start = time.perf_counter()
    if "--real" in sys.argv:
        real_set()
        return
    print("== Predicted projection uncertainty against Monte-Carlo scatter "
          "(predicted/empirical worst-direction 1-sigma)")
    for name in MODELS or TRUTHS:
        monte_carlo(name)
    if MODELS:
        return
    print("== Against mrcal.projection_uncertainty (mean-pcam, worstdirection-stdev) on the same fits")
    fits = {}
    for name in ("mrcal-opencv8",) + (() if QUICK else ("mrcal-splined",)):
        fits[name] = against_mrcal(name)
    for name in TRUTHS:
        truth, kw = TRUTHS[name]
        data = synthetic_data(truth, BOARD, poses_for(20, 7, **kw), noise_px=NOISE_PX, seed=1)
        data.meta["board"] = BOARD
        fits[name] = calibrate(data, [name], cross_validate=False).fits[name]
    timing(fits)
    real_set()
    print(f"(total {time.perf_counter() - t_start:.0f} s)")


if __name__ == "__main__":
    main()
