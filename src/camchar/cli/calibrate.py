"""``camchar calibrate``: images, a detections file or control points -> calibrated camera models.

Examples::

    camchar calibrate shots/ --pattern chessboard --cols 9 --rows 6 --spacing 0.026 --out cal
    camchar calibrate cal/detections.json --out cal2 --models all --order 5
    camchar calibrate points.csv --image-size 768x576 --out cal3 --models heikkila,poly3

The run itself (what runs in which process, the results folder) is :mod:`camchar.pipeline`'s:
``--out`` gets the complete new results or keeps what it had (``--force`` replaces an earlier
run's folder whole; a folder holding other files is never replaced), and a second run into
the same ``--out`` meanwhile is refused.
"""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from camchar.cli.common import (EXIT_OK, EXIT_PARTIAL, console, handle_errors, info, print_json, progress,
                                results_committed, state)
from camchar.cli.detect import MAX_PIXELS
from camchar.errors import InputError


def _parse_size(s: str | None):
    if s is None:
        return None
    try:
        w, h = (int(v) for v in s.lower().replace(",", "x").split("x"))
    except ValueError:
        raise InputError(f"--image-size must look like 768x576, got {s!r}") from None
    return w, h


def _board(pattern, cols, rows, spacing, dot_diameter=None, marker_size=None, dictionary=None):
    from camchar.targets import Board

    given = [v is not None for v in (pattern, cols, rows, spacing)]
    if not any(given):
        return None
    if not all(given[1:]):
        raise InputError("give the board completely: --cols, --rows and --spacing (and --pattern)")
    return Board(pattern or "chessboard", int(cols), int(rows), float(spacing), dot_diameter_m=dot_diameter,
                 marker_size_m=marker_size, dictionary=dictionary or "DICT_6X6_250")


def register(app: typer.Typer) -> None:
    @app.command("calibrate")
    @handle_errors
    def calibrate_cmd(
        inputs: List[str] = typer.Argument(..., help="Image folder(s)/glob(s), a detections .json, "
                                                     "or a control-point .csv."),
        out: Path = typer.Option(..., "--out", "-o", help="Output folder."),
        pattern: Optional[str] = typer.Option(None, help="Board pattern: chessboard, charuco, dots, acircles."),
        cols: Optional[int] = typer.Option(None, help="Features per row (inner corners for a chessboard)."),
        rows: Optional[int] = typer.Option(None, help="Features per column."),
        spacing: Optional[float] = typer.Option(None, help="Square size / dot pitch in metres."),
        dot_diameter: Optional[float] = typer.Option(None, "--dot-diameter",
                                                     help="Dot diameter (m) for dots/acircles; default spacing/2. "
                                                     "Used by Heikkilä's step 3 (ellipse-centroid correction)."),
        marker_size: Optional[float] = typer.Option(None, "--marker-size", help="ChArUco marker side (m)."),
        dictionary: Optional[str] = typer.Option(None, "--dictionary", help="ChArUco dictionary (DICT_6X6_250)."),
        models: Optional[str] = typer.Option(None, help="Comma list of heikkila, poly1, poly3, polyN, opencv5, "
                                             "opencv8, fisheye, mrcal-opencv8, mrcal-splined, or 'all'."),
        order: Optional[int] = typer.Option(None, help="Also fit a polynomial angle model of this order (e.g. 5)."),
        image_size: Optional[str] = typer.Option(None, "--image-size", help="WIDTHxHEIGHT (control-point CSV)."),
        no_cv: bool = typer.Option(False, "--no-cv", help="Skip leave-views-out cross-validation."),
        workers: int = typer.Option(2, help="Worker processes for detection and for the fits."),
        max_pixels: int = typer.Option(MAX_PIXELS, "--max-pixels",
                                       help="Largest image decoded (pixels, read from its header); larger "
                                            "images are reported unreadable and the others go on."),
        force: bool = typer.Option(False, "--force", help="Replace the results of an earlier run in --out."),
        json_out: bool = typer.Option(False, "--json", help="Print a JSON summary on stdout."),
    ) -> None:
        """Calibrate a camera: every requested model, with uncertainties, diagnostics and export files."""
        from camchar.calib.names import parse_models

        if workers < 1:
            raise InputError(f"--workers must be at least 1, got {workers}")
        if max_pixels < 1:
            raise InputError(f"--max-pixels must be at least 1, got {max_pixels}")
        names = parse_models(models, order)
        board = _board(pattern, cols, rows, spacing, dot_diameter, marker_size, dictionary)
        from camchar.pipeline import run_calibration

        # without --models the data choose the model set (a wide lens adds models)
        run = run_calibration(inputs, out, names, board=board, image_size=_parse_size(image_size),
                              cross_validate=not no_cv, workers=workers, force=force, auto=models is None,
                              max_pixels=max_pixels,
                              progress=lambda it, n: progress(it, total=n, description="detecting"))
        results_committed()  # the results folder is in place: a late Ctrl-C changes nothing
        res = run.result
        if json_out:
            print_json({"out": str(out), "recommended": res.recommended, "comparison": res.comparison,
                        "data": dict(res.data_summary), "warnings": res.warnings,
                        "model_selection": res.data_summary.get("model_selection"),
                        "files": {n: dict(fr.files) for n, fr in res.fits.items()},
                        "imagecal_approximation": {n: f.imagecal_approximation for n, f in res.fits.items()
                                                   if f.imagecal_approximation},
                        "timings_s": {k: round(v, 4) for k, v in run.timings_s.items()}})
        else:
            _print_summary(res, out)
        raise typer.Exit(EXIT_PARTIAL if run.partial else EXIT_OK)


def _print_summary(res, out: Path) -> None:
    if state.quiet:
        return  # everything below is informational
    from rich.table import Table

    from camchar.calib.calibrate import selection_lines
    from camchar.calib.validity import CANNOT_REPRESENT

    d = res.data_summary
    for line in selection_lines(d.get("model_selection") or {}):
        info(line)
    info(f"{d['n_views_used']} of {d['n_views_total']} views, {d['n_points_used']} points, "
         f"{d['n_outliers']} outliers dropped")
    t = Table(show_header=True, header_style="bold")
    for c in ("model", "rms/pt px", "rms/coord px", "cv px", "fx", "fy", "cx", "cy", "fov h/v/d deg"):
        t.add_column(c, justify="right" if c != "model" else "left")

    def fmt(v, p=3):
        return "-" if v is None else f"{v:.{p}f}"

    for r in res.comparison:
        fov = r["fov_deg"]
        if not r.get("valid", True):  # its numbers mean nothing: say so instead of showing them
            t.add_row(r["model"], fmt(r["rms_per_point_px"]), fmt(r["rms_per_coordinate_px"]), fmt(r["cv_rms_px"]),
                      "[red]" + CANNOT_REPRESENT + "[/]", "", "", "", "")
            continue
        t.add_row(r["model"], fmt(r["rms_per_point_px"]), fmt(r["rms_per_coordinate_px"]), fmt(r["cv_rms_px"]),
                  fmt(r["fx"], 1), fmt(r["fy"], 1), fmt(r["cx"], 1), fmt(r["cy"], 1),
                  f"{fov['horizontal']:.1f}/{fov['vertical']:.1f}/{fov['diagonal']:.1f}")
    console.print(t)
    from camchar.calib.export import approximation_lines

    for line in approximation_lines(res):
        info(f"imagecal approximation {line}")
    if res.recommended:
        info(f"recommended: {res.recommended['model']} - {res.recommended['reason']}")
    for n, f in res.fits.items():
        for w in f.warnings:
            info(f"[yellow]warning[/] {n}: {w}")
    for w in res.warnings:
        info(f"[yellow]warning[/] {w}")
    info(f"wrote {out / 'calibration.json'}")
