"""Report section 4, the model comparison: ``calibration.json``'s ``comparison`` rows and
``model_diff`` table, and the recommendation.

Examples
--------
>>> h, r = comparison_rows([{"model": "poly1", "rms_per_point_px": 1.23456,
...                          "fov_deg": {"horizontal": 92.0}, "max_diff_px": {"heikkila": 7.5}}])
>>> h, r
(['model', 'RMS/point px', 'FOV h deg', 'max diff px (vs)'], [['poly1', '1.235', '92.00', '7.500 (heikkila)']])
"""

from __future__ import annotations

import math

from camchar.reports.format import DASH, fmt, fmt_deg, fmt_num, fmt_px, is_num
from camchar.reports.results import Results
from camchar.reports.summary import recommendation_sentence

__all__ = ["comparison_rows", "section_comparison"]

_COLUMN_NAMES = {
    "model": "model", "lens_model": "lens model", "n_params": "params", "rms_per_point_px": "RMS/point px",
    "rms_per_coordinate_px": "RMS/coord px", "rms_angle_rad": "RMS angle mrad", "cv_rms_px": "CV RMS px",
    "fx": "fx px", "fy": "fy px", "cx": "cx px", "cy": "cy px", "fov_deg.horizontal": "FOV h deg",
    "fov_deg.vertical": "FOV v deg", "fov_deg.diagonal": "FOV d deg", "max_diff_px": "max diff px (vs)",
}
#: Columns not printed: their content is in the model_diff table printed below the comparison.
_LEFT_OUT = {"max_diff_observed_px"}


def _flatten_row(row: dict) -> dict:
    out = {}
    for k, v in row.items():
        if k in _LEFT_OUT:
            continue
        if k == "max_diff_px" and isinstance(v, dict):
            good = {o: x for o, x in v.items() if is_num(x) and math.isfinite(float(x))}
            out[k] = f"{fmt_px(max(good.values()))} ({max(good, key=good.get)})" if good else DASH
        elif isinstance(v, dict):
            out.update({f"{k}.{kk}": vv for kk, vv in v.items()})
        else:
            out[k] = v
    return out


def _cell(k: str, v) -> str:
    if not is_num(v):
        return DASH if v is None else str(v)
    if k == "rms_angle_rad":
        return fmt(float(v) * 1e3, "{:.3g}")
    if k.endswith("_px"):
        return fmt_px(v)
    if "deg" in k:
        return fmt_deg(v)
    if k in ("fx", "fy", "cx", "cy"):
        return fmt(v, "{:.2f}")
    return fmt_num(v)


def comparison_rows(comparison) -> tuple[list[str], list[list[str]]]:
    """Header and formatted rows of ``calibration.json``'s ``comparison`` rows.

    Every column the rows hold (``fov_deg`` split into three columns; ``max_diff_px`` shown as the
    largest difference to any other model).
    """
    flat = [_flatten_row(r) for r in comparison]
    keys: list[str] = []
    for row in flat:
        keys += [k for k in row if k not in keys]
    return [_COLUMN_NAMES.get(k, k) for k in keys], [[_cell(k, row.get(k)) for k in keys] for row in flat]


def section_comparison(doc, res: Results) -> None:
    if not res.calibrations:
        return
    doc.heading("4 Model comparison")
    for cr in res.calibrations:
        if cr.cal.comparison:
            header, rows = comparison_rows(cr.cal.comparison)
            doc.table(header, rows, caption=f"{cr.name}: models compared (from calibration.json 'comparison'). "
                      "RMS per point is OpenCV's figure, RMS per coordinate mrcal's.", size=7)
        if cr.cal.model_diff:
            doc.table(["model A", "model B", "max diff px", "RMS diff px", "max observed px", "rotation deg"],
                      [[d.a, d.b, fmt_px(d.max_px), fmt_px(d.rms_px), fmt_px(d.max_observed_px),
                        fmt_deg(d.rotation_deg)] for d in cr.cal.model_diff],
                      caption=f"{cr.name}: projection differences between models over the whole image and where "
                              "there were observations, after the best-fitting rotation (mrcal's 'diff'), from "
                              "calibration.json 'model_diff'.")
        s = recommendation_sentence(cr.cal)
        if s:
            doc.paragraph(s)
    doc.paragraph("The Mfitvid image-calibration files are printed verbatim in the appendix.")
