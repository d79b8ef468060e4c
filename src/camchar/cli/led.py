"""``camchar led``: choose an LED colour and power for a camera, altitude, range and background."""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path
from typing import Optional

import typer

from camchar.cli.common import console, handle_errors, info, print_json

sub = typer.Typer(help="LED marker visibility: choose colour and power, detection range.", no_args_is_help=True)


def _check(altitude_km, visibility_km, snr, clutter_contrast, background_cd_m2, range_m=None) -> None:
    """Refuse option values the visibility model cannot use, naming the option."""
    from camchar.io.numbers import check_number

    check_number(altitude_km, "--altitude-km", low=-1, high=100)
    if range_m is not None:
        check_number(range_m, "--range-m", low=0, low_open=True, high=1e6)
    if visibility_km is not None:
        check_number(visibility_km, "--visibility-km", low=0, low_open=True, high=1e4)
    check_number(snr, "--snr", low=0, low_open=True, high=1e6)
    check_number(clutter_contrast, "--clutter-contrast", low=0, high=1e6)
    if background_cd_m2 is not None:
        check_number(background_cd_m2, "--background-cd-m2", low=0, high=1e10)


@contextmanager
def _tables_only(altitude_km):
    """The LED commands use the atmosphere tables without extrapolation: say so with the option."""
    from camchar.errors import InputError

    try:
        yield
    except InputError as e:
        if "extrapolate" not in e.message:
            raise
        why = e.message.split(";")[0]
        raise InputError(f"--altitude-km {altitude_km:g}: {why} (the LED commands do not extrapolate)") from None


def _setup(camera, camera_model, background, background_cd_m2):
    from camchar.atmosphere.observer import camera_from_calibration, get_background, get_camera

    cam = get_camera(camera)
    if camera_model is not None:
        cam = camera_from_calibration(cam, camera_model)
    bg = get_background(background, background_cd_m2)
    return cam, bg


_ALT = typer.Option(..., "--altitude-km", help="Flight altitude (km).")
_BG = typer.Option("day", "--background",
                   help="Background preset: night, twilight, indoor, overcast, day, sunlit-cloud.")
_BGL = typer.Option(None, "--background-cd-m2", help="Background luminance (cd/m^2); overrides --background.")
_CAM = typer.Option("eyecam", "--camera", help="Camera preset: eyecam or machine-vision.")
_CAMF = typer.Option(None, "--camera-model", help="camchar calibration file: angle per pixel from it.")
_VIS = typer.Option(None, "--visibility-km", help="Meteorological optical range (km); default Elterman clear ~23 km.")
_SNR = typer.Option(6.0, "--snr", help="SNR threshold for detection.")
_CLUT = typer.Option(0.05, "--clutter-contrast", help="Minimum point/background contrast (clutter term).")


def _verdict(row: dict) -> str:
    """Whether one datasheet unit does the job, else how many it takes (or that none will)."""
    if row.get("feasible"):
        return "detected"
    if row.get("achievable") and row.get("margin", 0) > 0:
        return f"needs {int(-(-1 // row['margin']))} units"
    return "not detectable"


@sub.command("choose")
@handle_errors
def choose_cmd(
    altitude_km: float = _ALT,
    range_m: float = typer.Option(..., "--range-m", help="Range at which the marker must be detected (m)."),
    background: str = _BG,
    background_cd_m2: Optional[float] = _BGL,
    camera: str = _CAM,
    camera_model: Optional[Path] = _CAMF,
    visibility_km: Optional[float] = _VIS,
    snr: float = _SNR,
    clutter_contrast: float = _CLUT,
    as_json: bool = typer.Option(False, "--json", help="Print JSON."),
    out: Optional[Path] = typer.Option(None, "--out", help="Write DIR/visibility.json and plots."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing visibility.json."),
) -> None:
    """Rank LED colours by the intensity and electrical power they need at the given range."""
    from camchar.atmosphere.visibility import choose_led, visibility_report, write_visibility
    from camchar.errors import InputError

    from camchar.io.atomic import check_folder_writable

    _check(altitude_km, visibility_km, snr, clutter_contrast, background_cd_m2, range_m)
    if out is not None:
        if out.exists() and not out.is_dir():
            raise InputError("--out must be a folder; this is a file", out)
        check_folder_writable(out)
    cam, bg = _setup(camera, camera_model, background, background_cd_m2)
    with _tables_only(altitude_km):
        if out is not None:
            rep = write_visibility(out, visibility_report(altitude_km, range_m, cam, bg, visibility_km, snr,
                                                          clutter_contrast), force=force)
            table, rec = rep["table"], rep["recommendation"]
        else:
            table, rec = choose_led(altitude_km, range_m, cam, bg, visibility_km, snr_threshold=snr,
                                    clutter_contrast=clutter_contrast)
    if as_json:
        print_json({"table": table, "recommendation": rec, "camera": cam.name, "ifov_rad": cam.ifov_rad,
                    "ifov_source": cam.ifov_source, "background_cd_m2": bg.luminance_cd_m2})
        return
    from rich.table import Table

    tab = Table(title=f"{cam.name}, {altitude_km:g} km, {range_m:g} m, background {bg.name} "
                      f"{bg.luminance_cd_m2:g} cd/m^2")
    for col in ("#", "LED", "nm", "need mW/sr", "need cd", "need W", "margin x", "max range m", "one unit", "limit"):
        tab.add_column(col, justify="right" if col not in ("LED", "limit", "one unit") else "left")
    for r in table:
        tab.add_row(str(r["rank"]), r["led"], f"{r['peak_nm']:g}", f"{r['required_radiant_W_sr'] * 1e3:.3g}",
                    f"{r['required_luminous_cd']:.3g}", f"{r['required_electrical_W']:.3g}", f"{r['margin']:.2g}",
                    f"{r['max_range_m']:.3g}", _verdict(r), r["limiting"])
    console.print(tab)
    info("margin and max range are for one datasheet unit; power assumes intensity proportional to drive and "
         "the LED's own beam (a narrow beam must be pointed at the camera).")
    info(rec)
    if out is not None:
        info(f"wrote {out / 'visibility.json'} and plots")


@sub.command("range")
@handle_errors
def range_cmd(
    altitude_km: float = _ALT,
    led: str = typer.Option("L-53SRC-DW", "--led", help="LED name (see data/leds.yaml) or 'all'."),
    background: str = _BG,
    background_cd_m2: Optional[float] = _BGL,
    camera: str = _CAM,
    camera_model: Optional[Path] = _CAMF,
    visibility_km: Optional[float] = _VIS,
    snr: float = _SNR,
    clutter_contrast: float = _CLUT,
    leds_file: Optional[Path] = typer.Option(None, "--leds-file", help="YAML file of LEDs (like data/leds.yaml)."),
    as_json: bool = typer.Option(False, "--json", help="Print JSON."),
) -> None:
    """Maximum detection range of an LED for the camera (and the eye, Allard's law, for comparison)."""
    from camchar.atmosphere.led import load_leds
    from camchar.atmosphere.visibility import human_max_range, max_detection_range
    from camchar.errors import InputError

    from camchar.io.textfile import read_text

    _check(altitude_km, visibility_km, snr, clutter_contrast, background_cd_m2)
    cam, bg = _setup(camera, camera_model, background, background_cd_m2)
    if leds_file is not None:
        read_text(leds_file, "YAML")  # a missing, binary or unreadable file: one message naming it
    leds = load_leds(leds_file)
    names = list(leds) if led == "all" else [led]
    for n in names:
        if n not in leds:
            raise InputError(f"unknown LED {n!r}; known: {', '.join(sorted(leds))}")
    rows = []
    with _tables_only(altitude_km):
        for n in names:
            rng = max_detection_range(leds[n], altitude_km, cam, bg, visibility_km=visibility_km, snr_threshold=snr,
                                      clutter_contrast=clutter_contrast)
            eye = human_max_range(leds[n], altitude_km, bg, visibility_km)
            rows.append({"led": n, "camera_max_range_m": rng, "eye_max_range_m": eye})
    if as_json:
        print_json({"camera": cam.name, "background_cd_m2": bg.luminance_cd_m2, "altitude_km": altitude_km,
                    "rows": rows})
        return
    for r in rows:
        info(f"{r['led']}: camera {cam.name} detects to {r['camera_max_range_m']:.4g} m; "
             f"eye (Allard, indicative) {r['eye_max_range_m']:.4g} m")


def register(app: typer.Typer) -> None:
    app.add_typer(sub, name="led")
