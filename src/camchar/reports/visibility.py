"""Report section 6, LED visibility, drawn from ``visibility.json`` (schema ``camchar.visibility/1``).

The file is written by :func:`camchar.atmosphere.visibility.write_visibility` (``camchar led
choose``); its ``inputs.camera.ifov_rad`` is the angle per pixel the ranges were computed with
(from a calibration when ``--camera-model`` was given; ``ifov_source`` says which). Printed and
plotted as stored: the LED ranking for the mission, the detection range against altitude and
against background luminance for each LED colour, SNR against range, extinction against
altitude, and the study's Elterman table beside the corrected one.

References
----------
- Elterman, L. (1968). UV, Visible, and IR Attenuation for Altitudes to 50 km. AFCRL-68-0153.
- Koschmieder, H. (1924). Theorie der horizontalen Sichtweite (background luminance and contrast).

Examples
--------
>>> h, rows = range_table({"altitude_km": [0.0, 5.0], "max_range_m": {"red": [61.8, 70.04]}}, "altitude_km", "{:g} km")
>>> h, rows
(['LED', '0 km', '5 km'], [['red', '61.8', '70.04']])
"""

from __future__ import annotations

import numpy as np

from camchar.reports.format import DASH, fmt, fmt_num, fmt_range

__all__ = ["range_table", "mission_sentence", "section_visibility"]

def range_table(curve: dict, key: str, col_fmt: str) -> tuple[list[str], list[list[str]]]:
    """LED rows by ``curve[key]`` columns of ``curve["max_range_m"]`` (metres)."""
    xs = list(curve.get(key) or [])
    header = ["LED"] + [col_fmt.format(x) for x in xs]
    rows = [[str(led)] + [fmt_range(v) for v in vals] for led, vals in (curve.get("max_range_m") or {}).items()]
    return header, rows


def mission_sentence(vis: dict) -> str:
    """The mission and the camera the ranges were computed for, from ``visibility.json`` inputs."""
    i = vis.get("inputs") or {}
    bg = i.get("background") or {}
    cam = i.get("camera") or {}
    ifov = cam.get("ifov_rad") or [None, None]
    apx = (f"{fmt(ifov[0] * 1e3 if ifov[0] else None, '{:.3f}')} x "
           f"{fmt(ifov[1] * 1e3 if ifov[1] else None, '{:.3f}')} mrad")
    vk = i.get("visibility_km")
    return (f"Mission: altitude {i.get('altitude_km', DASH)} km, range {i.get('range_m', DASH)} m, background "
            f"{bg.get('name', DASH)} ({bg.get('luminance_cd_m2', DASH)} cd/m^2); atmosphere {i.get('method', DASH)}"
            f"{'' if vk is None else f', visibility {vk} km'}. Camera {cam.get('name', DASH)} with angle per pixel "
            f"{apx} ({cam.get('ifov_source') or 'camera preset'}); detection needs SNR >= "
            f"{i.get('snr_threshold', DASH)} and contrast >= {i.get('clutter_contrast', DASH)}.")


def _loglog(ax, x, curves: dict, xlabel: str, ylabel: str, title: str, mark_x=None, logx: bool = False):
    x = np.asarray(x, float)
    zeros = []
    for k, (name, v) in enumerate(curves.items()):
        y = np.asarray(v, float)
        ax.plot(x, np.where(y > 0, y, np.nan), "o-", ms=2.5, lw=0.9, color=f"C{k}", label=name)
        if (y <= 0).any():
            zeros.append((k, y <= 0))
    if logx:
        ax.set_xscale("log")
    any_positive = any(np.any(np.asarray(v, float) > 0) for v in curves.values())
    if any_positive:
        ax.set_yscale("log")
    # never detected there: marked on the bottom axis, not dropped silently
    bottom = ax.get_ylim()[0]
    for k, zero in zeros:
        ax.plot(x[zero], np.full(zero.sum(), bottom), "x", ms=3, color=f"C{k}", clip_on=False)
    if mark_x is not None:
        ax.axvline(mark_x, color="0.4", lw=0.6, ls="--")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(frameon=False, fontsize=5.5)


def section_visibility(doc, res) -> None:
    v = res.visibility
    if not v:
        return
    doc.heading("6 LED visibility")
    doc.paragraph(f"From {res.visibility_path}. " + mission_sentence(v))
    rec = v.get("recommendation")
    if rec:
        doc.paragraph(f"Recommendation: {rec}", weight="bold")
    for w in v.get("warnings") or []:
        doc.paragraph(f"Warning: {w}", color="darkred")
    table = v.get("table")
    cols = [("rank", "rank"), ("led", "LED"), ("colour", "colour"), ("peak_nm", "peak nm"),
            ("required_luminous_cd", "required cd"), ("required_electrical_W", "required W"),
            ("margin", "margin"), ("max_range_m", "max range m"), ("limiting", "limited by"), ("feasible", "feasible")]
    if isinstance(table, list) and table and isinstance(table[0], dict):
        def cell(k, x):
            if k == "max_range_m":
                return fmt_range(x)
            return (fmt_num(x) if isinstance(x, (int, float)) and not isinstance(x, bool)
                    else str(DASH if x is None else x))
        doc.table([c for _, c in cols], [[cell(k, r.get(k)) for k, _ in cols] for r in table],
                  caption="LED ranking for the mission (visibility.json 'table'): intensity and electrical power "
                  "needed at the mission range, margin = datasheet / required intensity (>= 1: detected), and "
                  "the largest range at which the datasheet LED is detected.",
                  align=["right", "left", "left"] + ["right"] * 5 + ["left", "left"], size=7)
    cv = v.get("curves") or {}
    inp = v.get("inputs") or {}
    alt = cv.get("range_vs_altitude") or {}
    bgc = cv.get("range_vs_background") or {}
    if alt.get("max_range_m") or bgc.get("max_range_m"):
        doc.heading("6.1 Detection range against altitude and background", 2)
        axs = doc.axes(3.0, ncols=2, bottom_pad_in=0.5,
                       caption="Largest range at which each LED colour is detected by this camera "
                               "(its angle per pixel above), left against flight altitude at the mission background, "
                               "right against background luminance at the mission altitude; "
                               "dashed: the mission's value; x on the axis: not detected at any range.")
        if alt.get("max_range_m"):
            _loglog(axs[0], alt["altitude_km"], alt["max_range_m"], "altitude (km)", "max detection range (m)",
                    f"background {(inp.get('background') or {}).get('name', '?')}", inp.get("altitude_km"))
        if bgc.get("max_range_m"):
            _loglog(axs[1], bgc["luminance_cd_m2"], bgc["max_range_m"], "background luminance (cd/m$^2$)",
                    "max detection range (m)", f"altitude {inp.get('altitude_km', '?')} km",
                    (inp.get("background") or {}).get("luminance_cd_m2"), logx=True)
        if alt.get("max_range_m"):
            h, rows = range_table(alt, "altitude_km", "{:g} km")
            doc.table(h, rows, size=6.5, caption="Detection range (m) against altitude "
                      "(visibility.json curves.range_vs_altitude).")
        if bgc.get("max_range_m"):
            h, rows = range_table(bgc, "luminance_cd_m2", "{:.2g}")
            doc.table(h, rows, size=6, caption="Detection range (m) against background luminance in cd/m^2 "
                      "(visibility.json curves.range_vs_background).")
    snr = cv.get("snr_vs_range") or {}
    ext = cv.get("extinction_vs_altitude") or {}
    if snr.get("snr") or ext.get("total_km"):
        doc.heading("6.2 SNR and extinction", 2)
        axs = doc.axes(3.0, ncols=2, bottom_pad_in=0.5,
                       caption="Left: the camera's SNR of each LED against range at the mission "
                               "altitude and background (dashed: the detection threshold). Right: total extinction "
                               "(Elterman 1968 atmosphere) at each LED's peak wavelength against altitude.")
        if snr.get("snr"):
            ax = axs[0]
            for k, (name, y) in enumerate(snr["snr"].items()):
                ax.loglog(snr["range_m"], np.maximum(np.asarray(y, float), 1e-3), lw=0.9, color=f"C{k}", label=name)
            ax.axhline(snr.get("threshold", 6), color="k", ls="--", lw=0.7)
            if inp.get("range_m"):
                ax.axvline(inp["range_m"], color="0.4", lw=0.6, ls=":")
            ax.set(xlabel="range (m)", ylabel="SNR", title="camera SNR of the LED")
            ax.legend(frameon=False, fontsize=5.5)
        if ext.get("total_km"):
            ax = axs[1]
            for k, (name, y) in enumerate(ext["total_km"].items()):
                ax.semilogx(y, ext["altitude_km"], lw=0.9, color=f"C{k}", label=name)
            ax.set(xlabel="extinction (km$^{-1}$)", ylabel="altitude (km)", title="Elterman extinction")
            ax.legend(frameon=False, fontsize=5.5)
    st = v.get("study_table") or []
    if st:
        doc.heading("6.3 The study's Elterman table, corrected", 2)
        rows = []
        for r in st:
            def e(k):
                return fmt_num((r.get(k) or {}).get("extinction"))
            rows.append([f"{r.get('colour', '')} {r.get('printed_wavelength_nm', '')}",
                         str(r.get("elterman_wavelength_nm", "")), fmt_num(r.get("altitude_km")), e("printed"),
                         e("corrected"), e("rebuilt"), e("meant"), "; ".join(map(str, r.get("flags") or [])) or DASH])
        doc.table(["printed as", "Elterman nm", "h km", "printed", "corrected", "rebuilt", "at the label nm", "flags"],
                  rows, size=6.5, align=["left"] + ["right"] * 6 + ["left"],
                  caption="Total extinction (km^-1) as printed in the study, corrected for its typing slips, "
                  "rebuilt by camchar, and what it is at the wavelength the study's label names "
                  "(visibility.json study_table).")
        notes = sorted({n for r in st for n in (r.get("notes") or []) if "is Elterman's" in n})
        if notes:
            doc.paragraph("The study's colour labels are rotated: " + "; ".join(notes) + ".", size=7.5)
