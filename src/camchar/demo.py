"""The demonstration chain behind ``camchar demo`` and ``make demo``.

SYNOPSIS
--------
::

    from camchar.demo import run_demo
    outcome = run_demo("demo-output", force=True, quick=True)
    print(outcome.report, [s.line() for s in outcome.skipped])

Everything runs on synthetic data generated on the fly, through the library functions the
commands use: a 150-degree fisheye outside the pinhole-distortion family (the ``fisheye150``
synth preset, Kannala-Brandt) photographs a chessboard set (9 x 6, 26 mm), so the data choose the
wide models; the study's eyecam (``eyecam`` preset) an asymmetric dot-grid set (4 x 11 circles);
the images are rendered
(``camchar.synth.render_calibration_set``), detected with two worker processes
(``camchar.detect.detect_images``, ``detections.json``), calibrated with heikkila, poly1, poly3,
opencv5, mrcal-splined (the last only where mrcal takes the board) and whatever the data add (a
wide lens: fisheye and higher polynomial orders) and exported
(``camchar.calib.export.export_models``) into ``DIR/calibration`` and ``DIR/calibration-dots``.
Experiment-2 LED images are rendered for the ``eyecam`` and ``consumer`` colour presets and
analysed together into ``DIR/colour/colour.json``; an LED is chosen for :data:`MISSION` with the
angle per pixel of the eyecam calibration's recommended model (``DIR/visibility``); then the
report is built from those files only (``DIR/report.pdf``). ``quick`` renders 8 views per set
and skips cross-validation and mrcal (for tests).

A step that fails is not faked: it is written to ``DIR/skipped.json`` with the reason (and
``DIR/<step>/error.txt`` with the traceback), and the report lists it.
"""

from __future__ import annotations

import shutil
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from camchar.errors import OutputExistsError
from camchar.io.atomic import atomic_write_json
from camchar.reports.results import Skipped

__all__ = ["DemoOutcome", "run_demo", "STEPS", "MISSION"]

#: The demo mission for ``led choose``: a follower 50 m behind its leader at 1 km under an overcast
#: sky (against a sunlit 8000 cd/m^2 day sky the eyecam saturates and sees no LED at all).
MISSION = {"altitude_km": 1.0, "range_m": 50.0, "background": "overcast"}


@dataclass
class DemoOutcome:
    out_dir: Path
    report: Path | None
    skipped: list[Skipped] = field(default_factory=list)
    timings_s: dict[str, float] = field(default_factory=dict)


# --- steps ----------------------------------------------------------------------------------
#: Calibration sets: output folder -> (board, seed offset). The dot grid is OpenCV's asymmetric
#: circle grid: a symmetric dot grid reads the same after a half turn, and one flipped view
#: poisons a fit (camchar.detect cannot always tell); the asymmetric layout has no such twin.
#: The chessboard set is seen through ``fisheye150``, a 150-degree Kannala-Brandt lens that the
#: pinhole-distortion fits (Heikkilä's, OpenCV's) cannot hold, so the data choose the wide models
#: and the model choice is a real one; the dot grid through the study's ``eyecam``, whose angle
#: per pixel the LED choice uses.
CALIB_SETS = {
    "calibration": (("chessboard", 9, 6, 0.026), 1, "fisheye150"),
    "calibration-dots": (("acircles", 4, 11, 0.02), 2, "eyecam"),
}
#: The calibration whose recommended model gives the LED choice its angle per pixel.
VISIBILITY_CALIBRATION = "calibration-dots"
#: Models fitted to each set (mrcal-splined adds the mrcal projection-uncertainty map).
CALIB_MODELS = ("heikkila", "poly1", "poly3", "opencv5", "mrcal-splined")

def _calibration(out: Path, name: str, quick: bool, seed: int, log) -> None:
    """Render the set to images, detect the board (2 workers), calibrate from the detections."""
    from camchar.calib.calibrate import calibrate
    from camchar.calib.export import export_models
    from camchar.calib.inputs import from_detections
    from camchar.detect import detect_images
    from camchar.detect.result import save_detections
    from camchar.synth import preset_camera, render_calibration_set
    from camchar.targets import Board

    spec, offset, camera = CALIB_SETS[name]
    board = Board(*spec)
    n = 8 if quick else 16
    cam = preset_camera(camera)
    images = out / "images"
    t0 = time.perf_counter()
    render_calibration_set(cam, board, n, seed + offset, images, force=True)
    t1 = time.perf_counter()
    dets = detect_images(sorted(images.glob("*.png")), board, workers=2)
    # image paths relative to the calibration folder, so the results folder can be moved
    for v in dets.views:
        v.image = str(Path(v.image).resolve().relative_to(out.resolve()))
    save_detections(out / "detections.json", dets, force=True)
    t2 = time.perf_counter()
    data, rejected = from_detections(dets, "detections.json")
    data.meta["source"] = (f"{len(dets.views)} rendered images of a {board.pattern} {board.cols} x {board.rows} "
                           f"board through the synthetic {camera} (camchar demo, seed {seed + offset}), "
                           "detected by camchar.detect")
    models = CALIB_MODELS if not quick else CALIB_MODELS[:4]
    # the data may add models (a wide lens: fisheye, higher polynomial orders), as camchar calibrate
    res = calibrate(data, models, rejected=rejected, n_views_total=len(dets.views), cross_validate=not quick,
                    auto=True, workers=2)
    export_models(res, out, force=True)  # every format each model can be written in, as camchar calibrate
    res.save(out / "calibration.json", force=True)
    log(f"  {name}: rendered {n} views in {t1 - t0:.1f} s, detected in {t2 - t1:.1f} s, "
        f"fitted {len(res.fits)} models in {time.perf_counter() - t2:.1f} s")


#: Colour presets of camchar.synth.led_scene rendered for Experiment 2.
COLOUR_CAMERAS = ("eyecam", "consumer")


def _colour(out: Path, quick: bool, seed: int, log) -> None:
    """Experiment-2 LED images for both camera presets, one manifest, one ``colour.json``."""
    from dataclasses import replace

    from camchar.colour import analyse, read_manifest, write_manifest
    from camchar.synth.led_scene import write_experiment2

    images = out / "images"
    regions = []
    for cam in COLOUR_CAMERAS:
        write_experiment2(images / cam, camera=cam, seed=seed, force=True)
        regions += [replace(r, image=f"{cam}/{r.image}") for r in read_manifest(images / cam / "manifest.csv")]
    manifest = images / "manifest.csv"
    write_manifest(manifest, regions, force=True, comments=[
        "camchar demo: Experiment 2 rendered for the camera presets " + ", ".join(COLOUR_CAMERAS)])
    analyse(manifest, out, force=True, plot_formats=("png",))


def _camera_model_file(cal_dir: Path) -> Path | None:
    """The recommended model of a demo calibration, as a file ``led choose`` reads."""
    import json

    f = cal_dir / "calibration.json"
    if not f.is_file():
        return None
    cal = json.loads(f.read_text())
    rec = (cal.get("recommended") or {}).get("model")
    files = ((cal.get("models") or {}).get(rec) or {}).get("files") or {}
    for fmt in ("mrcal", "opencv", "ros"):
        if files.get(fmt) and (cal_dir / files[fmt]).is_file():
            return cal_dir / files[fmt]
    return None


def _visibility(out: Path, quick: bool, seed: int, log) -> None:
    """LED choice for :data:`MISSION` with the angle per pixel of the demo's own calibration."""
    from camchar.atmosphere.observer import camera_from_calibration, get_background, get_camera
    from camchar.atmosphere.visibility import visibility_report, write_visibility

    cam = get_camera("eyecam")
    model = _camera_model_file(out.parent / VISIBILITY_CALIBRATION)
    if model is None:
        raise RuntimeError(f"no calibrated camera model in {VISIBILITY_CALIBRATION}/ (the calibration step failed), "
                           "so the angle per pixel would not be this camera's")
    cam = camera_from_calibration(cam, model)
    log(f"  visibility: angle per pixel {cam.ifov_rad[0] * 1e3:.3f} x {cam.ifov_rad[1] * 1e3:.3f} mrad "
        f"from {model.name}")
    bg = get_background(MISSION["background"])
    report = visibility_report(MISSION["altitude_km"], MISSION["range_m"], cam, bg)
    write_visibility(out, report, force=True)


#: Demo steps in order: output sub-folder -> function(out_dir, quick, seed, log).
STEPS: dict[str, Callable[[Path, bool, int, Callable], None]] = {
    "calibration": lambda o, q, s, log: _calibration(o, "calibration", q, s, log),
    "calibration-dots": lambda o, q, s, log: _calibration(o, "calibration-dots", q, s, log),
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
            step(sub, quick, seed, log)
            log(f"{name}: done ({time.perf_counter() - t0:.1f} s)")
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
    rep = build_report(out, out / "report.pdf", title="camchar demo: synthetic fisheye and eyecam", force=True)
    outcome.timings_s["report"] = time.perf_counter() - t0
    outcome.report = rep.path
    outcome.skipped = rep.skipped
    return outcome
