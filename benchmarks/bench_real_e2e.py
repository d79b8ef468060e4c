"""End-to-end speed on the real photo sets: ``camchar calibrate`` against the plain OpenCV script
a user would write for the same pattern, both timed as whole processes.

For every real set in ``../shared/data/real`` (see ``bench_detect_real.SET_FILES``; geometry
from each set's ``meta.json``), both commands run as fresh processes in alternating rounds
(OpenCV, camchar, OpenCV, camchar ...) on a folder of links to the set's images, so the
interpreter's start-up and the imports count for both. Printed per set: views found by each,
median wall and CPU seconds (the child's own user + system time, from ``os.wait4``), the
camchar/OpenCV ratio, and where camchar's time goes: the timed runs' own stage timings
(``calibrate --json`` prints them: detection by the two workers, Heikkila's fit and the
screening, the other models, the files; medians over the rounds), the start-up, imports and
exit beyond them, detection CPU per image in this process with one OpenCV thread, and each
model's fitting time. Start-up floors (the interpreter, ``import numpy, cv2``, ``camchar
--version``) are printed first.

The OpenCV scripts: chessboards ``findChessboardCornersSB`` (default flags) and
``calibrateCamera`` (``cv2.fisheye.calibrate`` for the fisheye sets, as OpenCV's own fisheye
sample; with ``CALIB_FIX_SKEW``, and re-run without the views it refuses); ChArUco
``cv2.aruco.CharucoDetector`` and ``calibrateCamera`` on views with 6 or more corners;
circle grids ``findCirclesGrid`` (symmetric) and ``calibrateCamera``.

Then video input: ``camchar detect --video X --every N`` against the same OpenCV loop
(``VideoCapture``, every N-th frame, ``findChessboardCornersSB``), in frames searched per
second, on a short MJPG video made from a real set's images in a temporary folder.

Environment: ``CAMCHAR_BENCH_ROUNDS`` (default 3) rounds per set; ``CAMCHAR_BENCH_SETS``
(comma list of set labels) limits the sets; ``CAMCHAR_BENCH_STAGES=0`` leaves out the stage
timings. Absent sets are skipped with the reason. Exits 0.

    .venv/bin/python benchmarks/bench_real_e2e.py
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as the CLI (before NumPy loads)

import json  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import cv2  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_detect_real import RealSet, real_sets  # noqa: E402

ROUNDS = int(os.environ.get("CAMCHAR_BENCH_ROUNDS", "3"))
STAGES = os.environ.get("CAMCHAR_BENCH_STAGES", "1") != "0"
CAMCHAR = Path(sys.executable).with_name("camchar")

#: The plain OpenCV script, one per pattern kind: what a user would write from OpenCV's tutorials.
OPENCV_SCRIPT = r'''
import glob, json, sys
import cv2, numpy as np
folder, kind, lens = sys.argv[1], sys.argv[2], sys.argv[3]
g = json.loads(sys.argv[4])
paths = sorted(glob.glob(folder + "/*"))
obj, img, size = [], [], None
if kind == "chessboard" or kind == "dots":
    cols, rows, s = g["cols"], g["rows"], g["spacing"]
    objp = np.zeros((cols * rows, 1, 3), np.float32)
    objp[:, 0, :2] = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2) * s
    for p in paths:
        im = cv2.imread(p, cv2.IMREAD_GRAYSCALE)
        size = im.shape[::-1]
        if kind == "chessboard":
            ok, c = cv2.findChessboardCornersSB(im, (cols, rows))
        else:
            ok, c = cv2.findCirclesGrid(im, (cols, rows), flags=cv2.CALIB_CB_SYMMETRIC_GRID)
        if ok:
            obj.append(objp)
            img.append(c.reshape(-1, 1, 2).astype(np.float32))
else:
    d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, g["dictionary"]))
    board = cv2.aruco.CharucoBoard(tuple(g["squares"]), g["spacing"], g["marker"], d)
    det = cv2.aruco.CharucoDetector(board)
    for p in paths:
        im = cv2.imread(p, cv2.IMREAD_GRAYSCALE)
        size = im.shape[::-1]
        cc, ids, _, _ = det.detectBoard(im)
        if ids is not None and len(ids) >= 6:
            o, i = board.matchImagePoints(cc, ids)
            obj.append(o.astype(np.float32))
            img.append(i.astype(np.float32))
n = len(obj)
if lens == "fisheye":
    flags = cv2.fisheye.CALIB_RECOMPUTE_EXTRINSIC | cv2.fisheye.CALIB_FIX_SKEW
    crit = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-6)
    while True:
        try:
            rms, K, D, _, _ = cv2.fisheye.calibrate(obj, img, size, None, None, flags=flags, criteria=crit)
            break
        except cv2.error as e:  # "CALIB_CHECK_COND - Ill-conditioned matrix for input array N": drop view N
            msg = str(e)
            if "input array" not in msg or len(obj) <= 3:
                rms, K = float("nan"), np.full((3, 3), np.nan)
                break
            k = int(msg.split("input array")[1].split()[0])
            del obj[k], img[k]
else:
    rms, K, D, _, _ = cv2.calibrateCamera(obj, img, size, None, None)
print(json.dumps({"found": n, "used": len(obj), "rms": rms, "fx": K[0, 0]}))
'''

#: The OpenCV loop over a video: every N-th frame, SB with default flags.
OPENCV_VIDEO = r'''
import sys, cv2
cap = cv2.VideoCapture(sys.argv[1])
every, cols, rows = int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
i = searched = found = 0
while True:
    ok, frame = cap.read()
    if not ok:
        break
    if i % every == 0:
        g = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
        searched += 1
        found += bool(cv2.findChessboardCornersSB(g, (cols, rows))[0])
    i += 1
print(searched, found)
'''


def run(cmd: list[str], env=None) -> tuple[float, float, int, str]:
    """``(wall s, CPU s, exit code, stdout)`` of one process (its CPU and that of the children it waited for)."""
    with tempfile.TemporaryFile("w+") as out:
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=env)
        _, status, ru = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t0
        p.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        return wall, ru.ru_utime + ru.ru_stime, p.returncode, out.read()


def geometry(s: RealSet) -> dict:
    b = s.board
    g = {"cols": b.cols, "rows": b.rows, "spacing": b.spacing_m}
    if b.pattern == "charuco":
        g.update(squares=list(s.squares), marker=b.marker_size, dictionary=b.dictionary)
    return g


def camchar_cmd(s: RealSet, folder: Path, out: Path) -> list[str]:
    b = s.board
    cmd = [str(CAMCHAR), "--quiet", "calibrate", str(folder), "--pattern", b.pattern, "--cols", str(b.cols),
           "--rows", str(b.rows), "--spacing", repr(b.spacing_m), "--out", str(out), "--force", "--json"]
    if b.pattern == "charuco":
        cmd += ["--marker-size", repr(b.marker_size), "--dictionary", b.dictionary]
    return cmd


def link_folder(s: RealSet, base: Path) -> Path:
    """A folder of links to the set's images (the same input for both commands)."""
    d = base / s.label
    d.mkdir(parents=True, exist_ok=True)
    for f in s.files:
        link = d / f.name
        if not link.exists():
            link.symlink_to(f)
    return d


def _stat(xs):
    return f"{statistics.median(xs):5.2f} s (min {min(xs):.2f}, max {max(xs):.2f})"


def time_set(s: RealSet, base: Path, script: Path) -> dict:
    folder = link_folder(s, base)
    cmds = {"opencv": [sys.executable, str(script), str(folder), s.board.pattern, s.lens, json.dumps(geometry(s))],
            "camchar": camchar_cmd(s, folder, base / f"{s.label}-out")}
    res = {k: {"wall": [], "cpu": [], "out": "", "rc": 0, "timings": []} for k in cmds}
    for _ in range(ROUNDS):
        for k, cmd in cmds.items():
            wall, cpu, rc, out = run(cmd)
            res[k]["wall"].append(wall)
            res[k]["cpu"].append(cpu)
            res[k]["out"], res[k]["rc"] = out, rc
            if k == "camchar":
                try:
                    res[k]["timings"].append(json.loads(out[out.index("{"):])["timings_s"])
                except (ValueError, KeyError):
                    pass
    if len(res["camchar"]["timings"]) != ROUNDS:  # an older camchar: no stage timings
        res["camchar"]["timings"] = []
    return res


def _views(res) -> tuple[str, str]:
    try:
        o = json.loads(res["opencv"]["out"].strip().splitlines()[-1])
        ocv = f"{o['found']} found, {o['used']} used, fx {o['fx']:.1f}"
    except (ValueError, IndexError, KeyError):
        ocv = f"failed (exit {res['opencv']['rc']}): {res['opencv']['out'].strip()[-200:]}"
    try:
        j = json.loads(res["camchar"]["out"][res["camchar"]["out"].index("{"):])
        d = j["data"]
        best = j["recommended"]["model"]
        fx = next(c["fx"] for c in j["comparison"] if c["model"] == best)
        cc = f"{d['n_views_used']} used of {d['n_views_total']}, {best} fx {fx:.1f}"
    except (ValueError, KeyError, StopIteration):
        cc = f"failed (exit {res['camchar']['rc']}): {res['camchar']['out'].strip()[-200:]}"
    return ocv, cc


#: The CLI's stages (``calibrate --json``'s ``timings_s``), as printed.
STAGE_NAMES = {"inputs": "read + detect, 2 worker processes",
               "prepare": "Heikkila's fit and the outlier screening",
               "fits": "every other model: fit, diagnostics, cross-validation, files; 2 workers",
               "save": "calibration.json", "commit": "results folder swapped in"}


def stages(s: RealSet, res: dict, out: Path) -> list[tuple[str, float]]:
    """Where camchar's time goes: detection CPU per image (one thread, in this process), then
    the timed runs' own account of their stages (median over the rounds of ``calibrate
    --json``'s ``timings_s``; start-up, imports and exit are the wall time beyond them), and
    each model's fitting time from the last run's ``calibration.json``."""
    from camchar.cli.common import keep_freed_memory
    from camchar.detect.board import detect_board

    keep_freed_memory()  # as the CLI's process and the detection workers it forks run
    t = []
    cv2.setNumThreads(1)
    c0 = time.process_time()
    grays = [cv2.imread(str(f), cv2.IMREAD_UNCHANGED) for f in s.files]
    t.append(("read images (CPU per image, one thread, this process)", (time.process_time() - c0) / len(s.files)))
    c0 = time.process_time()
    for g in grays:
        detect_board(g, s.board)
    t.append(("detect (CPU per image, one thread, this process)", (time.process_time() - c0) / len(s.files)))
    cv2.setNumThreads(-1)
    runs = res["camchar"]["timings"]
    if runs:
        rest = [w - sum(r.values()) for w, r in zip(res["camchar"]["wall"], runs)]
        t.append(("start-up, imports, exit (the run's wall time beyond its stages)", statistics.median(rest)))
        for k in runs[0]:
            t.append((f"{STAGE_NAMES.get(k, k)} (wall)", statistics.median(r.get(k, 0.0) for r in runs)))
    try:
        models = json.loads((out / "calibration.json").read_text())["models"]
        t += [(f"  {name} fit (its worker's time)", m["fit_time_s"]) for name, m in models.items()]
    except (OSError, ValueError, KeyError):
        pass
    return t


def startup() -> None:
    """Process start-up floors: the interpreter, the OpenCV script's imports, camchar's CLI."""
    cmds = {"python -c pass": [sys.executable, "-c", "pass"],
            "python -c 'import numpy, cv2' (the OpenCV script's imports)": [sys.executable, "-c", "import numpy, cv2"],
            "camchar --version (interpreter + CLI)": [str(CAMCHAR), "--version"],
            "camchar calibrate --help (the command's parser)": [str(CAMCHAR), "calibrate", "--help"]}
    times = {k: [] for k in cmds}
    for _ in range(max(ROUNDS, 3)):
        for k, c in cmds.items():
            times[k].append(run(c)[:2])
    print("== start-up, whole processes, median wall / CPU:")
    for k, v in times.items():
        print(f"   {k:60s} {statistics.median(w for w, _ in v):.3f} s / {statistics.median(c for _, c in v):.3f} s")


def video(base: Path, sets: list[RealSet]) -> None:
    s = next((x for x in sets if x.label == "stereo-left"), None) or next(
        (x for x in sets if x.board.pattern == "chessboard"), None)
    if s is None:
        print("== video: skipped (no real chessboard set present)")
        return
    every, repeat = 5, 5
    path = base / "video.avi"
    first = cv2.imread(str(s.files[0]))
    h, w = first.shape[:2]
    vw = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 25.0, (w, h))
    n = 0
    for f in s.files:
        im = cv2.imread(str(f))
        if im.shape[:2] != (h, w):
            continue
        for _ in range(repeat):
            vw.write(im)
            n += 1
    vw.release()
    script = base / "opencv_video.py"
    script.write_text(OPENCV_VIDEO)
    b = s.board
    cmds = {"opencv": [sys.executable, str(script), str(path), str(every), str(b.cols), str(b.rows)],
            "camchar": [str(CAMCHAR), "--quiet", "detect", "--video", str(path), "--every", str(every), "--pattern",
                        "chessboard", "--cols", str(b.cols), "--rows", str(b.rows), "--spacing", repr(b.spacing_m),
                        "--out", str(base / "video-dets.json"), "--force", "--json"]}
    walls = {k: [] for k in cmds}
    outs = {}
    for _ in range(ROUNDS):
        for k, c in cmds.items():
            wall, cpu, rc, out = run(c)
            walls[k].append((wall, cpu))
            outs[k] = (rc, out)
    searched = -(-n // every)
    print(f"== video: {n} frames {w}x{h} MJPG from {s.label} (each image {repeat} times), --every {every}: "
          f"{searched} frames searched")
    try:
        found = outs["opencv"][1].split()[1]
    except IndexError:
        found = "?"
    try:
        j = json.loads(outs["camchar"][1][outs["camchar"][1].index("{"):])
        cfound = j.get("counts", {}).get("found", j.get("found", "?"))
    except ValueError:
        cfound = f"? (exit {outs['camchar'][0]})"
    for k, v in walls.items():
        wall = statistics.median(x for x, _ in v)
        cpu = statistics.median(x for _, x in v)
        print(f"   {k:8s} found {found if k == 'opencv' else cfound}; median wall {wall:.2f} s, CPU {cpu:.2f} s: "
              f"{searched / wall:.1f} frames searched per second (whole process)")
    ratio = statistics.median(a[0] / b[0] for a, b in zip(walls["camchar"], walls["opencv"]))
    print(f"   camchar / OpenCV wall, pair by pair: {ratio:.2f}x")


def main() -> int:
    t_start = time.perf_counter()
    sets, skipped = real_sets()
    print(f"== real sets, {ROUNDS} alternating rounds each, {os.cpu_count()} cores, load average "
          f"{os.getloadavg()[0]:.1f} (a shared machine: compare the pair-by-pair ratios and the CPU figures)")
    for why in skipped:
        print(f"   skipped {why}")
    base = Path(tempfile.mkdtemp(prefix="bench_real_e2e_"))
    script = base / "opencv_script.py"
    script.write_text(OPENCV_SCRIPT)
    startup()
    for s in sets:
        res = time_set(s, base, script)
        ocv, cc = _views(res)
        w, h = cv2.imread(str(s.files[0]), cv2.IMREAD_GRAYSCALE).shape[::-1]
        pairs = [a / b for a, b in zip(res["camchar"]["wall"], res["opencv"]["wall"])]
        cpu_ratio = statistics.median(res["camchar"]["cpu"]) / statistics.median(res["opencv"]["cpu"])
        print(f"\n== {s.label}: {len(s.files)} x {w}x{h}, {s.board.pattern} {s.board.cols}x{s.board.rows}, "
              f"{s.lens} lens{'; ' + '; '.join(s.notes) if s.notes else ''}")
        print(f"   OpenCV script : {ocv}; wall {_stat(res['opencv']['wall'])}, "
              f"CPU {statistics.median(res['opencv']['cpu']):.2f} s")
        print(f"   camchar       : {cc}; wall {_stat(res['camchar']['wall'])}, "
              f"CPU {statistics.median(res['camchar']['cpu']):.2f} s")
        print(f"   ratio camchar/OpenCV: wall {statistics.median(pairs):.2f}x (pair by pair, "
              f"{min(pairs):.2f}-{max(pairs):.2f}), CPU {cpu_ratio:.2f}x")
        if STAGES:
            try:
                parts = stages(s, res, base / f"{s.label}-out")
            except Exception as e:  # noqa: BLE001 - a library API changed: say so, keep the rest
                print(f"   stages: skipped ({type(e).__name__}: {e})")
                continue
            print("   where camchar's time goes (medians of the timed runs, but the detection CPU):")
            for k, v in parts:
                print(f"     {k:62s} {1000 * v:8.1f} ms")
    video(base, sets)
    print(f"\n== done in {time.perf_counter() - t_start:.0f} s; files in {base}")
    return 0


if __name__ == "__main__":
    np.seterr(all="ignore")
    sys.exit(main())
