"""Report section 1, the summary: data used, the recommended model in one sentence, LED results,
warnings and what was skipped, all read from the result files (nothing recomputed).

Examples
--------
>>> from camchar.calib.result import StoredCalibration, Recommendation
>>> recommendation_sentence(StoredCalibration(path=None, image_size=(64, 48), models={}))
"""

from __future__ import annotations

from camchar.calib.result import StoredCalibration
from camchar.reports import colour as C
from camchar.reports.card import draw_card, led_rows
from camchar.reports.format import DASH, fmt_mrad, fmt_num, fmt_px, is_num
from camchar.reports.results import FILL_COMMANDS, Results

__all__ = ["recommendation_sentence", "section_summary", "board_text"]


def recommendation_sentence(cal: StoredCalibration) -> str | None:
    """One sentence: the recommended model and its accuracy, from ``calibration.json``."""
    m = cal.recommended_fit
    if m is None:
        return None
    acc = []
    if is_num(m.rms_per_point_px):
        acc.append(f"RMS reprojection error {fmt_px(m.rms_per_point_px)} px per point")
    if is_num(m.rms_per_coordinate_px):
        acc.append(f"{fmt_px(m.rms_per_coordinate_px)} px per coordinate")
    if is_num(m.cv_rms_px):
        acc.append(f"cross-validation RMS {fmt_px(m.cv_rms_px)} px")
    if is_num(m.rms_angle_rad):
        acc.append(f"angular RMS {fmt_mrad(m.rms_angle_rad)} mrad")
    s = f"The recommended model is {m.name}" + (": " + ", ".join(acc) if acc else "")
    if cal.data.n_views_used is not None:
        s += f", over {cal.data.n_views_used} views"
    s += "."
    return s + (f" Reason: {cal.recommended.reason}" if cal.recommended.reason else "")


def board_text(cal: StoredCalibration) -> str:
    """``chessboard 9 x 6, 0.026 m`` (or a dash for control points without a board)."""
    b = cal.board
    return DASH if b is None else f"{b.pattern} {b.cols} x {b.rows}, {fmt_num(b.spacing_m)} m"


def _warnings(res: Results) -> list[str]:
    warn = []
    for cr in res.calibrations:
        warn += [f"{cr.name}: {w}" for w in cr.cal.warnings]
        rec = cr.cal.recommended_fit
        if rec is not None:
            warn += [f"{cr.name}/{rec.name}: {w}" for w in rec.warnings]
    if res.colour:
        warn += [f"colour: {w}" for w in C.clipping_warnings(res.colour)]
    if res.visibility:
        warn += [f"visibility: {w}" for w in res.visibility.get("warnings") or []]
    return warn


def section_summary(doc, res: Results) -> None:
    doc.heading("1 Summary")
    for cr in res.calibrations:
        draw_card(doc, cr.name, cr.cal, res.pixel_pitch_um)
    if not res.calibrations:
        doc.paragraph("No calibration results: run " + FILL_COMMANDS["calibration"] + ".", color="0.35")
    leds = led_rows(res)
    if leds:
        doc.heading("LED", 2)
        doc.table(["", ""], leds, align=["left", "left"], size=7.5, header_row=False)
        if res.visibility and res.visibility.get("recommendation"):
            doc.paragraph(f"LED visibility: {res.visibility['recommendation']}", size=7.5)
        for cam, v in C.led_recommendations(res.colour or {}).items():
            doc.paragraph(f"Colour, recommended LED detector: {v}.", size=7.5)
    doc.heading("Data and warnings", 2)
    doc.paragraph(f"Results folder: {res.root}.", size=7.5)
    dates = sorted({str(x) for x in [*(cr.cal.created for cr in res.calibrations),
                                      (res.colour or {}).get("created"), (res.visibility or {}).get("created")] if x})
    if dates:
        doc.paragraph("Results created: " + ", ".join(dates) + ".", size=7.5)
    rows = []
    for cr in res.calibrations:
        cal = cr.cal
        rows.append([cr.name, board_text(cal), str(cal.data.n_views_total or DASH), str(cal.data.n_views_used or DASH),
                     str(len(cal.data.rejected)), str(cal.data.n_points_used or DASH)])
    if rows:
        doc.table(["calibration set", "board", "views found", "used", "rejected", "points used"], rows, size=7)
    doc.heading("Warnings", 3)
    warn = _warnings(res)
    if warn:
        doc.bullets(warn, color="darkred", size=7.5)
    else:
        doc.paragraph("None recorded in the result files.")
    skipped_list(doc, res)


def skipped_list(doc, res: Results) -> None:
    """What was skipped (and why), and which sections had no data (and the command that fills them)."""
    doc.heading("Skipped", 3)
    if res.skipped:
        doc.paragraph("These parts are missing from this report:", weight="bold")
        doc.bullets([s.line() for s in res.skipped], color="darkred")
    else:
        doc.paragraph("Nothing was skipped: every result file found was read and reported.")
    missing = []
    if not res.calibrations:
        missing.append("Geometry (sections 2-4): " + FILL_COMMANDS["calibration"])
    if not res.colour:
        missing.append("Colour response (section 5): " + FILL_COMMANDS["colour"])
    if not res.visibility:
        missing.append("LED visibility (section 6): " + FILL_COMMANDS["visibility"])
    if missing:
        doc.paragraph("Sections without data (and the command that fills them):")
        doc.bullets(missing, color="0.3")
