"""The 2008 study's printed Elterman table, kept as printed, beside the corrected one.

What is wrong with the printed table (Cranfield University MSc thesis, 2008, College of
Aeronautics, citing Elterman 1968, AFCRL-68-0153; checked against Elterman's own columns):

* the colour labels are rotated: the printed "blue 470 nm" row is Elterman's 650 nm column,
  "green 568 nm" is 450 nm and "red 660 nm" is 550 nm (Rayleigh ~ lambda^-4 must be largest
  in the blue; the printed ratios fit 650/450/550 exactly);
* the "red" aerosol at 0 km is printed 1.58e-3 for 1.58e-1 (the parts must sum to 0.170);
* the "green" extinction at 5 km is printed 2.14e-2 for 2.16e-2 (its parts sum to 2.163e-2).

:func:`study_comparison` lists, per printed row, the printed values, Elterman's values at
the relabelled wavelength (his total; parts as printed in the study, which are his), camchar's
rebuilt parts, and the parts at the wavelength the study *meant* (470, 568, 660 nm), with a
note for every disagreement.

References
----------
- Elterman, L. (1968). AFCRL-68-0153.

Examples
--------
>>> rows = study_comparison()
>>> [f for r in rows for f in r["flags"]]  # doctest: +NORMALIZE_WHITESPACE
['extinction printed 2.14e-02, Elterman 2.16e-02 (typing slip: its parts sum to 2.163e-2)',
 'aerosol printed 1.58e-03, Elterman 1.58e-01 (typing slip: exponent)']
"""

from __future__ import annotations

from camchar.atmosphere._data import provenance, read_table
from camchar.atmosphere.elterman import elterman_components, extinction

__all__ = ["study_table_as_printed", "study_comparison", "STUDY_SLIPS", "RELABEL"]

#: printed colour -> (printed wavelength, Elterman wavelength actually tabulated)
RELABEL = {"blue": (470, 650), "green": (568, 450), "red": (660, 550)}

#: (colour, altitude_km, quantity) -> (printed, correct)
STUDY_SLIPS = {
    ("red", 0.0, "aerosol"): (1.58e-3, 1.58e-1, "typing slip: exponent"),
    ("green", 5.0, "extinction"): (2.14e-2, 2.16e-2, "typing slip: its parts sum to 2.163e-2"),
}

_Q = ("rayleigh", "aerosol", "ozone", "extinction")


def study_table_as_printed() -> list[dict]:
    """The printed rows as dicts (floats; optical thicknesses None where not printed).

    Examples
    --------
    >>> study_table_as_printed()[0]["extinction"]
    0.148
    """
    cols, rows = read_table("study_table_as_printed.csv")
    out = []
    for r in rows:
        d = dict(zip(cols, r))
        for k in cols[1:]:
            d[k] = float(d[k]) if d[k] != "" else None
        out.append(d)
    return out


def study_comparison() -> list[dict]:
    """Printed vs corrected rows with every disagreement explained.

    Returns
    -------
    list of dict
        One per printed row: ``colour``, ``printed_wavelength_nm``, ``elterman_wavelength_nm``,
        ``altitude_km``, ``printed`` (4 values), ``corrected`` (Elterman's, slips fixed),
        ``rebuilt`` (camchar's parts at the Elterman wavelength), ``meant`` (camchar at the
        LED wavelength the label names), ``flags`` (slips), ``notes`` (other differences).

    References
    ----------
    - Elterman, L. (1968). UV, Visible, and IR Attenuation for Altitudes to 50 km. AFCRL-68-0153.
    - Cranfield University MSc thesis (2008, College of Aeronautics): the printed table.
    """
    comp = elterman_components()
    wl = list(comp["wavelength_nm"])
    out = []
    for r in study_table_as_printed():
        colour, h = r["colour"], r["altitude_km"]
        lam_e = int(r["elterman_wavelength_nm"])
        j, i = wl.index(lam_e), int(h)
        printed = {q: r[q] for q in _Q}
        corrected = dict(printed)
        flags = []
        for q in _Q:
            slip = STUDY_SLIPS.get((colour, h, q))
            if slip:
                corrected[q] = slip[1]
                flags.append(f"{q} printed {slip[0]:.2e}, Elterman {slip[1]:.2e} ({slip[2]})")
        corrected["extinction"] = float(comp["total"][i, j])  # Elterman's own total
        rebuilt = {q: float(comp[q][i, j]) for q in _Q[:3]}
        rebuilt["extinction"] = float(comp["total"][i, j])
        e = extinction(float(r["printed_wavelength_nm"]), h)
        meant = {"rayleigh": e.rayleigh_km, "aerosol": e.aerosol_km, "ozone": e.ozone_km, "extinction": e.total_km}
        notes = [f"label '{colour} {int(r['printed_wavelength_nm'])} nm' is Elterman's {lam_e} nm column"]
        for q in _Q[:3]:
            rel = rebuilt[q] / corrected[q] - 1.0
            if abs(rel) > 0.03:
                why = {
                    "ozone": "camchar's ozone uses the AFGL 1986 U.S. Standard ozone profile and 233 K "
                             "Serdyuchenko cross-sections; Elterman used his own ozone profile and Vigroux",
                    "aerosol": "camchar fits one aerosol factor per wavelength to all 51 levels; "
                               "Elterman's own 0 km value differs by the fit residual",
                    "rayleigh": "Bodhaine (1999) cross-section vs Elterman's older refractivity",
                }[q]
                notes.append(f"rebuilt {q} {rebuilt[q]:.3g} vs Elterman {corrected[q]:.3g} ({rel:+.0%}): {why}")
        out.append({
            "colour": colour, "printed_wavelength_nm": int(r["printed_wavelength_nm"]),
            "elterman_wavelength_nm": lam_e, "altitude_km": h,
            "printed": printed, "corrected": corrected, "rebuilt": rebuilt, "meant": meant,
            "flags": flags, "notes": notes,
        })
    return out


def study_table_provenance() -> dict:
    """Header of the printed-table data file."""
    return provenance("study_table_as_printed.csv")
