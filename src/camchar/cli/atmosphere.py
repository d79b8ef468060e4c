"""``camchar atmosphere``: Elterman extinction, path transmittance, the study's table corrected."""

from __future__ import annotations

from typing import Optional

import typer

from camchar.cli.common import console, handle_errors, info, print_json

sub = typer.Typer(help="Atmospheric attenuation (Elterman 1968 clear standard atmosphere).", no_args_is_help=True)

_METHOD = typer.Option("elterman1968", "--method", help="elterman1968 (tables) or first-principles.")
_EXTRA = typer.Option(False, "--extrapolate", help="Allow wavelengths/altitudes outside the tables.")
_VIS = typer.Option(None, "--visibility-km", help="Meteorological optical range (km); default Elterman's clear ~23 km.")
_JSON = typer.Option(False, "--json", help="Print JSON.")


def _check(wavelength_nm, altitude_km, visibility_km=None, range_m=None, slant_to_km=None) -> None:
    """Refuse non-finite or impossible option values, naming the option."""
    from camchar.io.numbers import check_number

    check_number(wavelength_nm, "--wavelength-nm", low=0, low_open=True, high=1e6)
    check_number(altitude_km, "--altitude-km", low=-1, high=1e3)
    if slant_to_km is not None:
        check_number(slant_to_km, "--slant-to-km", low=-1, high=1e3)
    if range_m is not None:
        check_number(range_m, "--range-m", low=0, high=1e8)
    if visibility_km is not None:
        check_number(visibility_km, "--visibility-km", low=0, low_open=True, high=1e4)


@sub.command("extinction")
@handle_errors
def extinction_cmd(
    wavelength_nm: float = typer.Option(..., "--wavelength-nm", help="Wavelength (nm)."),
    altitude_km: float = typer.Option(..., "--altitude-km", help="Altitude (km)."),
    visibility_km: Optional[float] = _VIS,
    method: str = _METHOD,
    extrapolate: bool = _EXTRA,
    as_json: bool = _JSON,
) -> None:
    """Rayleigh, aerosol, ozone and total extinction coefficients (km^-1) with their sources."""
    from camchar.atmosphere import extinction

    _check(wavelength_nm, altitude_km, visibility_km)
    e = extinction(wavelength_nm, altitude_km, method=method, visibility_km=visibility_km, extrapolate=extrapolate)
    if as_json:
        print_json(e.to_dict())
        return
    info(f"{wavelength_nm:g} nm at {altitude_km:g} km ({method}"
         + (f", visibility {visibility_km:g} km" if visibility_km else "") + "), km^-1:")
    for part in ("rayleigh", "aerosol", "ozone"):
        info(f"  {part:9s} {getattr(e, part + '_km'):.3e}   {e.sources.get(part, '')}")
    info(f"  {'total':9s} {e.total_km:.3e}   {e.sources.get('total', '')}")
    if abs(e.closure_km) > 0:
        info(f"  (parts sum - total = {e.closure_km:+.2e})")


@sub.command("transmittance")
@handle_errors
def transmittance_cmd(
    wavelength_nm: float = typer.Option(..., "--wavelength-nm", help="Wavelength (nm)."),
    range_m: float = typer.Option(..., "--range-m", help="Path length (slant range), metres."),
    altitude_km: float = typer.Option(..., "--altitude-km", help="Observer altitude (km)."),
    slant_to_km: Optional[float] = typer.Option(None, "--slant-to-km", help="Altitude of the far end (km)."),
    visibility_km: Optional[float] = _VIS,
    method: str = _METHOD,
    extrapolate: bool = _EXTRA,
    as_json: bool = _JSON,
) -> None:
    """Direct transmittance along a horizontal or slant path."""
    from camchar.atmosphere import transmittance

    _check(wavelength_nm, altitude_km, visibility_km, range_m, slant_to_km)
    t = transmittance(wavelength_nm, range_m, altitude_km, slant_to_km=slant_to_km, method=method,
                      visibility_km=visibility_km, extrapolate=extrapolate)
    if as_json:
        print_json(t.to_dict())
        return
    path = "horizontal" if slant_to_km is None else f"slant to {slant_to_km:g} km"
    info(f"{wavelength_nm:g} nm, {range_m:g} m {path} from {altitude_km:g} km: "
         f"optical depth {t.optical_depth:.4g}, transmittance {t.transmittance:.4f}")


@sub.command("table")
@handle_errors
def table_cmd(as_json: bool = _JSON) -> None:
    """The study's printed Elterman table beside the corrected one, with every disagreement."""
    from rich.table import Table

    from camchar.atmosphere.study import study_comparison

    rows = study_comparison()
    if as_json:
        print_json(rows)
        return
    tab = Table(title="Study table as printed vs corrected (km^-1)")
    for col in ("printed label", "Elterman nm", "h km", "part", "printed", "corrected", "rebuilt", "at label nm"):
        tab.add_column(col)
    for r in rows:
        for q in ("rayleigh", "aerosol", "ozone", "extinction"):
            mark = " *" if any(f.startswith(q) for f in r["flags"]) else ""
            tab.add_row(f"{r['colour']} {r['printed_wavelength_nm']}", str(r["elterman_wavelength_nm"]),
                        f"{r['altitude_km']:g}", q, f"{r['printed'][q]:.3g}{mark}", f"{r['corrected'][q]:.3g}",
                        f"{r['rebuilt'][q]:.3g}", f"{r['meant'][q]:.3g}")
    console.print(tab)
    for r in rows:
        for f in r["flags"]:
            info(f"* {r['colour']} {r['altitude_km']:g} km: {f}")
    info("Labels are rotated: printed blue 470 = Elterman 650 nm, green 568 = 450 nm, red 660 = 550 nm; "
         "at the LED wavelengths below ~18 km, 660 nm is attenuated least and 470 nm most.")
    info("Rebuilt-part differences: see `--json` notes (ozone profile AFGL 1986 vs Elterman's; aerosol fit residual).")


def register(app: typer.Typer) -> None:
    app.add_typer(sub, name="atmosphere")
