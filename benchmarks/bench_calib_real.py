"""Calibration on the real photo sets (../shared/data/real): camchar's models beside OpenCV run
directly on the same detections.

Per set and model it prints the views used, RMS per point (OpenCV's definition) and per
coordinate (mrcal's), fx, fy, cx, cy, and OpenCV's own fit of the same model on the very points
camchar's fit used (``calibrateCamera`` without a guess for opencv5, ``fisheye.calibrate`` for the
fisheye model). Sets with known problems (portrait images mixed in, a duplicate image, burned-in
annotations) go through the same code: what was left out, and why, is printed. Fisheye sets get
the fisheye and splined models. Exits 0 (a set that fails prints its message).

    .venv/bin/python benchmarks/bench_calib_real.py [--quick] [--cache DIR] [SET ...]

``--cache DIR`` keeps each set's detections (``DIR/<set>.json``) so a rerun skips detection.
``--quick`` uses at most 10 views per set; ``--full`` every image of the two large sets (lo3,
gopro), of which by default every second image is used to stay within 2 minutes.
"""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

import cv2
import numpy as np

from camchar.targets import Board

REAL = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "real"
QUICK = "--quick" in sys.argv
FULL = "--full" in sys.argv
#: Large-image sets subsampled (every n-th image) unless --full.
STRIDE = {"lo3-iphone-12x12": 2, "gopro-hero3-fisheye": 2}
FISHEYE_MODELS = ["heikkila", "fisheye", "mrcal-splined"]
ORDINARY_MODELS = ["heikkila", "poly3", "opencv5", "opencv8"]

#: key -> (folder, glob, board, models, note). Square sizes from each set's meta.json; unknown
#: sizes (lo3, jevois) use unit squares: intrinsics do not depend on the scale.
SETS = {
    "bouguet-calib-example": ("bouguet-calib-example", "*.tif", Board("chessboard", 13, 12, 0.030),
                              ORDINARY_MODELS, ""),
    "opencv-stereo-9x6/left": ("opencv-stereo-9x6", "left*.jpg", Board("chessboard", 9, 6, 0.030), ORDINARY_MODELS, ""),
    "opencv-stereo-9x6/right": ("opencv-stereo-9x6", "right*.jpg", Board("chessboard", 9, 6, 0.030), ORDINARY_MODELS,
                                ""),
    "lo3-iphone-12x12": ("lo3-iphone-12x12/calibration", "*.jpg", Board("chessboard", 12, 12, 1.0), ORDINARY_MODELS,
                         "3 portrait images mixed in; unit squares"),
    "rosi/mcircle_10x10": ("rosi-industrial-calibration/mcircle_10x10", "images/*.png", Board("dots", 10, 10, 0.0254),
                           ["heikkila", "opencv5"], "modified circle grid (one big dot)"),
    "rosi/charuco_5x7": ("rosi-industrial-calibration/charuco_5x7", "images/*.png",
                         Board("charuco", 4, 6, 0.036195, marker_size_m=0.018256), ["heikkila", "opencv5", "opencv8"],
                         "partial views"),
    "gopro-hero3-fisheye": ("gopro-hero3-fisheye", "*.JPG", Board("chessboard", 15, 9, 0.026), FISHEYE_MODELS,
                            "published as a set that makes OpenCV's fisheye tutorial fail"),
    "ocamcalib/fish_1": ("ocamcalib-fisheye/fish_1", "*.jpg", Board("chessboard", 8, 6, 0.0325), FISHEYE_MODELS,
                         "~180 deg circular fisheye"),
    "ocamcalib/fish_2": ("ocamcalib-fisheye/fish_2", "*.jpg", Board("chessboard", 8, 6, 0.117), FISHEYE_MODELS,
                         "Fisheye2_16 duplicates Fisheye2_1"),
    "jevois-fisheye120": ("jevois-fisheye120", "*.jpg", Board("chessboard", 9, 6, 1.0), FISHEYE_MODELS,
                          "burned-in annotations over the corners; smoke test only"),
}


def detections(key, cache: Path | None):
    from camchar.detect import detect_images, load_detections, save_detections

    folder, pattern, board, _, _ = SETS[key]
    f = None if cache is None else cache / (key.replace("/", "__") + ".json")
    if f is not None and f.is_file():
        return load_detections(f), 0.0
    paths = sorted((REAL / folder).glob(pattern))
    if not FULL and key in STRIDE:
        paths = paths[::STRIDE[key]]
    if QUICK:
        paths = paths[:10]
    t0 = time.perf_counter()
    dets = detect_images(paths, board, workers=2)
    dt = time.perf_counter() - t0
    if f is not None:
        cache.mkdir(parents=True, exist_ok=True)
        save_detections(f, dets, force=True)
    return dets, dt


def opencv_direct(fr):
    """OpenCV's fit of the same lens model on exactly the points camchar's fit used."""
    d = fr.data
    obj = [d.object_points[m].astype(np.float64).reshape(-1, 1, 3) for _, m in d.views()]
    img = [d.pixels[m].astype(np.float64).reshape(-1, 1, 2) for _, m in d.views()]
    size = tuple(d.image_size)
    if fr.name == "opencv5":
        rms, K, D, _, _ = cv2.calibrateCamera([o.astype(np.float32) for o in obj], [i.astype(np.float32) for i in img],
                                              size, None, None)
        return rms, K, "calibrateCamera, no guess"
    if fr.name == "opencv8":
        rms, K, D, _, _ = cv2.calibrateCamera([o.astype(np.float32) for o in obj], [i.astype(np.float32) for i in img],
                                              size, None, None, flags=cv2.CALIB_RATIONAL_MODEL)
        return rms, K, "calibrateCamera RATIONAL, no guess"
    if fr.name == "fisheye":
        p = fr.model.params
        K0 = np.array([[p[0], 0, p[2]], [0, p[1], p[3]], [0, 0, 1.0]]) * [[0.9], [0.9], [1]]
        K0[2, 2] = 1
        try:
            rms, K, D, _, _ = cv2.fisheye.calibrate(
                obj, img, size, K0, np.zeros((4, 1)),
                flags=cv2.fisheye.CALIB_USE_INTRINSIC_GUESS | cv2.fisheye.CALIB_RECOMPUTE_EXTRINSIC
                | cv2.fisheye.CALIB_FIX_SKEW,
                criteria=(cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 200, 1e-12))
        except cv2.error as e:
            msg = str(e).strip().splitlines()[-1]
            msg = msg.split("error:", 1)[-1].strip()
            return None, None, f"fisheye.calibrate from a guess 10 % off camchar's fx failed ({msg[:90]})"
        return rms, K, "fisheye.calibrate from a guess 10 % off camchar's fx"
    return None, None, ""


def run(key, cache):
    from camchar.calib.calibrate import calibrate
    from camchar.calib.inputs import from_detections
    from camchar.errors import CamcharError

    folder, _, board, models, note = SETS[key]
    print(f"== {key} ({board.cols}x{board.rows} {board.pattern}{'; ' + note if note else ''})")
    if not (REAL / folder).is_dir():
        print("   absent: skipped")
        return
    dets, t_det = detections(key, cache)
    counts = {k: v for k, v in dets.counts().items() if v}
    sub = "" if FULL or key not in STRIDE else f" (every {STRIDE[key]}nd image; --full for all)"
    print(f"   detection: {len(dets.views)} images{sub}, {counts}" + (f", {t_det:.1f} s" if t_det else " (cached)"))
    t0 = time.perf_counter()
    try:
        data, rejected = from_detections(dets, folder)
        res = calibrate(data, models, rejected=rejected, cross_validate=False, n_views_total=len(dets.views))
    except CamcharError as e:
        print(f"   not calibrated: {e}")
        return
    print(f"   {res.data_summary['n_views_used']} of {res.data_summary['n_views_total']} views used, "
          f"{res.data_summary['n_outliers']} outlier points; fits {time.perf_counter() - t0:.1f} s")
    for r in res.data_summary["rejected"]:
        print(f"     left out {Path(r['image']).name}: {r['reason']}")
    for w in res.warnings:
        if "left out" not in w:
            print(f"     warning: {w}")
    print(f"   {'model':14s} {'views':>5s} {'rms/pt':>7s} {'rms/xy':>7s} {'fx':>8s} {'fy':>8s} {'cx':>7s} {'cy':>7s}")
    for name, fr in res.fits.items():
        m = fr.model
        fx, fy, cx, cy = (m.params[:4] if fr.kind == "pixel" and m.name != "mrcal" else
                          (np.r_[1 / m.params[0], 1 / m.params[m.n_terms + 1], m.origin] if fr.kind == "angle"
                           else m.params[:4]))
        print(f"   {name:14s} {fr.data.n_views:5d} {fr.rms_per_point_px:7.3f} {fr.rms_per_coordinate_px:7.3f} "
              f"{fx:8.2f} {fy:8.2f} {cx:7.2f} {cy:7.2f}")
        rms, K, how = opencv_direct(fr)
        if K is not None:
            print(f"   {'  OpenCV':14s} {fr.data.n_views:5d} {rms:7.3f} {rms / np.sqrt(2):7.3f} {K[0, 0]:8.2f} "
                  f"{K[1, 1]:8.2f} {K[0, 2]:7.2f} {K[1, 2]:7.2f}   ({how}; "
                  f"fx differs {100 * (fx / K[0, 0] - 1):+.3f} %)")
        elif how:
            print(f"     OpenCV direct: {how}")
        for w in fr.warnings[:2]:
            print(f"     {name}: {w}")


def main():
    warnings.simplefilter("ignore", DeprecationWarning)
    t_start = time.perf_counter()
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    cache = None
    if "--cache" in sys.argv:
        cache = Path(sys.argv[sys.argv.index("--cache") + 1])
        args = [a for a in args if a != str(cache)]
    if not REAL.is_dir():
        print(f"no real photo sets at {REAL}: nothing to do")
        return
    for key in args or SETS:
        run(key, cache)
    print(f"== done in {time.perf_counter() - t_start:.1f} s")


if __name__ == "__main__":
    main()
