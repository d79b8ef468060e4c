"""Wide-angle and fisheye lenses: does the default run pick a model that holds the lens?

Per real set (../shared/data/real) the default ``camchar calibrate`` (no ``--models``: the data
choose the model set) is compared with the best of the wide models run on purpose (fisheye,
mrcal-splined, a 7th-order polynomial): the recommended model's cross-validated RMS over the
best's (target 1.15 or less), its field of view (finite), what was added and why, the
outliers, and the imagecal written for it (order, RMS over the covered image). Ordinary lenses
must add nothing. Per rendered wide preset (``camchar.synth`` presets outside the fitted
families, when present) the recommended model and its imagecal are compared with the true lens
over the image the views cover (a rotation fitted, as mrcal's model diff).

Then timing, whole ``camchar calibrate`` processes on each set's detections, alternating:
the default run against the run with the old default models (``--models
heikkila,poly1,poly3,opencv5``; target 1.5x or less on the GoPro set), and ``--models fisheye``
against ``--models heikkila`` (a wide model should cost no more than Heikkilä's).

    .venv/bin/python benchmarks/bench_wide.py [--cache DIR] [--rounds N] [--no-time] [SET ...]
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

REAL = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "real"
CAMCHAR = str(Path(sys.executable).with_name("camchar"))

#: key -> (folder, glob, pattern, cols, rows, spacing_m, wide)
SETS = {
    "gopro-hero3-fisheye": ("gopro-hero3-fisheye", "*.JPG", "chessboard", 15, 9, 0.026, True),
    "ocamcalib/fish_1": ("ocamcalib-fisheye/fish_1", "*.jpg", "chessboard", 8, 6, 0.0325, True),
    "ocamcalib/fish_2": ("ocamcalib-fisheye/fish_2", "*.jpg", "chessboard", 8, 6, 0.117, True),
    "bouguet-calib-example": ("bouguet-calib-example", "*.tif", "chessboard", 13, 12, 0.030, False),
    "opencv-stereo-9x6/left": ("opencv-stereo-9x6", "left*.jpg", "chessboard", 9, 6, 0.030, False),
}
ON_PURPOSE = ("fisheye", "mrcal-splined", "poly7")
WIDE_PRESETS = ("fisheye150", "fisheye185", "stereographic", "eyecam-fisheye")


def _arg(flag, default=None):
    return sys.argv[sys.argv.index(flag) + 1] if flag in sys.argv else default


def detections(key, cache: Path) -> Path | None:
    folder, pattern_glob, pattern, cols, rows, spacing, _ = SETS[key]
    src = REAL / folder
    if not src.is_dir():
        print(f"  {key}: skipped ({src} absent)")
        return None
    out = cache / (key.replace("/", "_") + ".json")
    if not out.exists():
        subprocess.run([CAMCHAR, "-q", "detect", str(src / pattern_glob), "--pattern", pattern, "--cols", str(cols),
                        "--rows", str(rows), "--spacing", str(spacing), "--out", str(out)], check=False)
    return out if out.exists() else None


def _cv(res, name):
    f = res.fits.get(name)
    return None if f is None or f.cv_rms_px is None else f.cv_rms_px


def accuracy(key, det: Path) -> None:
    from camchar.calib.calibrate import calibrate
    from camchar.calib.export import imagecal_order
    from camchar.calib.inputs import from_detections
    from camchar.detect import load_detections

    dets = load_detections(det)
    data, rejected = from_detections(dets, str(det))
    t0 = time.perf_counter()
    res = calibrate(data, rejected=rejected, n_views_total=len(dets.views), workers=2)
    t_default = time.perf_counter() - t0
    sel = res.data_summary["model_selection"]
    rec = res.recommended["model"]
    fr = res.fits[rec]
    fov = fr.model.field_of_view_deg()["diagonal"]
    order, err = imagecal_order(fr.model, fr.data.pixels)
    print(f"  {key}: wide={sel['wide']} ({sel['why']}); added {sel['added'] or 'nothing'}; "
          f"{res.data_summary['n_outliers']} outliers of {res.data_summary['n_points_used']} points; "
          f"in-process {t_default:.1f} s")
    invalid = [n for n, f in res.fits.items() if not f.extra["validity"]["valid"]]
    print(f"    recommended {rec}: cv {fr.cv_rms_px:.3f} px, fov {fov:.1f} deg diagonal; imagecal order {order} "
          f"{err.get('covered_rms_px', err['rms_px']):.3f} px RMS over the covered image; "
          f"cannot represent the lens: {', '.join(invalid) or 'none'}")
    if not SETS[key][6]:
        return
    purpose = calibrate(data, list(ON_PURPOSE), rejected=rejected, n_views_total=len(dets.views), workers=2)
    cvs = {n: _cv(purpose, n) for n in ON_PURPOSE}
    best = min(v for v in cvs.values() if v is not None)
    print("    on purpose: " + ", ".join(f"{n} {v:.3f}" if v is not None else f"{n} -" for n, v in cvs.items())
          + f" px; recommended / best = {fr.cv_rms_px / best:.3f} (target <= 1.15)")


def presets(n_views: int = 20) -> None:
    """Each wide preset rendered (supersampled, as ``camchar synth calib``), detected and
    calibrated with the default flags; the recommendation and its imagecal against the truth."""
    from camchar.calib.calibrate import calibrate
    from camchar.calib.diagnostics import projection_diff
    from camchar.calib.export import imagecal_order
    from camchar.calib.formats.imagecal import fit_polyangle
    from camchar.calib.inputs import from_detections
    from camchar.detect import detect_images
    from camchar.synth import CAMERA_PRESETS, preset_camera, render_calibration_set
    from camchar.targets import Board

    board = Board("chessboard", 9, 6, 0.026)
    for name in WIDE_PRESETS:
        if name not in CAMERA_PRESETS:
            print(f"  preset {name}: not defined here")
            continue
        truth = preset_camera(name)
        with tempfile.TemporaryDirectory() as tmp:
            render_calibration_set(truth, board, n_views, 3, tmp, force=True)
            dets = detect_images(sorted(Path(tmp).glob("*.png")), board, workers=2)
        data, rejected = from_detections(dets, name)
        res = calibrate(data, rejected=rejected, n_views_total=len(dets.views), workers=2)
        rec = res.recommended["model"]
        m = res.fits[rec].model
        d = projection_diff(m, truth, observed=data.pixels)
        order, _ = imagecal_order(m, data.pixels)
        poly, _ = fit_polyangle(m, order=order, step_px=8.0)
        dp = projection_diff(poly, truth, observed=data.pixels)
        print(f"  preset {name} ({truth.field_of_view_deg()['diagonal']:.0f} deg, {data.n_views} views detected): "
              f"recommended {rec} (added {res.data_summary['model_selection']['added']}), "
              f"{d['rms_observed_px']:.3f} px RMS from the true lens over the covered image (target 0.15); "
              f"its imagecal (order {order}) {dp['rms_observed_px']:.3f} px (target 0.3)")


def _time(cmd) -> float:
    t = time.perf_counter()
    subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
    return time.perf_counter() - t


def timing(key, det: Path, rounds: int) -> None:
    pairs = {"default vs old default models": (None, "heikkila,poly1,poly3,opencv5"),
             "fisheye alone vs heikkila alone": ("fisheye", "heikkila")}
    with tempfile.TemporaryDirectory() as tmp:
        for what, (a, b) in pairs.items():
            ta, tb = [], []
            for k in range(rounds):
                for models, into in ((a, ta), (b, tb)):
                    cmd = [CAMCHAR, "-q", "calibrate", str(det), "--out", f"{tmp}/o", "--force"]
                    into.append(_time(cmd + (["--models", models] if models else [])))
            ra = np.median(np.array(ta) / np.array(tb))
            print(f"    {what}: {np.median(ta):.2f} s vs {np.median(tb):.2f} s, ratio {ra:.2f} (median of {rounds})")


def main() -> None:
    warnings.filterwarnings("ignore")
    cache = Path(_arg("--cache") or tempfile.mkdtemp(prefix="camchar-wide-"))
    cache.mkdir(parents=True, exist_ok=True)
    rounds = int(_arg("--rounds", os.environ.get("CAMCHAR_BENCH_ROUNDS", "3")))
    keys = [a for a in sys.argv[1:] if a in SETS] or list(SETS)
    print(f"== real sets (detections cached in {cache})")
    for key in keys:
        det = detections(key, cache)
        if det is None:
            continue
        try:
            accuracy(key, det)
            if "--no-time" not in sys.argv and SETS[key][6]:
                timing(key, det, rounds)
        except Exception as e:  # noqa: BLE001 - a set that fails prints why; the others go on
            print(f"    {key}: failed: {type(e).__name__}: {e}")
    print("== rendered lenses outside the fitted families")
    presets()


if __name__ == "__main__":
    main()
