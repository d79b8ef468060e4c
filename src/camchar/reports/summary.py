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
    rows = []
    for cr in res.calibrations:
        cal = cr.cal
        w, h = cal.image_size
        rec = cal.recommended.model if cal.recommended else DASH
        rows.append([cr.name, f"{w} x {h}", board_text(cal), str(cal.data.n_views_total or DASH),
                     str(cal.data.n_views_used or DASH), str(len(cal.data.rejected)), rec])
    doc.paragraph(f"Results folder: {res.root}.")
    dates = sorted({str(x) for x in [*(cr.cal.created for cr in res.calibrations),
                                      (res.colour or {}).get("created"), (res.visibility or {}).get("created")] if x})
    if dates:
        doc.paragraph("Results created: " + ", ".join(dates) + ".")
    if rows:
        doc.table(["calibration set", "image (px)", "board", "views found", "used", "rejected", "recommended"],
                  rows, caption="Data used (from each calibration.json).")
        for cr in res.calibrations:
            s = recommendation_sentence(cr.cal)
            if s:
                doc.paragraph(f"{cr.name}: {s}", weight="bold")
    else:
        doc.paragraph("No calibration results: run " + FILL_COMMANDS["calibration"] + ".", color="0.35")
    if res.colour:
        for cam, v in C.led_recommendations(res.colour).items():
            doc.paragraph(f"Colour, recommended LED detector: {v}.")
    if res.visibility and res.visibility.get("recommendation"):
        doc.paragraph(f"LED visibility: {res.visibility['recommendation']}")
    doc.heading("Warnings", 2)
    warn = _warnings(res)
    if warn:
        doc.bullets(warn, color="darkred")
    else:
        doc.paragraph("None recorded in the result files.")
    skipped_list(doc, res)


def skipped_list(doc, res: Results) -> None:
    """What was skipped (and why), and which sections had no data (and the command that fills them)."""
    doc.heading("Skipped", 2)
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
