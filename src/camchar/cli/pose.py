"""``camchar pose``: camera position and attitude from LED markers through a calibration."""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import numpy as np
import typer

from camchar.cli.common import EXIT_PARTIAL, handle_errors, info, print_json, progress, state
from camchar.errors import InputError


def register(app: typer.Typer) -> None:
    app.command("pose", help=pose.__doc__)(pose)


@handle_errors
def pose(
    calibration: Path = typer.Option(..., "--calibration", "-c",
                                     help="Camera model file (imagecal, OpenCV/ROS YAML, .cameramodel, JSON)."),
    avi1: Optional[List[Path]] = typer.Option(None, "--avi1",
                                              help="AVI1 position-calibration file (one per image; repeat)."),
    markers: Optional[Path] = typer.Option(None, "--markers",
                                           help="Marker geometry CSV: label,x_m,y_m,z_m (target NED axes)."),
    pixels: Optional[Path] = typer.Option(None, "--pixels",
                                          help="Pixel CSV: image,label,col,row (one row per image and marker)."),
    images: Optional[Path] = typer.Option(None, "--images",
                                          help="Folder of images: find the LEDs automatically (needs --markers)."),
    labelling: str = typer.Option("solve", "--labelling",
                                  help="With --images: 'solve' (fit every assignment) or 'clockwise' "
                                       "(the study's A-D from 12 o'clock)."),
    truth: Optional[Path] = typer.Option(None, "--truth",
                                         help="Measured positions CSV: image,x_m,y_m,z_m (starts and comparison)."),
    sigma: float = typer.Option(0.004, "--sigma", help="Angular measurement uncertainty (rad); the study used 0.004."),
    camera: int = typer.Option(0, "--camera", help="Camera index in a multi-camera imagecal file."),
    sensitivity: bool = typer.Option(False, "--sensitivity",
                                     help="Add pixel-noise, 2 px shift and 2 % scale sensitivity."),
    out: Optional[Path] = typer.Option(None, "--out", "-o",
                                       help="Folder for poses.csv, poses.json and per-image Mfitvid matrices."),
    force: bool = typer.Option(False, "--force", help="Overwrite existing outputs."),
    as_json: bool = typer.Option(False, "--json", help="Print the results as JSON."),
) -> None:
    """Fit camera X, Y, Z (target NED axes) and yaw, pitch, roll to marker pixels (Mfitvid in one step).

    Examples: camchar pose -c cam.imagecal.txt --avi1 pos0000.txt --avi1 pos0001.txt;
    camchar pose -c cam.imagecal.txt --markers leds.csv --pixels px.csv --truth truth.csv --out fits;
    camchar pose -c cam.imagecal.txt --markers leds.csv --images stills/
    """
    from camchar.calib.formats import read_model
    from camchar.io.atomic import atomic_write_json, atomic_write_text, check_folder_writable, check_writable
    from camchar.pose.batch import pose_table, table_csv
    from camchar.pose.observations import check_in_image, load_markers, load_truth

    _check_options(sigma, camera, out)
    if not avi1 and not (markers and pixels) and not (markers and images):
        raise InputError("give --avi1 FILE(s), or --markers with --pixels or --images")
    if images and not markers:
        raise InputError("--images needs --markers (the marker geometry)")
    if pixels and not markers:
        raise InputError("--pixels needs --markers (the marker geometry)")
    model = read_model(calibration, camera=camera)
    geometry = load_markers(markers) if markers else None
    obs, found, bad_images = _observations(avi1, pixels, images, geometry, model, labelling, sigma)
    for o in obs.values():
        check_in_image(model, o)
    tru = load_truth(truth) if truth else {}
    def _mfitvid_name(name):
        return "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in Path(name).stem or name) + ".mfitvid.txt"

    if out is not None:
        check_folder_writable(out)
        for name in ["poses.csv", "poses.json"] + [_mfitvid_name(k) for k in obs]:
            check_writable(out / name, force)
    results, failed = _fit_all(model, obs, sigma, tru)
    failed = bad_images + failed
    sens = {}
    if sensitivity:
        from camchar.pose.sensitivity import sensitivity_report

        for name, r in results.items():
            sens[name] = sensitivity_report(model, obs[name].xyz, obs[name].pixels, r.params)
    rows = pose_table(results, tru)
    payload = {
        "calibration": str(calibration), "model": model.name, "sigma_rad": sigma,
        "results": {k: dict(r.to_dict(), **({"sensitivity": sens[k]} if k in sens else {}))
                    for k, r in results.items()},
        "table": rows, "failed": [{"image": n, "error": e} for n, e in failed],
        "led_finding": {k: {kk: vv for kk, vv in v.items()} for k, v in found.items()},
    }
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out / "poses.csv", table_csv(rows), force=force)
        atomic_write_json(out / "poses.json", payload, force=force)
        for name, r in results.items():
            atomic_write_text(out / _mfitvid_name(name), r.mfitvid_text(), force=force)
    if as_json:
        print_json(payload)
    elif not state.quiet:
        _summary(rows, results, sens, failed, bool(tru))
        for k, inf in found.items():
            if "ambiguous" in inf:
                info(f"[yellow]warning:[/] {k}: LED labelling {inf['ambiguous']}")
        if out is not None:
            info(f"wrote {out / 'poses.csv'}, {out / 'poses.json'} and {len(results)} Mfitvid matrix file(s)")
    if failed:
        for n, e in failed:
            info(f"[yellow]rejected[/] {n}: {e}")
        raise typer.Exit(EXIT_PARTIAL)


def _observations(avi1, pixels, images, geometry, model, labelling, sigma):
    """Every image's marker observations (``{image: Observation}``), the LED finding of each
    image searched, and the images whose LEDs could not be found (``(name, reason)``)."""
    from camchar.calib.formats.avi1 import read_avi1
    from camchar.pose.observations import load_pixels, observation_from_avi1

    obs, found, bad_images = {}, {}, []
    for p in avi1 or []:
        o = observation_from_avi1(read_avi1(p), geometry)
        if o.image in obs:
            o.image = str(p)
        obs[o.image] = o
    if pixels:
        obs.update(load_pixels(pixels, geometry))
    if images:
        from camchar.pose.labelling import IMAGE_SUFFIXES, observation_from_image

        if not images.is_dir():
            raise InputError("not a folder", images)
        files_ = sorted(p for p in images.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        if not files_:
            raise InputError("no images (png, jpg, bmp, tif) in this folder", images)
        for p in progress(files_, total=len(files_), description="LEDs"):
            try:
                o, inf = observation_from_image(p, model, geometry, labelling, sigma)
            except InputError as e:
                bad_images.append((p.stem, str(e)))
                continue
            obs[o.image] = o
            found[o.image] = inf
        if not obs:  # not one usable input: an error, not a partial batch
            raise InputError(bad_images[0][1] if len(bad_images) == 1 else
                             f"none of the {len(bad_images)} images could be used (first: {bad_images[0][1]})")
    return obs, found, bad_images


def _fit_all(model, obs: dict, sigma: float, tru: dict):
    """The pose of every observation: ``({image: PoseResult}, [(image, reason) of the failed]``)."""
    from camchar.pose.fit import fit_pose

    results, failed = {}, []
    for name, o in progress(list(obs.items()), total=len(obs), description="pose"):
        try:
            r = fit_pose(model, o.xyz, o.pixels, sigma_rad=sigma, start_xyz=tru.get(name),
                         labels=o.labels, source=o.path or name)
        except InputError as e:
            failed.append((name, str(e)))
            continue
        if not _finite(r):
            failed.append((name, f"{o.path or name}: the fit gave non-finite values (check the calibration "
                                 "and the marker positions)"))
            continue
        results[name] = r
    return results, failed


def _check_options(sigma, camera, out) -> None:
    from camchar.io.numbers import check_int, check_number

    check_number(sigma, "--sigma", low=0, low_open=True, high=1.0)
    check_int(camera, "--camera", low=0, high=63)
    if out is not None and out.exists() and not out.is_dir():
        raise InputError("--out must be a folder; this is a file", out)


def _finite(r) -> bool:
    return bool(np.all(np.isfinite(r.params)) and np.all(np.isfinite(r.residuals_px)))


def _summary(rows, results, sens, failed, have_truth):
    import re

    from rich.table import Table

    from camchar.cli.common import console

    t = Table(title="camera pose: X Y Z m (target NED), yaw pitch roll deg (3-2-1), ± 1 sd")
    cols = ["image", "X", "Y", "Z", "yaw", "pitch", "roll", "rms px"] + (["dX", "dY", "dZ"] if have_truth else [])
    for c in cols:
        t.add_column(c, justify="right", no_wrap=True)
    for r in rows:
        vals = [r["image"]] + [f"{r[n]:.2f}±{r['sd_' + n]:.2f}" for n in "XYZ"] + [
            f"{r[n]:.1f}±{r['sd_' + n]:.1f}" for n in ("yaw", "pitch", "roll")] + [f"{r['rms_px']:.2f}"]
        if have_truth:
            vals += [f"{r[k]:+.2f}" for k in ("dX", "dY", "dZ")]
        t.add_row(*vals)
    console.print(t)
    pairs: dict = {}
    for name, r in results.items():
        for w in r.warnings:
            m = re.match(r"(\S+) and (\S+) are correlated at ([-+.\d]+)", w)
            if m:
                pairs.setdefault((m.group(1), m.group(2)), []).append(float(m.group(3)))
            else:
                console.print(f"[yellow]warning:[/] {name}: {w}")
    for (a, b), cs in pairs.items():
        worst = max(cs, key=abs)
        console.print(f"[yellow]warning:[/] {a} and {b} correlated beyond ±0.95 "
                      f"in {len(cs)} of {len(results)} image(s) "
                      f"(up to {worst:+.3f}): the marker layout barely separates them")
    for name, s in sens.items():
        console.print(f"sensitivity {name}: " + "; ".join(
            f"{k}: " + ", ".join(f"{p}={v:+.3g}" for p, v in d.items()) for k, d in s.items()))
