"""A small synthetic results folder in the agreed result-file schemas, for the report tests.

The calibration is not fitted here: the "fitted" models are the true camera (the report only
reads files, so what matters is that the file follows camchar.calibration/1 and that the numbers
the report prints can be compared with the file). Residuals are the noise actually added.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from camchar.calib import PinholeBrown, PolyAngle
from camchar.detect.result import Detection, DetectionSet, save_detections
from camchar.targets import Board

SIZE = (320, 240)
IMAGECAL = """# Mfitvid image calibration written by the report test fixture
# line 2
# line 3
# line 4
# line 5
# line 6
# line 7
# line 8
# line 9
# line 10
  1      2
    159.5      119.5
    0.0      6.1E-3
    6.2E-3      0.0
"""


def _rodrigues(r):
    import cv2

    return cv2.Rodrigues(np.asarray(r, float))[0]


def make_results(root: Path, n_views: int = 5, seed: int = 1) -> Path:
    rng = np.random.default_rng(seed)
    cam = PinholeBrown(SIZE, fx=160.0, fy=160.0, cx=159.5, cy=119.5, k1=-0.25, k2=0.05)
    board = Board("chessboard", 6, 4, 0.03)
    obj = board.object_points() - np.array([0.075, 0.045, 0])
    cal = root / "calibration"
    (cal / "img").mkdir(parents=True)
    views, obs_all, res_all, vidx, pidx, per_view, poses = [], [], [], [], [], [], []
    import cv2

    for k in range(n_views):
        r = rng.normal(0, 0.35, 3)
        t = np.array([rng.uniform(-0.1, 0.1), rng.uniform(-0.07, 0.07), rng.uniform(0.25, 0.4)])
        pc = obj @ _rodrigues(r).T + t
        px = cam.project(pc)
        noise = rng.normal(0, 0.2, px.shape)
        obs = px + noise
        img = np.full(SIZE[::-1], 90, np.uint8)
        for p in obs:
            cv2.circle(img, (int(round(p[0])), int(round(p[1]))), 3, 230, -1)
        name = f"img/view{k:02d}.png"
        cv2.imwrite(str(cal / name), img)
        views.append(Detection(name, "found", image_size=SIZE, ids=np.arange(board.n_points), pixels=obs,
                               object_points=board.object_points()))
        obs_all.append(obs)
        res_all.append(noise)
        vidx += [k] * len(obs)
        pidx += list(range(len(obs)))
        per_view.append(float(np.sqrt(np.mean(np.sum(noise**2, 1)))))
        poses.append([*r.tolist(), *t.tolist()])
    views.append(Detection("img/missing.png", "not-found", reason="no chessboard found"))
    save_detections(cal / "detections.json", DetectionSet(board, views))
    obs = np.concatenate(obs_all)
    res = np.concatenate(res_all)
    rms_pt = float(np.sqrt(np.mean(np.sum(res**2, 1))))
    rms_co = float(np.sqrt(np.mean(res**2)))
    poly = PolyAngle.first_order(SIZE, 6.1e-3, 6.2e-3)

    def entry(model, std_scale, extra):
        n = len(model.param_names)
        corr = np.eye(n)
        if n > 1:
            corr[0, 1] = corr[1, 0] = 0.97
        d = {
            "model": model.to_dict(), "param_names": list(model.param_names), "params": model.params.tolist(),
            "param_std": (np.abs(model.params) * std_scale + 1e-6).tolist(), "correlation": corr.tolist(),
            "rms_per_coordinate_px": rms_co, "rms_per_point_px": rms_pt,
            "per_view_rms_px": per_view, "views": [f"img/view{k:02d}.png" for k in range(n_views)],
            "rt_cam_board": poses, "fixed": [],
            "residuals": {"view": vidx, "point": pidx, "observed_px": obs.tolist(), "residual_px": res.tolist()},
            "outliers": [{"view": "img/view03.png", "point": 7, "residual_px": 3.2, "reason": "beyond 5 sigma"}],
            "warnings": [],
            "cv_rms_px": rms_pt * 1.1, "fov_deg": model.field_of_view_deg(), "files": {}, "fit_time_s": 0.01,
            "extra": extra,
        }
        return d

    g = cam.pixel_grid(32)
    sd = 0.05 + 0.3 * (np.hypot(g[:, 0] - 159.5, g[:, 1] - 119.5) / 200.0) ** 2
    unc = {"what": "worstdirection-stdev", "atinfinity": True, "grid_px": g.tolist(), "stdev_px": sd.tolist(),
           "median_px": float(np.median(sd)), "max_px": float(sd.max())}
    heik = entry(cam, 1e-3, {"uncertainty": unc})
    heik["param_std"][-1] = None  # k3 held fixed
    heik["fixed"] = ["k3"]
    p1 = entry(poly, 1e-2, {})
    p1["rms_angle_rad"] = 1.234e-3
    p1["rms_per_point_px"] = 4.321
    p1["warnings"] = ["first order cannot follow the barrel distortion"]
    p1["files"] = {"imagecal": "poly1.imagecal.txt"}
    (cal / "poly1.imagecal.txt").write_text(IMAGECAL)
    data = {
        "schema": "camchar.calibration/1", "created": "2026-12-12T20:00:00Z", "image_size": list(SIZE),
        "board": board.to_dict(),
        "data": {"source": "detections.json", "n_views_total": n_views + 1, "n_views_used": n_views,
                 "rejected": [{"image": "img/missing.png", "reason": "no chessboard found"}]},
        "models": {"heikkila": heik, "poly1": p1},
        "comparison": [
            {"model": "heikkila", "rms_per_point_px": rms_pt, "rms_per_coordinate_px": rms_co,
             "cv_rms_px": rms_pt * 1.1, "fx": 160.0, "fy": 160.0, "cx": 159.5, "cy": 119.5,
             "fov_deg": heik["fov_deg"], "max_diff_px": {"poly1": 17.25}},
            {"model": "poly1", "rms_per_point_px": 4.321, "rms_per_coordinate_px": rms_co,
             "cv_rms_px": None, "fx": 163.93, "fy": 161.29, "cx": 159.5, "cy": 119.5,
             "fov_deg": p1["fov_deg"], "max_diff_px": {"heikkila": 17.25}},
        ],
        "model_diff": [{"a": "heikkila", "b": "poly1", "max_px": 17.25, "rms_px": 6.5, "rotation_deg": 0.01}],
        "recommended": {"model": "heikkila", "reason": "lowest cross-validation error"},
        "warnings": ["image corners not covered: distortion extrapolated there"],
    }
    (cal / "calibration.json").write_text(json.dumps(data, indent=1))
    return root


@pytest.fixture
def results_dir(tmp_path) -> Path:
    return make_results(tmp_path / "results")


# --- colour and visibility: written by the real camchar writers, from a small input -------------
def _roi(led, shape):
    half = max(1, int(round(0.7 * led["radius_px"])))
    h, w = shape
    x0 = min(max(0, int(round(led["col"])) - half), w - (2 * half + 1))
    y0 = min(max(0, int(round(led["row"])) - half), h - (2 * half + 1))
    return x0, y0, 2 * half + 1, 2 * half + 1


def make_colour(out: Path) -> Path:
    """``camchar.colour.analyse`` on two Experiment-2 scenes per camera preset (room 0.15 m, dark 1.15 m)."""
    from camchar.colour import Region, analyse, write_image, write_manifest
    from camchar.synth.led_scene import EXPERIMENT2, experiment2_scenes, render_led_scene

    img_dir = out / "images"
    scenes = dict(experiment2_scenes(0))
    meta = {n: (d, light) for n, d, light in EXPERIMENT2}
    regions = []
    for cam in ("eyecam", "consumer"):
        for k, name in enumerate(("0000", "0003")):
            img, t = render_led_scene(scenes[name], cam, seed=k)
            fname = f"{cam}-{name}.png"
            write_image(img_dir / fname, img)
            for led in t["leds"]:
                regions.append(Region(fname, cam, meta[name][0], meta[name][1], led["label"], *_roi(led, img.shape[:2]),
                                      "led"))
    write_manifest(img_dir / "manifest.csv", regions)
    analyse(img_dir / "manifest.csv", out / "colour", plots=False)
    return out / "colour" / "colour.json"


def make_visibility(out: Path) -> Path:
    """``camchar.atmosphere.visibility`` for a short mission with a coarse curve grid."""
    from camchar.atmosphere.observer import get_background, get_camera
    from camchar.atmosphere.visibility import visibility_report, write_visibility

    rep = visibility_report(1.0, 50.0, get_camera("eyecam"), get_background("overcast"), curve_points=6)
    write_visibility(out / "visibility", rep)
    return out / "visibility" / "visibility.json"


@pytest.fixture(scope="session")
def _colour_vis_template(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("colour-vis")
    make_colour(root)
    make_visibility(root)
    return root


@pytest.fixture
def colour_only(_colour_vis_template, tmp_path) -> Path:
    import shutil

    d = tmp_path / "colour-only"
    shutil.copytree(_colour_vis_template / "colour", d / "colour")
    return d


@pytest.fixture
def visibility_only(_colour_vis_template, tmp_path) -> Path:
    import shutil

    d = tmp_path / "visibility-only"
    shutil.copytree(_colour_vis_template / "visibility", d / "visibility")
    return d
