"""``camchar calibrate``: images, a detections file or control points -> calibrated camera models.

Examples::

    camchar calibrate shots/ --pattern chessboard --cols 9 --rows 6 --spacing 0.026 --out cal
    camchar calibrate cal/detections.json --out cal2 --models all --order 5
    camchar calibrate points.csv --image-size 768x576 --out cal3 --models heikkila,poly3
"""

from __future__ import annotations

import glob
from pathlib import Path
from typing import List, Optional

import typer

from camchar.cli.common import EXIT_OK, EXIT_PARTIAL, console, handle_errors, info, print_json, state
from camchar.errors import InputError
from camchar.io.atomic import check_writable

_IMAGE_EXT = {".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".pgm", ".ppm"}


def _image_paths(inputs: list[str]) -> list[Path]:
    out = []
    for s in inputs:
        p = Path(s)
        if p.is_dir():
            out += sorted(q for q in p.iterdir() if q.suffix.lower() in _IMAGE_EXT)
        elif any(c in s for c in "*?["):
            out += sorted(Path(q) for q in glob.glob(s) if Path(q).suffix.lower() in _IMAGE_EXT)
        elif p.is_file():
            out.append(p)
        else:
            raise InputError("no such file or folder", s)
    if not out:
        raise InputError(f"no images found in {', '.join(inputs)}")
    return out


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


def _load(inputs, board, image_size, workers):
    """(CalibData, rejected views, DetectionSet or None)."""
    if len(inputs) == 1 and inputs[0].lower().endswith(".json"):
        from camchar.calib.inputs import from_detections
        from camchar.detect import load_detections

        dets = load_detections(inputs[0])
        if board is not None:
            b = dets.board
            if (b.pattern, b.cols, b.rows) != (board.pattern, board.cols, board.rows):
                raise InputError(f"the detections are of a {b.cols}x{b.rows} {b.pattern} board, not the "
                                 f"{board.cols}x{board.rows} {board.pattern} given on the command line", inputs[0])
            if abs(b.spacing_m - board.spacing_m) > 1e-9:
                raise InputError(f"the detections file says spacing {b.spacing_m} m, the command line "
                                 f"{board.spacing_m} m", inputs[0])
        data, rejected = from_detections(dets, inputs[0])
        return data, rejected, dets
    if len(inputs) == 1 and inputs[0].lower().endswith(".csv"):
        from camchar.calib.inputs import read_control_points

        data = read_control_points(inputs[0], image_size)
        if board is not None:
            data.meta["board"] = board
        return data, [], None
    if board is None:
        raise InputError("images need the board: --pattern, --cols, --rows, --spacing")
    paths = _image_paths(inputs)
    try:
        from camchar.detect import detect_images
    except ImportError:
        raise InputError("image detection is not available in this build; run 'camchar detect' or pass a "
                         "detections .json") from None
    from camchar.cli.common import progress

    # worker processes search the images while this process loads the fitting modules (SciPy)
    dets = detect_images(paths, board, workers=workers, executor="process", on_submitted=_import_fitting,
                         progress=lambda it: progress(it, total=len(paths), description="detecting"))
    from camchar.calib.inputs import from_detections  # after detection: it needs SciPy (loading meanwhile)

    data, rejected = from_detections(dets, str(inputs[0]))
    data.meta["source"] = ", ".join(inputs)
    return data, rejected, dets


def _import_fitting() -> None:
    """Load what the fits and the exports need (about 0.35 s of imports) while detection runs
    elsewhere: the fit workers forked later inherit it all."""
    try:
        import camchar.calib.calibrate  # noqa: F401
        import camchar.calib.export  # noqa: F401
        import camchar.calib.formats  # noqa: F401
        import mrcal  # noqa: F401 - writes the .cameramodel files
    except Exception:  # noqa: BLE001 - the main thread's own import (or the export) reports it
        pass


def register(app: typer.Typer) -> None:
    @app.command("calibrate")
    @handle_errors
    def calibrate_cmd(
        inputs: List[str] = typer.Argument(..., help="Image folder(s)/glob(s), a detections .json, or a control-point .csv."),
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
        force: bool = typer.Option(False, "--force", help="Overwrite existing results."),
        json_out: bool = typer.Option(False, "--json", help="Print a JSON summary on stdout."),
    ) -> None:
        """Calibrate a camera: every requested model, with uncertainties, diagnostics and export files."""
        from camchar.calib.names import parse_models

        names = parse_models(models, order)
        board = _board(pattern, cols, rows, spacing, dot_diameter, marker_size, dictionary)
        cal_path, det_path = out / "calibration.json", out / "detections.json"
        from camchar.calib.export import export_targets

        # every file this run may write is checked before any is written
        auto = models is None  # the data choose the model set (a wide lens adds models)
        maybe = names + (["fisheye", "poly5", "poly7", "poly9"] if auto else [])
        targets = [cal_path, det_path] + [out / fn for fn in export_targets(list(dict.fromkeys(maybe)))]
        for path in targets:
            check_writable(path, force)
        new = [p for p in targets if not p.exists()]  # removed again if the run fails
        new_dir = not out.exists()
        data, rejected, dets = _load(inputs, board, _parse_size(image_size), workers)
        from camchar.calib.calibrate import assemble, fit_model, follow_up_models, prepare
        from camchar.calib.export import export_fit
        from camchar.detect import save_detections
        from camchar.parallel import fork_map

        def fit_and_export(name):  # in a worker: fit one model, then write its files
            fr, warning = fit_model(prep, name)
            if fr is None:
                return fr, warning
            out.mkdir(parents=True, exist_ok=True)
            fr.extra["export_errors"] = export_fit(fr, out)[1]
            return fr, warning

        def save_dets():
            if dets is not None:
                out.mkdir(parents=True, exist_ok=True)
                save_detections(det_path, dets, force=True)

        try:
            prep = prepare(data, names, rejected=rejected, cross_validate=not no_cv,
                           n_views_total=(len(dets.views) if dets is not None else None), auto=auto)
            outcomes = dict(zip(prep.models, fork_map(fit_and_export, prep.models, workers, save_dets)))
            todo = follow_up_models(prep, outcomes)
            while todo:
                outcomes.update(zip(todo, fork_map(fit_and_export, todo, workers)))
                todo = follow_up_models(prep, outcomes)
            res = assemble(prep, outcomes)
            for fr in res.fits.values():
                res.warnings.extend(fr.extra.pop("export_errors", []))
            files = {n: dict(fr.files) for n, fr in res.fits.items()}
            res.save(cal_path, force=True)
        except BaseException:
            # a run that fails (or is interrupted) leaves no part of its results
            for p in new:
                p.unlink(missing_ok=True)
            if new_dir and out.is_dir() and not any(out.iterdir()):
                out.rmdir()
            raise
        partial = bool(res.data_summary["rejected"]) or len(res.fits) < len(outcomes)
        if json_out:
            print_json({"out": str(out), "recommended": res.recommended, "comparison": res.comparison,
                        "data": {k: v for k, v in res.data_summary.items()}, "warnings": res.warnings,
                        "model_selection": res.data_summary.get("model_selection"),
                        "files": files,
                        "imagecal_approximation": {n: f.imagecal_approximation for n, f in res.fits.items()
                                                   if f.imagecal_approximation}})
        else:
            _print_summary(res, out)
        raise typer.Exit(EXIT_PARTIAL if partial else EXIT_OK)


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
