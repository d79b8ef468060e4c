"""Detection accuracy and speed against ground truth and against OpenCV in the same process.

Prints:
1. corner error of camchar's chessboard detector on synthetic eyecam images with 2 DN noise
   (targets: median <= 0.05 px, 95th percentile <= 0.15 px), with OpenCV's SB detector
   alone for comparison;
2. dot-centre error against both centre definitions (projected circle centre and centroid
   of the imaged ellipse; target 0.05 px median for the right one);
3. throughput of ``detect_chessboard`` against ``cv2.findChessboardCornersSB`` (same flags)
   on the same in-memory images (target ratio <= 1.2), and of the batch runner from files
   with 1 and 2 workers (speed-up);
4. found counts per real photo set, camchar against plain OpenCV (when ../shared exists);
5. a folder of 150 small images with no board (time per image).

Run: ``.venv/bin/python benchmarks/bench_detect.py`` (about a minute; exits 0).
"""

from __future__ import annotations

import glob
import os
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from camchar.detect.batch import detect_images
from camchar.detect.board import detect_board
from camchar.detect.chessboard import SB_FLAGS, detect_chessboard
from camchar.synth.cameras import preset_camera
from camchar.synth.poses import sample_poses
from camchar.synth.render import Renderer, RenderSettings
from camchar.synth.truth import feature_truth
from camchar.targets import Board

N_BLANK = 150  # the 1000-image case of the issue, scaled down to keep the benchmark short
REAL = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "real"


def render(cam, renderer, board, n, seed):
    rng = np.random.default_rng(seed)
    out = []
    for p in sample_poses(cam, board, n, seed=seed):
        out.append((renderer.render(board, p, RenderSettings(noise_dn=2.0), rng), feature_truth(cam, board, p)))
    return out


def stats(e):
    e = np.concatenate(e) if e else np.array([np.nan])
    return f"median {np.median(e):.4f} px, p95 {np.percentile(e, 95):.4f} px, max {e.max():.3f} px (n={e.size})"


def best_time(fn, repeat=3, clock=time.process_time):
    """Best of ``repeat`` runs; CPU time of this process by default (robust on a shared
    machine; valid for single-process runs only)."""
    best = np.inf
    for _ in range(repeat):
        t = clock()
        fn()
        best = min(best, clock() - t)
    return best


def main() -> int:
    t_start = time.perf_counter()
    cam = preset_camera("eyecam")
    t = time.perf_counter()
    renderer = Renderer(cam, 3)
    t_rays = time.perf_counter() - t
    board = Board("chessboard", 9, 6, 0.026)
    t = time.perf_counter()
    views = render(cam, renderer, board, 20, seed=1)
    t_render = (time.perf_counter() - t) / 20
    print(f"renderer: eyecam 768x576, 3x3 supersamples: rays {t_rays:.2f} s once, {t_render:.3f} s per image")

    # 1. chessboard accuracy
    ours, plain, missed = [], [], 0
    for img, truth in views:
        det = detect_chessboard(img, 9, 6)
        if not det.usable:
            missed += 1
            continue
        ours.append(np.linalg.norm(det.pixels - truth["pixels"], axis=1))
        raw = detect_chessboard(img, 9, 6, refine=None)
        plain.append(np.linalg.norm(raw.pixels - truth["pixels"], axis=1))
    print(f"\n1. chessboard 9x6, 20 eyecam views, 2 DN noise, blur 0.6 px: found {20 - missed}/20")
    print(f"   camchar (SB + symmetry refinement): {stats(ours)}   [targets 0.05 / 0.15]")
    print(f"   OpenCV SB alone:                   {stats(plain)}")

    # 2. dots
    dboard = Board("dots", 7, 5, 0.03)
    dviews = render(cam, renderer, dboard, 10, seed=2)
    print("\n2. dot grid 7x5 (dot diameter = spacing/2), 10 eyecam views, 2 DN noise")
    for refine in ("centroid", "ellipse", None):
        to_c, to_e, n = [], [], 0
        for img, truth in dviews:
            det = detect_board(img, dboard, refine=refine)
            if det.usable:
                n += 1
                to_c.append(np.linalg.norm(det.pixels - truth["pixels"], axis=1))
                to_e.append(np.linalg.norm(det.pixels - truth["centroid_pixels"], axis=1))
        name = refine or "OpenCV blob centres"
        print(f"   {name:20s} found {n}/10; vs projected centre: {stats(to_c)}")
        print(f"   {'':20s}             vs ellipse centroid: {stats(to_e)}")
    print("   -> detectors measure the centroid of the imaged dot; compare with centroid_pixels"
          " (Heikkilä-Silvén correction needed to get the projected centre)")

    # 3. throughput
    imgs = [v[0] for v in views]
    cv2.setNumThreads(1)  # one core each, so the comparison is like for like

    def run_cv():
        for im in imgs:
            cv2.findChessboardCornersSB(im, (9, 6), flags=SB_FLAGS)

    def run_ours():
        for im in imgs:
            detect_chessboard(im, 9, 6)

    def run_cv_default():
        for im in imgs:
            cv2.findChessboardCornersSB(im, (9, 6))

    t_cv = best_time(run_cv, 1)
    t_ours = best_time(run_ours, 1)
    t_cv0 = best_time(run_cv_default, 1)
    print("\n3. throughput, one process, one OpenCV thread, 20 images in memory (CPU time):")
    print(f"   cv2.findChessboardCornersSB: {1000 * t_cv / 20:.1f} ms/image; camchar detect_chessboard: "
          f"{1000 * t_ours / 20:.1f} ms/image; ratio {t_ours / t_cv:.2f}   [target <= 1.2]")
    print(f"   cv2.findChessboardCornersSB with default flags (no ACCURACY): {1000 * t_cv0 / 20:.1f} ms/image; "
          f"ratio {t_ours / t_cv0:.2f}   [target <= 1.0; real photo sets: benchmarks/bench_detect_real.py]")
    with tempfile.TemporaryDirectory() as d:
        files = []
        for k in range(2):
            for i, im in enumerate(imgs):
                f = Path(d) / f"{k}_{i:02d}.png"
                cv2.imwrite(str(f), im)
                files.append(f)

        def run_cv_files():
            for f in files:
                cv2.findChessboardCornersSB(cv2.imread(str(f), cv2.IMREAD_GRAYSCALE), (9, 6), flags=SB_FLAGS)

        t_cvf = best_time(run_cv_files, 1)
        t1 = best_time(lambda: detect_images(files, board, workers=1), 1)
        w1 = best_time(lambda: detect_images(files, board, workers=1), 1, time.perf_counter)
        w2 = best_time(lambda: detect_images(files, board, workers=2), 1, time.perf_counter)
        print(f"   from 40 PNG files (CPU time): OpenCV imread+detect {t_cvf:.2f} s; detect_images workers=1 "
              f"{t1:.2f} s (ratio {t1 / t_cvf:.2f})")
        print(f"   wall clock: workers=1 {w1:.2f} s, workers=2 {w2:.2f} s: speed-up {w1 / w2:.2f} on "
              f"{os.cpu_count()} cores (load average now {os.getloadavg()[0]:.1f}: the machine is shared)")
    cv2.setNumThreads(-1)

    # 4. real sets
    print("\n4. real photo sets: views found, camchar vs plain OpenCV (default flags)")
    if not REAL.is_dir():
        print(f"   skipped: {REAL} not present")
    else:
        sets = [
            ("opencv-stereo-9x6", "left*.jpg", Board("chessboard", 9, 6, 0.03)),
            ("opencv-stereo-9x6", "right*.jpg", Board("chessboard", 9, 6, 0.03)),
            ("bouguet-calib-example", "Image*.tif", Board("chessboard", 13, 12, 0.03)),
            ("gopro-hero3-fisheye", "*.JPG", Board("chessboard", 15, 9, 0.026)),
            ("rosi-industrial-calibration", "mcircle_10x10/images/*.png", Board("dots", 10, 10, 0.0254)),
            ("rosi-industrial-calibration", "charuco_5x7/images/*.png",
             Board("charuco", 4, 6, 0.036195, marker_size_m=0.018256)),
        ]
        for name, pat, b in sets:
            files = sorted(glob.glob(str(REAL / name / pat)))
            if not files:
                print(f"   {name}/{pat}: no files")
                continue
            dets = detect_images(files, b, workers=2)
            c = dets.counts()
            classic = sb = 0
            for f in files:
                im = cv2.imread(f, cv2.IMREAD_GRAYSCALE)
                if b.pattern == "chessboard":
                    classic += bool(cv2.findChessboardCorners(im, (b.cols, b.rows))[0])
                    sb += bool(cv2.findChessboardCornersSB(im, (b.cols, b.rows))[0])
                elif b.pattern == "dots":
                    classic += bool(cv2.findCirclesGrid(im, (b.cols, b.rows), flags=cv2.CALIB_CB_SYMMETRIC_GRID)[0])
                else:
                    cb = cv2.aruco.CharucoBoard((5, 7), b.spacing_m, b.marker_size,
                                                cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_6X6_250))
                    _, ids, _, _ = cv2.aruco.CharucoDetector(cb).detectBoard(im)
                    classic += ids is not None and len(ids) >= 6
            plain = f"classic {classic}, SB {sb}" if b.pattern == "chessboard" else f"OpenCV {classic}"
            print(f"   {name}/{pat} ({b.pattern} {b.cols}x{b.rows}): {len(files)} images; camchar "
                  f"{c['found']} found + {c['partial']} partial; plain {plain}")

    # 5. no-board folder
    with tempfile.TemporaryDirectory() as d:
        rng = np.random.default_rng(0)
        for i in range(N_BLANK):
            cv2.imwrite(str(Path(d) / f"{i:04d}.png"), rng.integers(0, 256, (120, 160), dtype=np.uint8))
        t = time.perf_counter()
        dets = detect_images([d], board, workers=2)
        dt = time.perf_counter() - t
        print(f"\n5. {N_BLANK} noise images 160x120 without a board: {dets.counts()['not-found']} not-found in "
              f"{dt:.1f} s wall ({1000 * dt / N_BLANK:.1f} ms/image, 2 workers)")
    print(f"\nbenchmark time {time.perf_counter() - t_start:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
