"""The camera card: page 1 of the report, one table per calibration set with the numbers a user
came for, beside the distortion grid of the recommended model.

Every value is a field of ``calibration.json`` (through
:func:`camchar.calib.result.load_calibration`) or a named function of its recommended model
(:mod:`camchar.reports.lens`); :func:`card_rows` returns them as ``(label, value)`` text, so a test
can compare the page with the file. The LED lines come from ``visibility.json`` (rank-1 LED of
the mission table) and ``colour.json`` (each camera's recommended detector).

Examples
--------
>>> from camchar.calib import PinholeBrown
>>> from camchar.calib.result import StoredCalibration, StoredFit, Recommendation
>>> cam = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=319.5, cy=239.5, k1=-0.2)
>>> fit = StoredFit("h", cam, cam.to_dict(), tuple(cam.param_names), cam.params, cam.params * 0,
...                 cv_rms_px=0.04, fov_deg=cam.field_of_view_deg())
>>> cal = StoredCalibration(path=None, image_size=(640, 480), models={"h": fit},
...                         recommended=Recommendation("h", "only one"))
>>> rows = dict(card_rows(cal, pixel_pitch_um=3.0))
>>> rows["focal length"], rows["angle per pixel, centre"]
('500.0 x 500.0 px = 1.500 x 1.500 mm', '2.000 x 2.000 mrad')
"""

from __future__ import annotations

import numpy as np

from camchar.calib.result import StoredCalibration, StoredFit
from camchar.reports import figures as F
from camchar.reports import lens as L
from camchar.reports.format import DASH, fmt, fmt_deg, fmt_px, fmt_range
from camchar.reports.results import Results

__all__ = ["card_rows", "models_tried", "imagecal_choice", "led_rows", "draw_card"]


def imagecal_choice(fit: StoredFit) -> tuple[str, str]:
    """The Mfitvid file to use and how far it is from the fitted model.

    An angle-polynomial model is written exactly; any other model's imagecal file is a fitted
    angle polynomial whose error is stored in ``imagecal_approximation``.
    """
    f = fit.files.get("imagecal")
    if not f:
        return DASH, DASH
    if fit.lens_model == "poly":
        return f, "exact (the model is an angle polynomial)"
    a = next((a for a in fit.imagecal_approximation or () if a.file == f), None)
    if a is None:
        return f, DASH
    text = (f"order {a.order}: max {fmt_px(a.max_px)} px ({fmt(a.max_mrad, '{:.2f}')} mrad), "
            f"RMS {fmt_px(a.rms_px)} px")
    if a.covered_rms_px is not None:
        text += f"; RMS {fmt_px(a.covered_rms_px)} px over the covered image"
    return f, text


def models_tried(cal: StoredCalibration) -> str:
    """Every fitted model with its cross-validated RMS (px per point), best first."""
    fits = sorted(cal.models.values(), key=lambda m: (m.cv_rms_px is None, m.cv_rms_px or 0.0))
    return ", ".join(f"{m.name} {fmt_px(m.cv_rms_px)}" for m in fits) + " px"


def _pair(v, spec: str) -> str:
    return f"{fmt(v[0], spec)} x {fmt(v[1], spec)}"


def card_rows(cal: StoredCalibration, pixel_pitch_um: float | None = None) -> list[tuple[str, str]]:
    """``(label, value)`` rows of one calibration set's card (its recommended model)."""
    fit = cal.recommended_fit
    w, h = cal.image_size
    rows = [("image size", f"{w} x {h} px")]
    if fit is None:
        return rows + [("recommended model", "none named in calibration.json")]
    cam = fit.camera
    fov = fit.fov_deg
    rows.append(("field of view h x v, diagonal",
                 f"{fmt_deg(fov.get('horizontal'))} x {fmt_deg(fov.get('vertical'))}, "
                 f"{fmt_deg(fov.get('diagonal'))} deg"))
    f, _ = L.axis_pinhole(cam)
    mm = f" = {_pair(f * pixel_pitch_um * 1e-3, '{:.3f}')} mm" if pixel_pitch_um else ""
    rows.append(("focal length", f"{_pair(f, '{:.1f}')} px{mm}"))
    ifov_c = L.angle_per_pixel_rad(cam, [L.centre_pixel(cal.image_size)])[0] * 1e3
    ifov_k = L.angle_per_pixel_rad(cam, L.corner_pixels(cal.image_size)).mean(axis=0) * 1e3
    rows.append(("angle per pixel, centre", f"{_pair(ifov_c, '{:.3f}')} mrad"))
    rows.append(("angle per pixel, corners", f"{_pair(ifov_k, '{:.3f}')} mrad"))
    dpx, dpct = L.corner_distortion(cam)
    rows.append(("distortion at the corners", f"{fmt(np.mean(dpx), '{:.1f}')} px ({fmt(np.mean(dpct), '{:.1f}')} %)"))
    rows.append(("recommended model", f"{fit.name} ({fit.lens_model}), {fit.n_free} free parameters"))
    rows.append(("cross-validated RMS",
                 f"{fmt_px(fit.cv_rms_px)} px per point (fit {fmt_px(fit.rms_per_point_px)} px)"))
    u = fit.uncertainty
    if u is not None:
        uc = L.uncertainty_at(u.grid_px, u.stdev_px, [L.centre_pixel(cal.image_size)])[0]
        uk = np.nanmean(L.uncertainty_at(u.grid_px, u.stdev_px, L.corner_pixels(cal.image_size)))
        rows.append(("projection uncertainty", f"centre {fmt_px(uc)} px, corners {fmt_px(uk)} px"))
    else:
        rows.append(("projection uncertainty", DASH))
    file, err = imagecal_choice(fit)
    rows += [("imagecal file", file), ("imagecal error", err)]
    return rows


def led_rows(res: Results) -> list[tuple[str, str]]:
    """The LED verdict (visibility.json, rank-1 LED) and each camera's colour detector (colour.json)."""
    rows = []
    table = (res.visibility or {}).get("table") or []
    best = next((r for r in table if r.get("rank") == 1), table[0] if table else None)
    if isinstance(best, dict):
        inp = (res.visibility or {}).get("inputs") or {}
        rows.append(("LED for the mission", f"{best.get('led', DASH)} ({best.get('colour', DASH)}, "
                     f"{fmt(best.get('peak_nm'), '{:.0f}')} nm) at {inp.get('altitude_km', DASH)} km, "
                     f"{inp.get('range_m', DASH)} m"))
        rows.append(("LED drive needed", f"{fmt(best.get('required_electrical_W'), '{:.3g}')} W "
                     f"({fmt(best.get('required_luminous_cd'), '{:.3g}')} cd), "
                     f"margin {fmt(best.get('margin'), '{:.3g}')}"))
        rows.append(("LED detection range", f"{fmt_range(best.get('max_range_m'))} m"))
    for cam, s in ((res.colour or {}).get("separability") or {}).items():
        rec = (s or {}).get("recommended") or {}
        if rec:
            rows.append((f"colour detector, {cam}", f"{rec.get('feature', DASH)} {rec.get('direction', '')} "
                         f"{fmt(rec.get('detector_threshold'), '{:.3g}')} (AUC {fmt(rec.get('auc'), '{:.3f}')})"))
    return rows


def draw_card(doc, name: str, cal: StoredCalibration, pixel_pitch_um: float | None = None) -> None:
    """One calibration set's card: the table on the left, the distortion grid on the right."""
    rows = card_rows(cal, pixel_pitch_um)
    fig_w = 2.35
    w, h = cal.image_size
    fig_h = fig_w * h / w + 0.45
    table_w = doc.width_in - fig_w - 0.25
    doc.heading(f"Camera: {name}", 2)
    doc.ensure(max(fig_h, 0.17 * (len(rows) + 1)))
    y0 = doc.y
    fit = cal.recommended_fit
    if fit is not None:
        ax = doc.axes_at(doc.left + table_w + 0.45, y0 + 0.1, fig_w - 0.2, fig_h - 0.45)
        F.draw_distortion_grid(ax, fit.camera)
        ax.set_title(f"{fit.name}: a square grid through the lens", fontsize=6.5)
        ax.tick_params(labelsize=5)
        ax.set_xlabel("")
        ax.set_ylabel("")
    doc.table(["", ""], rows, align=["left", "left"], size=7.5, width_in=table_w, header_row=False)
    doc.y = max(doc.y, y0 + fig_h)
    if cal.recommended is not None and cal.recommended.reason:
        doc.paragraph(f"Why {cal.recommended.model}: {cal.recommended.reason}.", size=7.5)
    doc.paragraph(f"Models tried (cross-validated RMS per point): {models_tried(cal)}.", size=7.5)
