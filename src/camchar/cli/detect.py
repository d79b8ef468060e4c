"""``camchar detect``: find calibration targets in images, folders, globs or a video.

Example::

    camchar detect calib/ --pattern chessboard --cols 9 --rows 6 --spacing 0.026 \\
        --out detections.json --overlays overlays/

Exit codes: 0 every view usable, 1 some views rejected (the rest saved), 2 nothing usable
or a fatal input error (nothing written).
"""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from camchar.cli.common import (EXIT_FATAL, EXIT_OK, EXIT_PARTIAL, err_console, handle_errors, info, print_json,
                                progress, state)
from camchar.errors import InputError, OutputExistsError


#: camchar.detect.image.DEFAULT_MAX_PIXELS, repeated so that building the CLI does not load OpenCV.
MAX_PIXELS = 100_000_000


def _parse_size(text: str | None):
    if not text:
        return None
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise InputError(f"--image-size must look like 768x576, got {text!r}") from None
    if w < 1 or h < 1:
        raise InputError(f"--image-size must be positive, got {text!r}")
    return w, h


def check_board_options(cols, rows, spacing, dot_diameter=None, marker_size=None) -> None:
    """Refuse board options that cannot describe a board, naming the option."""
    from camchar.io.numbers import check_int, check_number

    check_int(cols, "--cols", low=2)
    check_int(rows, "--rows", low=2)
    check_number(spacing, "--spacing", low=0, low_open=True, high=100)
    for value, name in ((dot_diameter, "--dot-diameter"), (marker_size, "--marker-size")):
        if value is not None:
            check_number(value, name, low=0, low_open=True, high=spacing)


@handle_errors
def detect(
    images: Optional[List[str]] = typer.Argument(None, help="Image files, folders or glob patterns."),
    pattern: str = typer.Option("chessboard", "--pattern", "-p", help="chessboard, charuco, dots or acircles."),
    cols: int = typer.Option(..., "--cols", help="Features per row (chessboard/ChArUco inner corners, dots)."),
    rows: int = typer.Option(..., "--rows", help="Features per column."),
    spacing: float = typer.Option(1.0, "--spacing", help="Square size or dot pitch in metres."),
    dictionary: str = typer.Option("DICT_6X6_250", "--dictionary", help="ChArUco ArUco dictionary."),
    marker_size: Optional[float] = typer.Option(None, "--marker-size", help="ChArUco marker side (m)."),
    dot_diameter: Optional[float] = typer.Option(None, "--dot-diameter", help="Dot diameter (m); default spacing/2."),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="Detections file to write (JSON)."),
    overlays: Optional[Path] = typer.Option(None, "--overlays", help="Folder for one overlay PNG per view."),
    video: Optional[Path] = typer.Option(None, "--video", help="Also read frames from this video file."),
    every: int = typer.Option(25, "--every", help="With --video: use every N-th frame."),
    workers: int = typer.Option(2, "--workers", "-j", help="Parallel worker processes."),
    max_pixels: int = typer.Option(MAX_PIXELS, "--max-pixels",
                                   help="Largest image (width x height) decoded; bigger ones are reported unreadable."),
    image_size: Optional[str] = typer.Option(None, "--image-size", help="Expected WxH; default: the most common size."),
    refine: bool = typer.Option(True, "--refine/--no-refine", help="camchar's subpixel refinement after OpenCV's."),
    force: bool = typer.Option(False, "--force", help="Overwrite existing outputs."),
    as_json: bool = typer.Option(False, "--json", help="Print the result summary as JSON."),
) -> None:
    """Detect a calibration board in every image and save the detections for `calibrate`."""
    from camchar.detect.batch import collect_video_frames, detect_images, expand_inputs, read_image
    from camchar.detect.overlay import overlay_name, write_overlay
    from camchar.detect.result import save_detections
    from camchar.io.atomic import check_folder_writable, check_writable
    from camchar.io.numbers import check_int
    from camchar.targets import Board

    check_board_options(cols, rows, spacing, dot_diameter, marker_size)
    check_int(workers, "--workers", low=1, high=256)
    check_int(max_pixels, "--max-pixels", low=1)
    check_int(every, "--every", low=1)
    board = Board(pattern, cols, rows, spacing, dot_diameter_m=dot_diameter, marker_size_m=marker_size,
                  dictionary=dictionary)
    if out is not None:
        check_writable(out, force)
    if overlays is not None and overlays.exists():
        if not overlays.is_dir():
            raise InputError("--overlays must be a folder", overlays)
        if any(overlays.iterdir()) and not force:
            raise OutputExistsError("overlay folder is not empty; pass --force to overwrite", overlays)
    if overlays is not None:
        check_folder_writable(overlays)
    inputs = list(images or [])
    if video is not None:
        inputs += collect_video_frames(video, every)
    if not inputs:
        raise InputError("no input images given (IMAGES... or --video FILE)")
    options = {"max_pixels": max_pixels} if refine else {"refine": None, "max_pixels": max_pixels}
    size = _parse_size(image_size)
    inputs = expand_inputs(inputs)  # fails early on a missing file or an empty folder

    def bar(it, what="detecting"):
        return progress(it, total=len(inputs), description=what)

    dets = detect_images(inputs, board, workers=workers, image_size=size, options=options, progress=bar)
    counts = dets.counts()
    usable = dets.usable
    if out is not None and usable:
        save_detections(out, dets, force=force)
    if overlays is not None:
        for i, v in enumerate(bar(dets.views, "overlays")):
            if v.status == "unreadable":
                continue
            img, _ = read_image(v.image, max_pixels)
            if img is not None:
                write_overlay(overlays / overlay_name(i, v.image), img, v, board)
    code = EXIT_OK if len(usable) == len(dets.views) else (EXIT_PARTIAL if usable else EXIT_FATAL)
    if as_json:
        print_json({"out": None if (out is None or not usable) else str(out), "counts": counts,
                    "image_size": dets.image_size, "exit_code": code,
                    "views": [{"image": v.image, "status": v.status, "reason": v.reason, "points": v.n_points}
                              for v in dets.views]})
    else:
        summary = ", ".join(f"{n} {s}" for s, n in counts.items() if n)
        info(f"{len(dets.views)} views of a {cols}x{rows} {pattern}: {summary}")
        for v in dets.views:
            if not v.usable or state.verbose:
                info(f"  {v.image}: {v.status}" + (f": {v.reason}" if v.reason else ""))
        if out is not None and usable:
            info(f"wrote {out}")
    if not usable:
        err_console.print("[bold red]error:[/] no usable views; nothing written", markup=True)
    raise typer.Exit(code)


def register(app: typer.Typer) -> None:
    """Add ``camchar detect`` to the main app."""
    app.command("detect")(detect)
