"""``camchar synth``: synthetic images with known ground truth.

Example::

    camchar synth calib --camera eyecam --pattern chessboard --cols 9 --rows 6 \\
        --spacing 0.026 --views 20 --seed 1 --out calib/
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from camchar.cli.common import handle_errors, info, print_json, progress

synth_app = typer.Typer(help="Render synthetic images with known ground truth.", no_args_is_help=True)


@synth_app.command("calib")
@handle_errors
def calib(
    out: Path = typer.Option(..., "--out", "-o", help="Output folder (images + truth.json)."),
    camera: str = typer.Option("eyecam", "--camera",
                               help="Camera preset: eyecam, webcam, wide, fisheye150, fisheye185, stereographic, "
                                    "eyecam-fisheye."),
    pattern: str = typer.Option("chessboard", "--pattern", help="chessboard, charuco, dots or acircles."),
    cols: int = typer.Option(9, "--cols", help="Features per row (inner corners / dots)."),
    rows: int = typer.Option(6, "--rows", help="Features per column."),
    spacing: float = typer.Option(0.026, "--spacing", help="Square size or dot pitch (m)."),
    dot_diameter: Optional[float] = typer.Option(None, "--dot-diameter", help="Dot diameter (m); default spacing/2."),
    marker_size: Optional[float] = typer.Option(None, "--marker-size", help="ChArUco marker side (m)."),
    dictionary: str = typer.Option("DICT_6X6_250", "--dictionary", help="ChArUco dictionary."),
    views: int = typer.Option(20, "--views", help="Number of images."),
    seed: int = typer.Option(1, "--seed", help="Random seed (poses and noise)."),
    noise_dn: float = typer.Option(2.0, "--noise-dn", help="Gaussian sensor noise sigma (DN)."),
    blur_px: float = typer.Option(0.6, "--blur-px", help="Gaussian defocus blur sigma (px)."),
    vignetting: float = typer.Option(0.5, "--vignetting", help="Fraction of cos^4 fall-off (0-1)."),
    jpeg: Optional[int] = typer.Option(None, "--jpeg", help="Pass images through JPEG at this quality."),
    interlace: bool = typer.Option(False, "--interlace", help="PAL interlace: odd field shifted."),
    interlace_mode: str = typer.Option("fields", "--interlace-mode",
                                       help="fields (combed) or blend (rows averaged, as a deinterlacer)."),
    interlace_shift: float = typer.Option(0.5, "--interlace-shift", help="Odd-field shift (px)."),
    rgb: bool = typer.Option(False, "--rgb", help="Colour (3-channel) images."),
    partial: bool = typer.Option(False, "--partial", help="Include views cut by the image edge."),
    max_tilt: float = typer.Option(50.0, "--max-tilt", help="Largest board tilt (degrees)."),
    supersample: int = typer.Option(3, "--supersample", help="Samples per pixel along each axis."),
    image_format: str = typer.Option("png", "--format", help="png, jpg or tif."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing set in --out."),
    as_json: bool = typer.Option(False, "--json", help="Print a JSON summary."),
) -> None:
    """Render a calibration set (images + truth.json) through a camera preset."""
    from camchar.synth.calibset import render_calibration_set
    from camchar.synth.cameras import preset_camera
    from camchar.synth.render import RenderSettings
    from camchar.targets import Board

    from camchar.cli.detect import check_board_options
    from camchar.io.numbers import check_int, check_number

    check_board_options(cols, rows, spacing, dot_diameter, marker_size)
    check_int(views, "--views", low=1, high=100_000)
    check_int(supersample, "--supersample", low=1, high=16)
    for value, name, high in ((noise_dn, "--noise-dn", 1e4), (blur_px, "--blur-px", 100),
                              (vignetting, "--vignetting", 1), (interlace_shift, "--interlace-shift", 100),
                              (max_tilt, "--max-tilt", 89)):
        check_number(value, name, low=0, high=high)
    if jpeg is not None:
        check_int(jpeg, "--jpeg", low=1, high=100)
    board = Board(pattern, cols, rows, spacing, dot_diameter_m=dot_diameter, marker_size_m=marker_size,
                  dictionary=dictionary)
    cam = preset_camera(camera)
    settings = RenderSettings(blur_px=blur_px, noise_dn=noise_dn, vignetting=vignetting, jpeg_quality=jpeg,
                              interlace=interlace_mode if interlace else None, interlace_shift_px=interlace_shift,
                              rgb=rgb)
    truth = render_calibration_set(
        cam, board, views, seed, out, settings=settings, supersample=supersample, partial=partial,
        max_tilt_deg=max_tilt, image_format=image_format, force=force,
        progress=lambda it: progress(it, total=views, description="rendering"),
    )
    n_vis = [int(v["visible"].sum()) for v in truth.views]
    if as_json:
        print_json({"out": str(out), "views": len(truth.views), "camera": cam.to_dict(), "board": board.to_dict(),
                    "visible_features": n_vis})
        return
    info(f"wrote {len(truth.views)} {pattern} images and truth.json to {out} "
         f"({camera}, {cam.image_size[0]}x{cam.image_size[1]}, seed {seed}); "
         f"features visible per view: {min(n_vis)}-{max(n_vis)} of {board.n_points}")


def register(app: typer.Typer) -> None:
    """Add ``camchar synth`` to the main app."""
    app.add_typer(synth_app, name="synth")
