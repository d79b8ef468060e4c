"""``camchar convert``: a camera-model file from one format to another.

A model the target format cannot express is approximated: to imagecal through an
angle-polynomial fit (:mod:`camchar.calib.formats.imagecal`), to OpenCV, ROS or mrcal (e.g. an
imagecal file) through a least-squares fit of an OpenCV-family lens model to its rays over the
whole image (:mod:`camchar.calib.rayfit`). Either way the approximation error is printed, given
in ``--json`` and written into the file's header comments.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from camchar.cli.common import handle_errors, info, print_json


def register(app: typer.Typer) -> None:
    app.command("convert", help=convert.__doc__)(convert)


def _ray_fit_lines(e: dict) -> list[str]:
    held = " (fx fy cx cy held at the source's axis values)" if e.get("held") else ""
    lines = [f"{e['target_model']} fitted to {e['n_samples']} rays of the {e['source_model']} model{held}, checked on "
             f"{e['n_checked']} pixels of the whole image: max {e['max_px']:.3g} px ({e['max_mrad']:.3g} mrad), "
             f"RMS {e['rms_px']:.3g} px ({e['rms_mrad']:.3g} mrad)"]
    if e.get("n_failed"):
        lines.append(f"warning: the fitted model does not invert at {e['n_failed']} of those pixels")
    for name, c in (e.get("candidates") or {}).items():
        lines.append(f"  candidate {name}: max {c['max_px']:.3g} px, RMS {c['rms_px']:.3g} px"
                     + (f", {c['n_failed']} pixels not invertible" if c.get("n_failed") else "")
                     + ("  <- written" if name == e["target_model"] else ""))
    return lines


@handle_errors
def convert(
    file: Path = typer.Argument(..., help="Model file: imagecal, OpenCV or ROS YAML, mrcal .cameramodel, "
                                          "camchar JSON."),
    to: str = typer.Option(..., "--to", help="Output format: imagecal, opencv, mrcal, ros or json."),
    out: Path = typer.Option(..., "--out", "-o", help="Output file."),
    order: int = typer.Option(3, "--order", help="Polynomial order when a central model goes to imagecal."),
    lens: str = typer.Option("auto", "--lens",
                             help="Lens model fitted when the input cannot be written as --to opencv/ros/mrcal: auto, "
                                  "pinhole-brown (brown), opencv-rational (rational) or opencv-fisheye (fisheye)."),
    hold_axis: bool = typer.Option(True, "--hold-axis/--free-axis",
                                   help="With a lens fit: keep fx fy cx cy at the input's values on its axis (the "
                                        "angle per pixel there, as the study's ruler method measures it), or fit "
                                        "them too (least squares over the whole image)."),
    step: float = typer.Option(8.0, "--step", help="Grid spacing (px) of the rays a lens model is fitted to."),
    src_format: Optional[str] = typer.Option(None, "--from", help="Input format (default: sniffed)."),
    force: bool = typer.Option(False, "--force", help="Overwrite OUT."),
    as_json: bool = typer.Option(False, "--json", help="Print what was written as JSON."),
) -> None:
    """Convert a camera model between formats, approximating it when the target format cannot hold it.

    Examples: camchar convert cam.opencv.yaml --to imagecal --order 3 -o cam.imagecal.txt;
    camchar convert cam.imagecal.txt --to opencv -o cam.opencv.yaml
    """
    from camchar.calib.formats import FORMATS, read_model, write_model
    from camchar.calib.rayfit import FORMAT_CANDIDATES, TARGET_ALIASES
    from camchar.errors import InputError
    from camchar.io.atomic import check_writable

    if to not in FORMATS:
        raise InputError(f"unknown output format {to!r}; choose one of {', '.join(FORMATS)}")
    lens = TARGET_ALIASES.get(lens, lens)
    check_writable(out, force)
    model = read_model(file, src_format)
    refit = lens != "auto" and model.name != lens
    if to in FORMAT_CANDIDATES and (refit or not FORMATS[to].can_express(model)):
        from camchar.calib.formats.annotated import write_annotated
        from camchar.calib.rayfit import approximation_comment, fit_for_format

        fitted, err = fit_for_format(model, to, kind=lens, step_px=step, hold_axis=hold_axis)
        w = write_annotated(out, fitted, to, approximation_comment(err), force=force)
        w["approximation"] = [err]
        w["fitted"] = fitted.to_dict()
        lines = _ray_fit_lines(err)
    else:
        if refit:
            raise InputError(f"--lens applies to --to {', '.join(FORMAT_CANDIDATES)}, not {to}")
        w = write_model(out, model, to, force=force, order=order)
        lines = [f"order-{e['order']} angle polynomial fitted to {e['n_samples']} rays: max {e['max_px']:.3g} px "
                 f"({e['max_mrad']:.3g} mrad), RMS {e['rms_px']:.3g} px ({e['rms_mrad']:.3g} mrad)"
                 for e in (w.get("approximation") or []) if e and e.get("n_samples")]
    w["model"] = model.name
    if as_json:
        print_json(w)
        return
    info(f"{file} ({model.name}) -> {out} ({to})")
    for line in lines:
        info(line)
