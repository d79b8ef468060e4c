"""End-to-end calibration speed: ``camchar calibrate`` on 30 rendered eyecam images against a plain
serial OpenCV script (``findChessboardCornersSB`` + ``calibrateCamera``) on the same images.

Target (issue 3): camchar with three or more models in at most 0.7x the OpenCV script's wall
time on 2 cores (parallel detection must pay for the extra models). Prints both times, the
ratio, and where camchar's time goes. Rendering the images is not timed.

    .venv/bin/python benchmarks/bench_calib_e2e.py [--quick] [--keep DIR]
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from camchar.targets import Board

QUICK = "--quick" in sys.argv
N_VIEWS = 12 if QUICK else 30
BOARD = Board("chessboard", 9, 6, 0.026)
MODELS = "heikkila,poly1,poly3,opencv5"


def render(folder: Path) -> list[Path]:
    from camchar.synth import preset_camera, render_calibration_set

    if not (folder / "truth.json").exists():
        render_calibration_set(preset_camera("eyecam"), BOARD, N_VIEWS, 3, folder, supersample=2)
    return sorted(folder.glob("*.png"))


def opencv_script(paths):
    """What a user would write: read, SB detection, calibrateCamera (serial, OpenCV's own threads)."""
    objp = BOARD.object_points().astype(np.float32)
    obj, img, size = [], [], None
    for p in paths:
        g = cv2.imread(str(p), cv2.IMREAD_GRAYSCALE)
        size = (g.shape[1], g.shape[0])
        ok, c = cv2.findChessboardCornersSB(g, (BOARD.cols, BOARD.rows))
        if ok:
            obj.append(objp)
            img.append(c.reshape(-1, 2).astype(np.float32))
    rms, K, D, _, _ = cv2.calibrateCamera(obj, img, size, None, None)
    return rms, K, D, len(obj)


def camchar_library(paths, out: Path, cv: bool):
    """The CLI's pipeline as library calls, timed per stage."""
    from camchar.calib.calibrate import calibrate
    from camchar.calib.names import parse_models
    from camchar.calib.export import export_models
    from camchar.calib.inputs import from_detections
    from camchar.detect import detect_images, save_detections

    t = {}
    t0 = time.perf_counter()
    dets = detect_images(paths, BOARD, workers=2)
    t["detect (2 workers)"] = time.perf_counter() - t0
    t1 = time.perf_counter()
    data, rejected = from_detections(dets, str(paths[0].parent))
    res = calibrate(data, parse_models(MODELS), rejected=rejected, cross_validate=cv, n_views_total=len(dets.views))
    t["fit + diagnostics" + (" + cross-validation" if cv else "")] = time.perf_counter() - t1
    t2 = time.perf_counter()
    export_models(res, out, force=True)
    save_detections(out / "detections.json", dets, force=True)
    res.save(out / "calibration.json", force=True)
    t["export + json"] = time.perf_counter() - t2
    for name, fr in res.fits.items():
        t[f"  of which {name} fit"] = fr.fit_time_s
    return res, t, time.perf_counter() - t0


def detector_cost(folder: Path, paths, n=12):
    """Per image (one thread): time and corner error against the rendering's truth of plain SB,
    camchar's detector (SB with EXHAUSTIVE|ACCURACY|NORMALIZE + symmetry refinement), and SB
    with flags 0 (EXHAUSTIVE when that fails) + the same symmetry refinement (what detection could cost)."""
    from camchar.detect.chessboard import detect_chessboard
    from camchar.detect.ordering import canonical_order
    from camchar.detect.refine import CORNER_REFINERS, neighbour_spacing_px
    from camchar.synth import load_truth

    truth = {v["image"]: np.asarray(v["pixels"], float) for v in load_truth(folder).views}

    def sb(g, flags):
        ok, c = cv2.findChessboardCornersSB(g, (BOARD.cols, BOARD.rows), flags=flags)
        return c.reshape(-1, 2).astype(float) if ok else None

    def sb_sym(g):
        px = sb(g, 0)
        if px is None:
            px = sb(g, cv2.CALIB_CB_EXHAUSTIVE)
        if px is None:
            return None
        rad = np.clip(0.3 * neighbour_spacing_px(BOARD, px), 1.5, 5.0)
        return canonical_order(BOARD, CORNER_REFINERS["symmetric"](g, px, rad), g)

    def camchar(g):
        d = detect_chessboard(g, BOARD.cols, BOARD.rows)
        return d.pixels if d.status == "found" else None

    nt = cv2.getNumThreads()
    cv2.setNumThreads(1)
    ims = [(p.name, cv2.imread(str(p), cv2.IMREAD_GRAYSCALE)) for p in paths[:n]]
    out = {}
    for label, f in (("plain SB (flags 0), no refinement", lambda g: sb(g, 0)),
                     ("camchar detect_chessboard (SB EXHAUSTIVE|ACCURACY|NORMALIZE + symmetry)", camchar),
                     ("SB flags 0 (EXHAUSTIVE on failure), no ACCURACY, + camchar symmetry refinement", sb_sym)):
        errs, t0 = [], time.perf_counter()
        for name, g in ims:
            px = f(g)
            if px is not None and px.shape == truth[name].shape:
                e = np.linalg.norm(px - truth[name], axis=1)
                if np.median(e) > 5:  # SB's own corner order can be reversed
                    e = np.linalg.norm(px[::-1] - truth[name], axis=1)
                errs.append(e)
        dt = (time.perf_counter() - t0) / len(ims)
        rms = float(np.sqrt(np.mean(np.concatenate(errs) ** 2))) if errs else float("nan")
        out[label] = (dt, rms, len(errs))
    cv2.setNumThreads(nt)
    return out


def cli_subprocess(folder: Path, out: Path, extra=()):
    exe = Path(sys.executable).with_name("camchar")
    cmd = [str(exe) if exe.exists() else sys.executable, *([] if exe.exists() else ["-m", "camchar.cli"]),
           "--quiet", "calibrate", str(folder), "--pattern", "chessboard", "--cols", "9", "--rows", "6",
           "--spacing", "0.026", "--out", str(out), "--models", MODELS, "--force", *extra]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    if r.returncode not in (0, 1):
        print("  camchar calibrate failed:", r.stderr.strip()[-500:])
    return dt, r.returncode


def main():
    t_start = time.perf_counter()
    keep = sys.argv[sys.argv.index("--keep") + 1] if "--keep" in sys.argv else None
    base = Path(keep) if keep else Path(tempfile.mkdtemp(prefix="bench_calib_e2e_"))
    folder = base / "images"
    print(f"== {N_VIEWS} rendered eyecam images (768x576, 9x6 chessboard) in {folder}; {os.cpu_count()} cores")
    t0 = time.perf_counter()
    paths = render(folder)
    print(f"  rendered in {time.perf_counter() - t0:.1f} s (not timed below)")
    # warm the file cache and the imports for both sides
    for p in paths:
        p.read_bytes()
    import camchar.calib.calibrate  # noqa: F401
    import camchar.detect.batch  # noqa: F401

    t0 = time.perf_counter()
    rms, K, D, n = opencv_script(paths)
    t_cv = time.perf_counter() - t0
    print(f"== plain serial OpenCV (SB + calibrateCamera, 5 params): {t_cv:.2f} s, {n} views, RMS {rms:.3f} px, "
          f"fx {K[0, 0]:.1f} cx {K[0, 2]:.1f} cy {K[1, 2]:.1f}")

    for cv in (True, False):
        res, parts, t_lib = camchar_library(paths, base / ("out-cv" if cv else "out"), cv)
        label = "with" if cv else "without"
        print(f"== camchar library pipeline, models {MODELS}, {label} cross-validation: {t_lib:.2f} s "
              f"-> ratio {t_lib / t_cv:.2f}x (target <= 0.7x) {'OK' if t_lib <= 0.7 * t_cv else 'MISSED'}")
        for k, v in parts.items():
            print(f"    {k}: {v:.2f} s")
        o5 = res.fits["opencv5"].model.params
        print(f"    opencv5 fx {o5[0]:.1f} cx {o5[2]:.1f} cy {o5[3]:.1f}; RMS/pt {res.fits['opencv5'].rms_per_point_px:.3f} "
              f"px; {res.data_summary['n_views_used']} views")

    print("== where detection time goes (per image, one thread; corner error against the rendering's truth):")
    cost = detector_cost(folder, paths)
    for k, (dt, rms, nf) in cost.items():
        print(f"    {k}: {dt * 1e3:.0f} ms, RMS corner error {rms:.3f} px ({nf} views)")
    dt_fast = list(cost.values())[2][0]
    rest = sum(v for k, v in parts.items() if not k.startswith("detect") and not k.startswith("  "))
    proj = len(paths) * dt_fast / 2 + rest
    print(f"    projected camchar total with the ACCURACY flag dropped (2 workers, no cross-validation): "
          f"{proj:.2f} s -> ratio {proj / t_cv:.2f}x")
    for extra, label in ((("--no-cv",), "--no-cv"),):
        dt, code = cli_subprocess(folder, base / "cli", extra)
        print(f"== camchar calibrate as a subprocess, {label}: {dt:.2f} s (incl. interpreter start and imports), "
              f"exit {code} -> ratio {dt / t_cv:.2f}x")
    print(f"== done in {time.perf_counter() - t_start:.1f} s")


if __name__ == "__main__":
    main()
