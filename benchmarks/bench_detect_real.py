"""Per-image detection CPU on the real photo sets: camchar's ``detect_chessboard`` against
``cv2.findChessboardCornersSB`` with default flags, both with one OpenCV thread in this process.

For every real chessboard set in ``../shared/data/real`` (geometry from each set's
``meta.json``): views found by each, and the median and total CPU time per image
(``time.process_time``, one OpenCV thread: ``cv2.setNumThreads(1)``), images decoded before
timing. Each image is timed in alternation (SB, camchar, SB, camchar ...) over
``CAMCHAR_BENCH_ROUNDS`` rounds (default 3) and its best round kept, so a busy shared machine
moves both figures alike. Target: camchar's total per set at most 1.0x SB's (aim: 0.5x), with
at least as many views found. Also prints which of camchar's paths found each view (board
region, downscaled or not, or full frame; classic or SB) and the CPU of the region search alone.

After the chessboard sets, the ChArUco sets: camchar's ``detect_charuco`` against OpenCV's
``cv2.aruco.CharucoDetector(board).detectBoard(gray)`` with default parameters (the plain
script), timed the same way (alternating, best of ``CAMCHAR_BENCH_ROUNDS``, images decoded
before timing), with the views and corners each found. Target: camchar's CPU at most 0.7x
the plain detector's, with at least as many corners; also prints which marker-search path
(:func:`camchar.detect.charuco.find_markers`) each view took.

    .venv/bin/python benchmarks/bench_detect_real.py [--profile SET] [--steps SET] [--charuco]

``CAMCHAR_BENCH_SETS`` (comma list of set labels, e.g. ``bouguet,gopro``) limits the sets;
``--profile SET`` prints a cProfile of camchar's detection on that set; ``--steps SET`` prints,
for each OpenCV pass of camchar's chessboard search (classic or SB, its flags, on a downscaled
or full-resolution board region or the whole image), how many images ran it, how many it found
and its CPU (one round); ``--charuco`` runs the ChArUco section only. Exits 0; a set that is
absent is skipped with the reason.
"""

from __future__ import annotations

import cProfile
import json
import os
import pstats
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from camchar.targets import Board

REAL = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "real"
ROUNDS = int(os.environ.get("CAMCHAR_BENCH_ROUNDS", "3"))

#: label -> (set folder, image glob inside it, subset key in meta.json or None, lens kind).
#: The lens kind picks the OpenCV script's calibration (pinhole calibrateCamera or cv2.fisheye).
SET_FILES = {
    "bouguet": ("bouguet-calib-example", "Image*.tif", None, "pinhole"),
    "stereo-left": ("opencv-stereo-9x6", "left*.jpg", None, "pinhole"),
    "stereo-right": ("opencv-stereo-9x6", "right*.jpg", None, "pinhole"),
    "lo3-iphone": ("lo3-iphone-12x12", "calibration/*.jpg", "calibration", "pinhole"),
    "gopro": ("gopro-hero3-fisheye", "*.JPG", None, "fisheye"),
    "fish_1": ("ocamcalib-fisheye", "fish_1/*.jpg", "fish_1", "fisheye"),
    "fish_2": ("ocamcalib-fisheye", "fish_2/*.jpg", "fish_2", "fisheye"),
    "jevois": ("jevois-fisheye120", "*.jpg", None, "fisheye"),
    "rosi-charuco": ("rosi-industrial-calibration", "charuco_5x7/images/*.png", "charuco_5x7", "pinhole"),
    "rosi-circles": ("rosi-industrial-calibration", "mcircle_10x10/images/*.png", "mcircle_10x10", "pinhole"),
}


@dataclass
class RealSet:
    """One real photo set: its images and its board, read from ``meta.json``."""

    label: str
    folder: Path
    files: list[Path]
    board: Board
    lens: str
    squares: tuple[int, int] = (0, 0)  # ChArUco squares (cols, rows)
    notes: list[str] = field(default_factory=list)


def _board_from_meta(meta: dict, subset: str | None) -> tuple[Board, tuple[int, int]]:
    sub = meta.get("subsets", {}).get(subset, {}) if subset else {}
    pat = sub.get("pattern") or meta["pattern"]
    kind = pat["type"].lower()
    if "charuco" in kind:
        sq = tuple(pat["squares_cols_rows"])
        return (Board("charuco", sq[0] - 1, sq[1] - 1, pat["square_m"], marker_size_m=pat["marker_m"],
                      dictionary=pat["dictionary"].split()[0]), sq)
    if "circle" in kind:
        rows, cols = pat["grid_rows_cols"]
        return Board("dots", cols, rows, pat["spacing_m"]), (0, 0)
    cols, rows = pat["inner_corners_cols_rows"]
    mm = sub.get("square_size_mm", pat.get("square_size_mm")) or 1000.0  # unit squares when unstated
    return Board("chessboard", cols, rows, mm / 1000.0), (0, 0)


def real_sets(labels=None) -> tuple[list[RealSet], list[str]]:
    """The real sets present (``labels``: a subset of :data:`SET_FILES`), and why others are skipped.

    The lo3-iphone calibration subset keeps its landscape images only (its meta.json: the
    three portrait ones need a rotation before a joint calibration).
    """
    want = labels or [s for s in os.environ.get("CAMCHAR_BENCH_SETS", "").split(",") if s] or list(SET_FILES)
    out, skipped = [], []
    for label in want:
        if label not in SET_FILES:
            skipped.append(f"{label}: unknown set (known: {', '.join(SET_FILES)})")
            continue
        name, pattern, subset, lens = SET_FILES[label]
        folder = REAL / name
        if not (folder / "meta.json").is_file():
            skipped.append(f"{label}: {folder} not present")
            continue
        meta = json.loads((folder / "meta.json").read_text())
        files = sorted(folder.glob(pattern))
        notes = []
        if label == "lo3-iphone":
            portrait = set(meta["subsets"]["calibration"].get("portrait_1200x1600", []))
            files = [f for f in files if f.name not in portrait]
            notes.append(f"{len(portrait)} portrait images left out")
        if not files:
            skipped.append(f"{label}: no {pattern} in {folder}")
            continue
        board, squares = _board_from_meta(meta, subset)
        out.append(RealSet(label, folder, files, board, lens, squares, notes))
    return out, skipped


def read_gray(path: Path) -> np.ndarray:
    return cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)


def _cpu(fn, *args):
    t = time.process_time()
    r = fn(*args)
    return time.process_time() - t, r


def _sb(gray, board):
    ok, _ = cv2.findChessboardCornersSB(gray, (board.cols, board.rows))
    return bool(ok)


def _camchar(gray, board):
    from camchar.detect.chessboard import detect_chessboard

    return detect_chessboard(gray, board.cols, board.rows, board.spacing_m)


def bench_set(s: RealSet, rounds: int = ROUNDS) -> dict:
    """Per-image best-of-``rounds`` CPU seconds of SB and camchar, and what each found."""
    from camchar.detect.locate import chessboard_regions

    imgs = [read_gray(f) for f in s.files]
    t_sb = np.full(len(imgs), np.inf)
    t_cc = np.full(len(imgs), np.inf)
    t_loc = np.full(len(imgs), np.inf)
    found_sb, found_cc, how = [False] * len(imgs), [False] * len(imgs), [""] * len(imgs)
    for _ in range(rounds):
        for i, g in enumerate(imgs):
            dt, ok = _cpu(_sb, g, s.board)
            t_sb[i], found_sb[i] = min(t_sb[i], dt), ok
            dt, det = _cpu(_camchar, g, s.board)
            t_cc[i], found_cc[i] = min(t_cc[i], dt), det.usable
            how[i] = det.meta.get("detector", "not found") if det.usable else "not found"
            dt, _ = _cpu(chessboard_regions, g, s.board.n_points)
            t_loc[i] = min(t_loc[i], dt)
    return {"n": len(imgs), "sb": t_sb, "camchar": t_cc, "locate": t_loc, "found_sb": sum(found_sb),
            "found_camchar": sum(found_cc), "how": how,
            "lost": [s.files[i].name for i in range(len(imgs)) if found_sb[i] and not found_cc[i]]}


def _path_counts(how: list[str]) -> str:
    """``"path n; path n"``: how many images each of camchar's paths found."""
    paths: dict[str, int] = {}
    for k in how:
        paths[k] = paths.get(k, 0) + 1
    return "; ".join(f"{k} {n}" for k, n in sorted(paths.items()))


def print_set(s: RealSet, r: dict) -> None:
    w, h = read_gray(s.files[0]).shape[::-1]
    ratio = r["camchar"].sum() / r["sb"].sum()
    print(f"{s.label:13s} {r['n']:3d} x {w}x{h} {s.board.cols}x{s.board.rows}: found SB {r['found_sb']:2d}, "
          f"camchar {r['found_camchar']:2d} | CPU ms/image SB {1e3 * r['sb'].mean():6.1f} "
          f"(median {1e3 * np.median(r['sb']):5.1f}), camchar {1e3 * r['camchar'].mean():6.1f} "
          f"(median {1e3 * np.median(r['camchar']):5.1f}; region search {1e3 * r['locate'].mean():4.1f}) "
          f"-> ratio {ratio:.2f} [target <= 1.0, aim <= 0.5] {'OK' if ratio <= 1.0 else 'MISSED'}")
    print(f"{'':13s} camchar's paths: " + _path_counts(r["how"]))
    slow = np.argsort(r["camchar"])[::-1][:3]
    print(f"{'':13s} slowest for camchar: " + ", ".join(
        f"{s.files[i].name} {1e3 * r['camchar'][i]:.0f} ms (SB {1e3 * r['sb'][i]:.0f})" for i in slow))
    if r["lost"]:
        print(f"{'':13s} found by SB only: {', '.join(r['lost'])}")


def _plain_charuco(gray, detector):
    _, ids, _, _ = detector.detectBoard(gray)
    return 0 if ids is None else len(ids)


def _camchar_charuco(gray, board):
    from camchar.detect.charuco import detect_charuco

    return detect_charuco(gray, board)


def bench_charuco_set(s: RealSet, rounds: int = ROUNDS) -> dict:
    """Per-image best-of-``rounds`` CPU seconds of the plain CharucoDetector and of camchar,
    and the corners each found (camchar: of its usable views)."""
    from camchar.synth.patterns import charuco_board

    plain = cv2.aruco.CharucoDetector(charuco_board(s.board))
    imgs = [read_gray(f) for f in s.files]
    t_pl = np.full(len(imgs), np.inf)
    t_cc = np.full(len(imgs), np.inf)
    n_pl, n_cc, how = [0] * len(imgs), [0] * len(imgs), [""] * len(imgs)
    _plain_charuco(imgs[0], plain), _camchar_charuco(imgs[0], s.board)  # imports and caches, untimed
    for _ in range(rounds):
        for i, g in enumerate(imgs):
            dt, n_pl[i] = _cpu(_plain_charuco, g, plain)
            t_pl[i] = min(t_pl[i], dt)
            dt, det = _cpu(_camchar_charuco, g, s.board)
            t_cc[i] = min(t_cc[i], dt)
            n_cc[i] = det.n_points if det.usable else 0
            how[i] = det.meta.get("path", "")
    return {"n": len(imgs), "plain": t_pl, "camchar": t_cc, "corners_plain": np.array(n_pl),
            "corners_camchar": np.array(n_cc), "how": how}


def print_charuco_set(s: RealSet, r: dict, min_corners: int = 6) -> None:
    w, h = read_gray(s.files[0]).shape[::-1]
    ratio = r["camchar"].sum() / r["plain"].sum()
    npl, ncc = r["corners_plain"], r["corners_camchar"]
    ok = ratio <= 0.7 and ncc.sum() >= npl[npl >= min_corners].sum()
    print(f"{s.label:13s} {r['n']:3d} x {w}x{h} {s.board.cols}x{s.board.rows}: views (>= {min_corners} corners) "
          f"plain {int((npl >= min_corners).sum()):2d}, camchar {int((ncc >= min_corners).sum()):2d} | corners plain "
          f"{int(npl.sum())} ({int(npl[npl >= min_corners].sum())} in those views), camchar {int(ncc.sum())} | "
          f"CPU ms/image plain {1e3 * r['plain'].mean():5.1f} (median {1e3 * np.median(r['plain']):5.1f}), camchar "
          f"{1e3 * r['camchar'].mean():5.1f} (median {1e3 * np.median(r['camchar']):5.1f}) -> ratio {ratio:.2f} "
          f"[target <= 0.7, corners >= plain's] {'OK' if ok else 'MISSED'}")
    print(f"{'':13s} camchar's marker search: " + _path_counts(r["how"]))
    fewer = [s.files[i].name for i in range(r["n"]) if ncc[i] < npl[i] and npl[i] >= min_corners]
    if fewer:
        print(f"{'':13s} fewer corners than plain: {', '.join(fewer)}")


def charuco_section(sets: list[RealSet]) -> None:
    sets = [s for s in sets if s.board.pattern == "charuco"]
    print(f"== ChArUco detection, CPU per image, one OpenCV thread, best of {ROUNDS} alternating rounds: "
          f"camchar detect_charuco vs CharucoDetector(board).detectBoard (default parameters)")
    for s in sets:
        print_charuco_set(s, bench_charuco_set(s))


def profile(label: str) -> None:
    (s,), _ = real_sets([label])
    imgs = [read_gray(f) for f in s.files]
    pr = cProfile.Profile(time.process_time)
    pr.enable()
    for g in imgs:
        _camchar(g, s.board)
    pr.disable()
    pstats.Stats(pr).sort_stats("cumulative").print_stats(30)


_CLASSIC_FLAG_NAMES = {0: "histogram", cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE: "adaptive"}
_SB_FLAG_NAMES = {0: "default", cv2.CALIB_CB_NORMALIZE_IMAGE: "normalise", cv2.CALIB_CB_EXHAUSTIVE: "exhaustive"}


def _where(crop, whole) -> str:
    if crop.image.shape == whole.shape and not crop.offset.any():
        return "whole image"
    return "region, downscaled" if crop.scale < 1.0 else "region"


def step_tally(label: str) -> None:
    """Runs, finds and CPU of each OpenCV pass of ``detect_chessboard`` on one set (one round).

    The passes are counted by wrapping the search's own calls (classic, SB on a region, SB on
    the whole image), so the tally follows :data:`camchar.detect.chessboard._REGION_STEPS` and
    the full-frame fallbacks as they are.
    """
    import camchar.detect.chessboard as cb

    (s,), _ = real_sets([label])
    imgs = [read_gray(f) for f in s.files]
    tally: dict[str, list] = {}  # pass -> [runs, found, cpu_s]
    inner = []  # SB passes already counted as a region pass

    def count(key, dt, found):
        t = tally.setdefault(key, [0, 0, 0.0])
        t[0], t[1], t[2] = t[0] + 1, t[1] + bool(found), t[2] + dt

    def classic(crop, cols, rows, whole, flags=cb.CLASSIC_FLAGS):
        dt, r = _cpu(lambda: orig[0](crop, cols, rows, whole, flags=flags))
        count(f"classic {_CLASSIC_FLAG_NAMES.get(flags, flags)} ({_where(crop, whole)})", dt, r[0] is not None)
        return r

    def sb_region(crop, cols, rows, whole, flags):
        inner.append(1)
        dt, r = _cpu(orig[1], crop, cols, rows, whole, flags)
        inner.pop()
        count(f"SB {_SB_FLAG_NAMES.get(flags, flags)} ({_where(crop, whole)})", dt, r is not None)
        return r

    def sb(gray, cols, rows, flags):
        dt, r = _cpu(orig[2], gray, cols, rows, flags)
        if not inner:
            count(f"SB {_SB_FLAG_NAMES.get(flags, flags)} (whole image)", dt, r is not None)
        return r

    orig = (cb._classic, cb._sb_region, cb._sb)
    cb._classic, cb._sb_region, cb._sb = classic, sb_region, sb
    try:
        total = sum(_cpu(_camchar, g, s.board)[0] for g in imgs)
    finally:
        cb._classic, cb._sb_region, cb._sb = orig
    print(f"== {label}: {len(imgs)} images, camchar {1e3 * total / len(imgs):.1f} ms CPU per image; OpenCV passes "
          f"(runs, found, CPU total and per run, share of camchar's CPU):")
    for key, (runs, found, cpu) in sorted(tally.items(), key=lambda kv: -kv[1][2]):
        print(f"  {key:40s} runs {runs:3d} found {found:3d}  {1e3 * cpu:7.1f} ms ({1e3 * cpu / runs:5.1f} per run, "
              f"{100 * cpu / total:4.1f} %)")


def main() -> int:
    cv2.setNumThreads(1)
    if "--profile" in sys.argv:
        profile(sys.argv[sys.argv.index("--profile") + 1])
        return 0
    if "--steps" in sys.argv:
        step_tally(sys.argv[sys.argv.index("--steps") + 1])
        return 0
    sets, skipped = real_sets()
    for why in skipped:
        print(f"skipped {why}")
    if "--charuco" in sys.argv:
        charuco_section(sets)
        return 0
    all_sets, sets = sets, [s for s in sets if s.board.pattern == "chessboard"]
    print(f"== chessboard detection, CPU per image, one OpenCV thread, best of {ROUNDS} alternating rounds "
          f"(load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    tot = {"sb": 0.0, "camchar": 0.0}
    for s in sets:
        r = bench_set(s)
        tot["sb"] += r["sb"].sum()
        tot["camchar"] += r["camchar"].sum()
        print_set(s, r)
    if sets:
        print(f"== all sets: camchar {tot['camchar']:.2f} s CPU, SB {tot['sb']:.2f} s: ratio "
              f"{tot['camchar'] / tot['sb']:.2f}")
    charuco_section(all_sets)
    return 0


if __name__ == "__main__":
    sys.exit(main())
