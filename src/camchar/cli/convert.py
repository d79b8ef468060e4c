"""``camchar convert``: a camera-model file from one format to another."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from camchar.cli.common import handle_errors, info, print_json


def register(app: typer.Typer) -> None:
    app.command("convert", help=convert.__doc__)(convert)


@handle_errors
def convert(
    file: Path = typer.Argument(..., help="Model file: imagecal, OpenCV or ROS YAML, mrcal .cameramodel, camchar JSON."),
    to: str = typer.Option(..., "--to", help="Output format: imagecal, opencv, mrcal, ros or json."),
    out: Path = typer.Option(..., "--out", "-o", help="Output file."),
    order: int = typer.Option(3, "--order", help="Polynomial order when a central model goes to imagecal."),
    src_format: Optional[str] = typer.Option(None, "--from", help="Input format (default: sniffed)."),
    force: bool = typer.Option(False, "--force", help="Overwrite OUT."),
    as_json: bool = typer.Option(False, "--json", help="Print what was written as JSON."),
) -> None:
    """Convert a camera model between formats (a central model to imagecal through an angle-polynomial fit).

    Example: camchar convert cam.opencv.yaml --to imagecal --order 3 -o cam.imagecal.txt
    """
    from camchar.calib.formats import FORMATS, read_model, write_model
    from camchar.errors import InputError
    from camchar.io.atomic import check_writable

    if to not in FORMATS:
        raise InputError(f"unknown output format {to!r}; choose one of {', '.join(FORMATS)}")
    check_writable(out, force)
    model = read_model(file, src_format)
    w = write_model(out, model, to, force=force, order=order)
    w["model"] = model.name
    if as_json:
        print_json(w)
        return
    info(f"{file} ({model.name}) -> {out} ({to})")
    for k, e in enumerate(w.get("approximation") or []):
        if e and e.get("n_samples"):
            info(f"order-{e['order']} angle polynomial fitted to {e['n_samples']} rays: max {e['max_px']:.3g} px "
                 f"({e['max_mrad']:.3g} mrad), RMS {e['rms_px']:.3g} px ({e['rms_mrad']:.3g} mrad)")
