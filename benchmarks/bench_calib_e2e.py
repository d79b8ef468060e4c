"""End-to-end calibration speed: ``camchar calibrate`` on 30 rendered eyecam images against a plain
serial OpenCV script (``findChessboardCornersSB`` + ``calibrateCamera``) on the same images.

Target (camchar's speed requirement): camchar with three or more models in at most 0.7x the OpenCV script's wall
time on 2 cores (parallel detection must pay for the extra models). Both run the same way, as
a fresh Python process started from here (interpreter start and imports count for both), in
alternating rounds; the medians are compared (a shared machine's timings vary by 20 %).
Then the library pipeline (:mod:`camchar.pipeline`) is timed stage by stage, to show where
camchar's time goes.
Rendering the images is not timed.

What bounds camchar's time (2 cores): the interpreter with typer, rich, NumPy and OpenCV (no
SciPy: the fits use camchar's own Levenberg-Marquardt), the detection in worker processes
(while this process loads the fitting modules and mrcal), Heikkilä's fit and the outlier
screening (the other fits wait for it), the other fits, each followed by its model's files, in
worker processes, calibration.json and the results folder swapped into place; the stage
timings printed below say how long each takes on this machine.

    .venv/bin/python benchmarks/bench_calib_e2e.py [--quick] [--rounds N] [--keep DIR]
"""

from __future__ import annotations

import compileall
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as the CLI (before NumPy loads)

import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from camchar.targets import Board  # noqa: E402

QUICK = "--quick" in sys.argv
N_VIEWS = 12 if QUICK else 30
ROUNDS = int(sys.argv[sys.argv.index("--rounds") + 1]) if "--rounds" in sys.argv else (2 if QUICK else 5)
BOARD = Board("chessboard", 9, 6, 0.026)
MODELS = os.environ.get("CAMCHAR_BENCH_MODELS", "heikkila,poly1,poly3,opencv5")

#: What a user would write: read, SB detection (default flags), calibrateCamera; serial, with
#: OpenCV's own threading.
OPENCV_SCRIPT = """
import sys, glob, cv2, numpy as np
paths = sorted(glob.glob(sys.argv[1] + "/*.png"))
cols, rows, s = 9, 6, 0.026
objp = np.zeros((cols * rows, 3), np.float32)
objp[:, :2] = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2) * s
obj, img = [], []
for p in paths:
    g = cv2.imread(p, cv2.IMREAD_GRAYSCALE)
    ok, c = cv2.findChessboardCornersSB(g, (cols, rows))
    if ok:
        obj.append(objp)
        img.append(c)
rms, K, D, _, _ = cv2.calibrateCamera(obj, img, g.shape[::-1], None, None)
print(len(obj), rms, K[0, 0], K[0, 2], K[1, 2])
"""


def render(folder: Path) -> list[Path]:
    from camchar.synth import preset_camera, render_calibration_set

    if not (folder / "truth.json").exists():
        render_calibration_set(preset_camera("eyecam"), BOARD, N_VIEWS, 3, folder, supersample=2)
    return sorted(folder.glob("*.png"))


def run(cmd) -> tuple[float, subprocess.CompletedProcess]:
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    return time.perf_counter() - t0, r


def camchar_cmd(folder: Path, out: Path, extra=()):
    exe = Path(sys.executable).with_name("camchar")
    return [str(exe), "--quiet", "calibrate", str(folder), "--pattern", "chessboard", "--cols", "9", "--rows", "6",
            "--spacing", "0.026", "--out", str(out), "--models", MODELS, "--force", *extra]


def library_stages(folder: Path, out: Path):
    """The CLI's run as one library call (:func:`camchar.pipeline.run_calibration`, two
    worker processes, as the CLI), with the time of each of its stages."""
    from camchar.calib.names import parse_models
    from camchar.pipeline import run_calibration

    t0 = time.perf_counter()
    run = run_calibration([str(folder)], out, parse_models(MODELS), board=BOARD, workers=2, force=True)
    total = time.perf_counter() - t0
    names = {"inputs": "detect (2 worker processes; the fitting modules already loaded here)",
             "prepare": "Heikkila's fit + outlier screening", "fits":
             "other fits + diagnostics + cross-validation + model files (2 worker processes)",
             "save": "calibration.json", "commit": "results folder swapped into place"}
    t = {names.get(k, k): v for k, v in run.timings_s.items()}
    for name, fr in run.result.fits.items():
        t[f"  {name} fit (its worker's time)"] = fr.fit_time_s
    return run.result, run.detections, t, total


def main():
    t_start = time.perf_counter()
    keep = sys.argv[sys.argv.index("--keep") + 1] if "--keep" in sys.argv else None
    base = Path(keep) if keep else Path(tempfile.mkdtemp(prefix="bench_calib_e2e_"))
    folder = base / "images"
    print(f"== {N_VIEWS} rendered eyecam images (768x576, 9x6 chessboard) in {folder}; {os.cpu_count()} cores")
    t0 = time.perf_counter()
    paths = render(folder)
    print(f"  rendered in {time.perf_counter() - t0:.1f} s (not timed below)")
    for p in paths:  # warm the file cache
        p.read_bytes()
    # camchar's bytecode, as an installed package has it (NumPy's and OpenCV's are compiled at
    # install; an editable install under PYTHONDONTWRITEBYTECODE would compile camchar each run)
    import camchar
    compileall.compile_dir(Path(camchar.__file__).parent, quiet=1)
    script = base / "opencv_script.py"
    script.write_text(OPENCV_SCRIPT)
    runs = {"opencv": [], "camchar --no-cv": [], "camchar (with cross-validation)": []}
    cmds = {"opencv": [sys.executable, str(script), str(folder)],
            "camchar --no-cv": camchar_cmd(folder, base / "cli-nocv", ("--no-cv",)),
            "camchar (with cross-validation)": camchar_cmd(folder, base / "cli")}
    last = {}
    for _ in range(ROUNDS):
        for k, cmd in cmds.items():
            dt, r = run(cmd)
            if r.returncode not in (0, 1):
                print(f"  {k} failed (exit {r.returncode}): {r.stderr.strip()[-400:]}")
            runs[k].append(dt)
            last[k] = r
    n_cv, rms, fx, cx, cy = last["opencv"].stdout.split()
    print(f"== plain serial OpenCV script (SB + calibrateCamera, 5 params): {n_cv} views, RMS {float(rms):.3f} px, "
          f"fx {float(fx):.1f} cx {float(cx):.1f} cy {float(cy):.1f}")
    med = {k: statistics.median(v) for k, v in runs.items()}
    for k, v in runs.items():
        ratio = "" if k == "opencv" else (f" -> ratio {med[k] / med['opencv']:.2f}x (target <= 0.7x) "
                                          f"{'OK' if med[k] <= 0.7 * med['opencv'] else 'MISSED'}")
        print(f"   {k:34s} median {med[k]:.2f} s, min {min(v):.2f} s over {len(v)} runs{ratio}")

    res, dets, parts, total = library_stages(folder, base / "lib")
    print(f"== camchar.pipeline.run_calibration, models {MODELS} (in this process, imports already paid): "
          f"{total:.2f} s; {res.data_summary['n_views_used']} views of {len(dets.views)}")
    for k, v in parts.items():
        print(f"    {k}: {v:.2f} s")
    for name in ("heikkila", "opencv5"):
        if name in res.fits:
            p = res.fits[name].model.params
            print(f"    {name} fx {p[0]:.1f} cx {p[2]:.1f} cy {p[3]:.1f}; "
                  f"RMS/pt {res.fits[name].rms_per_point_px:.3f} px")
    how = {}
    for v in dets.views:
        how[v.meta.get("detector", v.status) if v.usable else v.status] = how.get(
            v.meta.get("detector", v.status) if v.usable else v.status, 0) + 1
    print("    detectors:", ", ".join(f"{k} {n}" for k, n in how.items()))
    print(f"== done in {time.perf_counter() - t_start:.1f} s")


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
