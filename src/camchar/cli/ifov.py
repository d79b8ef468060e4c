"""``camchar ifov``: the study's ruler method (angle per pixel from one chessboard square)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from camchar.cli.common import handle_errors, info, print_json


def register(app: typer.Typer) -> None:
    app.command("ifov", help=ifov.__doc__)(ifov)


@handle_errors
def ifov(
    image: Optional[Path] = typer.Argument(None, help="Photo of a chessboard held flat and square-on (optional)."),
    distance: float = typer.Option(..., "--distance", help="Distance from the lens to the board (m)."),
    square: float = typer.Option(..., "--square", help="Chessboard square size (m)."),
    pixels_x: Optional[float] = typer.Option(None, "--pixels-x",
                                             help="Pixels across the square horizontally (instead of IMAGE)."),
    pixels_y: Optional[float] = typer.Option(None, "--pixels-y",
                                             help="Pixels across the square vertically (instead of IMAGE)."),
    cols: Optional[int] = typer.Option(None, "--cols",
                                       help="Inner corners across the board (default: found automatically)."),
    rows: Optional[int] = typer.Option(None, "--rows",
                                       help="Inner corners down the board (default: found automatically)."),
    tape_mm: float = typer.Option(2.0, "--tape-mm", help="Distance tolerance (mm)."),
    ruler_mm: float = typer.Option(0.5, "--ruler-mm", help="Square-size tolerance (mm)."),
    pixel_err: float = typer.Option(2.0, "--pixel-err", help="Pixel-count tolerance (px)."),
    as_json: bool = typer.Option(False, "--json", help="Print the result as JSON."),
) -> None:
    """Angle per pixel (mrad) in x and y by the study's ruler method, with error bounds.

    Examples: camchar ifov board.png --distance 0.15 --square 0.026;
    camchar ifov --square 0.026 --pixels-x 74 --pixels-y 78 --distance 0.15
    """
    from camchar.errors import InputError
    from camchar.io.numbers import check_int, check_number

    positive = {"low": 0, "low_open": True}
    check_number(distance, "--distance", **positive, high=1e4)
    check_number(square, "--square", **positive, high=100)
    for value, name in ((pixels_x, "--pixels-x"), (pixels_y, "--pixels-y")):
        if value is not None:
            check_number(value, name, **positive, high=1e6)
    for value, name in ((cols, "--cols"), (rows, "--rows")):
        if value is not None:
            check_int(value, name, low=2)
    check_number(tape_mm, "--tape-mm", low=0, high=distance * 1e3, high_open=True)
    check_number(ruler_mm, "--ruler-mm", low=0, high=square * 1e3, high_open=True)
    check_number(pixel_err, "--pixel-err", low=0, high=1e6)
    for value, name in ((pixels_x, "--pixels-x"), (pixels_y, "--pixels-y")):
        if value is not None and pixel_err >= value:
            raise InputError(f"--pixel-err ({pixel_err:g}) must be smaller than {name} ({value:g})")

    import cv2

    from camchar.calib.ruler import measure_centre_square, ruler_ifov
    from camchar.detect.image import read_image

    measured = None
    if image is not None:
        if pixels_x is not None or pixels_y is not None:
            raise InputError("give either IMAGE or --pixels-x/--pixels-y, not both")
        img, reason = read_image(image, flags=cv2.IMREAD_GRAYSCALE)
        if img is None:
            raise InputError(f"cannot read image: {reason}", image)
        try:
            measured = measure_centre_square(img, cols, rows)
        except InputError as e:
            raise InputError(e.message, image) from None
        pixels_x, pixels_y = measured["width_px"], measured["height_px"]
    elif pixels_x is None or pixels_y is None:
        raise InputError("give IMAGE, or both --pixels-x and --pixels-y")
    res = ruler_ifov(square, pixels_x, pixels_y, distance, tape_mm / 1e3, ruler_mm / 1e3, pixel_err)
    if measured is not None:
        res["image"] = str(image)
        res["measured_square"] = {k: measured[k] for k in ("width_px", "height_px", "offset_from_centre_px")}
        res["measured_square"]["corners_px"] = measured["corners_px"].tolist()
    if as_json:
        print_json(res)
        return
    if measured is not None:
        info(f"square nearest the centre ({measured['offset_from_centre_px']:.0f} px off centre): "
             f"{pixels_x:.2f} x {pixels_y:.2f} px")
    for ax in ("x", "y"):
        r = res[ax]
        lo, hi = r["study_extremes_mrad"]
        wlo, whi = r["worst_case_mrad"]
        info(f"{ax}: {r['pixels']:g} px -> {r['ifov_mrad']:.4f} mrad/px  "
             f"(study extremes {lo:.4f} / {hi:.4f}, "
             f"{r['study_extremes_percent'][0]:+.1f} / {r['study_extremes_percent'][1]:+.1f} %; "
             f"worst case {wlo:.4f} .. {whi:.4f}; RSS ±{r['rss_percent']:.1f} %)")
    info(res["note"])
