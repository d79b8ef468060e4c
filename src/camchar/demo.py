"""The demonstration chain behind ``camchar demo`` and ``make demo``.

SYNOPSIS
--------
::

    from camchar.demo import run_demo
    outcome = run_demo("demo-output", force=True, quick=True)
    print(outcome.report, [s.line() for s in outcome.skipped])

Everything runs on synthetic data generated on the fly, through the library functions the
commands use: an eyecam-like camera (the ``eyecam`` synth preset) photographs a chessboard set
and a dot-grid set, which are detected and calibrated (``DIR/calibration``,
``DIR/calibration-dots``); Experiment-2-like LED images are rendered and analysed
(``DIR/colour``); an LED is chosen for a mission with the calibrated angle per pixel
(``DIR/visibility``); then the report is built from those files (``DIR/report.pdf``).
A step whose library piece is missing or fails is not faked: it is written to
``DIR/skipped.json`` with the reason, and the report lists it.
"""

from __future__ import annotations

import shutil
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from camchar.errors import OutputExistsError
from camchar.io.atomic import atomic_write_json
from camchar.reports.results import Skipped

__all__ = ["DemoOutcome", "run_demo", "STEPS", "MISSION"]

#: The demo mission for ``led choose``.
MISSION = {"altitude_km": 1.0, "range_m": 50.0, "background": "day"}


@dataclass
class DemoOutcome:
    out_dir: Path
    report: Path | None
    skipped: list[Skipped] = field(default_factory=list)
    timings_s: dict[str, float] = field(default_factory=dict)


class _Unavailable(Exception):
    """A library piece the step needs is not in this build."""


def _need(module: str, *names: str):
    import importlib

    try:
        mod = importlib.import_module(module)
    except ImportError as e:
        raise _Unavailable(f"{module} cannot be imported ({e})") from None
    missing = [n for n in names if not hasattr(mod, n)]
    if missing:
        raise _Unavailable(f"{module} has no {', '.join(missing)}")
    return [getattr(mod, n) for n in names]


# --- steps ----------------------------------------------------------------------------------
_BOARDS = {"chessboard": ("chessboard", 9, 6, 0.026), "dots": ("dots", 7, 5, 0.03)}
_EXPORT_FORMATS = ("imagecal", "opencv", "mrcal", "ros")


def _export_models(res, out: Path) -> None:
    """Each fitted model in every format it can be expressed in (as ``camchar calibrate`` does)."""
    try:
        from camchar.calib.formats import FORMATS_FOR_MODEL, output_name, write_model
    except ImportError as e:
        res.warnings.append(f"model files not written: camchar.calib.formats unavailable ({e})")
        return
    for name, fr in res.fits.items():
        for fmt in FORMATS_FOR_MODEL(fr.model):
            if fmt not in _EXPORT_FORMATS:
                continue
            fn = output_name(name, fmt)
            try:
                write_model(out / fn, fr.model, fmt, force=True)
                fr.files[fmt] = fn
            except Exception as e:  # noqa: BLE001 - one failing format must not lose the others
                res.warnings.append(f"{name}: {fmt} not written ({e})")


def _calibration(out: Path, pattern: str, quick: bool, seed: int, notes: list[Skipped]) -> None:
    (calibrate,) = _need("camchar.calib.calibrate", "calibrate")
    (preset_camera,) = _need("camchar.synth.cameras", "preset_camera")
    from camchar.calib.inputs import from_detections
    from camchar.targets import Board

    board = Board(*_BOARDS[pattern])
    n = 8 if quick else 16
    cam = preset_camera("eyecam")
    try:
        (render_calibration_set,) = _need("camchar.synth", "render_calibration_set")
        (detect_images,) = _need("camchar.detect", "detect_images")
    except _Unavailable as e:
        # Honest fallback: feature positions projected through the eyecam preset with 0.2 px
        # noise stand in for rendered and detected images; the report says so.
        notes.append(Skipped(f"{out.name} images and detection",
                             f"not run ({e}); calibrated from synthetic feature positions (eyecam preset, "
                             "0.2 px noise) instead of rendered images"))
        data = _synthetic_observations(cam, board, n, seed)
        res = calibrate(data, ("heikkila", "poly1", "poly3", "opencv5"), cross_validate=not quick)
    else:
        from camchar.detect.result import save_detections

        images = out / "images"
        render_calibration_set(cam, board, n, seed, images, force=True)
        dets = detect_images(sorted(images.glob("*.png")), board)
        save_detections(out / "detections.json", dets, force=True)
        data, rejected = from_detections(dets, str(images))
        data.meta["source"] = f"{len(dets.views)} synthetic eyecam images ({pattern}), camchar demo"
        res = calibrate(data, ("heikkila", "poly1", "poly3", "opencv5"), rejected=rejected,
                        n_views_total=len(dets.views), cross_validate=not quick)
    _export_models(res, out)
    res.save(out / "calibration.json", force=True)


def _synthetic_observations(cam, board, n: int, seed: int):
    from camchar.calib.bundle import synthetic_data
    from camchar.synth.poses import sample_poses

    poses = sample_poses(cam, board, n, seed=seed)
    P = np.array([[*p.rvec, *p.tvec] for p in poses], dtype=float)
    data = synthetic_data(cam, board, P, noise_px=0.2, seed=seed,
                          names=[f"synthetic-{board.pattern}-{i:02d}" for i in range(len(poses))])
    data.meta["board"] = board
    data.meta["source"] = f"{len(poses)} synthetic {board.pattern} views (projected points, no images)"
    return data


def _colour(out: Path, quick: bool, seed: int, notes: list) -> None:
    (write_experiment2,) = _need("camchar.synth.led_scene", "write_experiment2")
    (analyse,) = _need("camchar.colour", "analyse_manifest")
    images = out / "images"
    truth = write_experiment2(images, camera="eyecam", seed=seed, force=True)
    analyse(truth["manifest"], out, force=True)


def _visibility(out: Path, quick: bool, seed: int, notes: list) -> None:
    (visibility_report, write_visibility) = _need("camchar.atmosphere.visibility", "visibility_report",
                                                  "write_visibility")
    (get_camera, get_background, camera_from_calibration) = _need(
        "camchar.atmosphere.observer", "get_camera", "get_background", "camera_from_calibration")
    cam = get_camera("eyecam")
    model = out.parent / "calibration" / "heikkila.cameramodel"
    if model.is_file():  # this camera's angle per pixel, from the demo's own calibration
        cam = camera_from_calibration(cam, model)
    bg = get_background(MISSION["background"])
    report = visibility_report(MISSION["altitude_km"], MISSION["range_m"], cam, bg)
    write_visibility(out, report, force=True)


#: Demo steps in order: output sub-folder -> function(out_dir, quick, seed, notes).
STEPS: dict[str, Callable[[Path, bool, int, list], None]] = {
    "calibration": lambda o, q, s, n: _calibration(o, "chessboard", q, s, n),
    "calibration-dots": lambda o, q, s, n: _calibration(o, "dots", q, s + 1, n),
    "colour": _colour,
    "visibility": _visibility,
}


def run_demo(out_dir: str | Path, force: bool = False, quick: bool = False, seed: int = 0,
             log: Callable[[str], None] | None = None) -> DemoOutcome:
    """Run every demo step into ``out_dir`` and build ``out_dir/report.pdf``.

    Raises
    ------
    OutputExistsError
        When ``out_dir`` exists and is not empty and ``force`` is false.
    """
    from camchar.reports import build_report

    log = log or (lambda s: None)
    out = Path(out_dir)
    if out.exists() and any(out.iterdir()):
        if not force:
            raise OutputExistsError("exists and is not empty; pass --force to replace the demo output", out)
        for name in [*STEPS, "report.pdf", "skipped.json"]:
            p = out / name
            if p.is_dir():
                shutil.rmtree(p)
            elif p.exists():
                p.unlink()
    out.mkdir(parents=True, exist_ok=True)
    outcome = DemoOutcome(out, None)
    for name, step in STEPS.items():
        t0 = time.perf_counter()
        sub = out / name
        sub.mkdir(exist_ok=True)
        try:
            step(sub, quick, seed, outcome.skipped)
            log(f"{name}: done ({time.perf_counter() - t0:.1f} s)")
        except _Unavailable as e:
            outcome.skipped.append(Skipped(name, f"could not run in this build: {e}"))
            log(f"{name}: skipped ({e})")
        except Exception as e:  # noqa: BLE001 - a failed step is reported, never hidden or faked
            outcome.skipped.append(Skipped(name, f"failed: {type(e).__name__}: {e}"))
            log(f"{name}: failed ({type(e).__name__}: {e})")
            (sub / "error.txt").write_text(traceback.format_exc())
        if sub.is_dir() and not any(sub.iterdir()):
            sub.rmdir()  # an empty folder would only be reported twice
        outcome.timings_s[name] = time.perf_counter() - t0
    atomic_write_json(out / "skipped.json", {
        "schema": "camchar.skipped/1",
        "skipped": [{"part": f"demo step {s.part}", "reason": s.reason} for s in outcome.skipped]})
    t0 = time.perf_counter()
    rep = build_report(out, out / "report.pdf", title="camchar demo: synthetic eyecam", force=True)
    outcome.timings_s["report"] = time.perf_counter() - t0
    outcome.report = rep.path
    outcome.skipped = rep.skipped
    return outcome
