"""Report section 3, the geometry: one subsection per fitted model with its accuracy, parameters,
residuals, per-view RMS and maps (distortion, angle maps of polynomial models, difference to the
recommended model, projection uncertainty), all from ``calibration.json`` (maps evaluated from
the stored models, never refitted).

References
----------
.. [1] Kogan, D. mrcal, "Differencing" and "Projection uncertainty".
   https://mrcal.secretsauce.net/differencing.html, https://mrcal.secretsauce.net/uncertainty.html
"""

from __future__ import annotations

import math

import numpy as np

from camchar.calib.result import StoredFit
from camchar.reports import figures as F
from camchar.reports.format import fmt_deg, fmt_mrad, fmt_num, fmt_px, fmt_std, is_num
from camchar.reports.results import CalibrationSet, Results, Skipped

__all__ = ["section_geometry", "model_label", "accuracy_line", "strong_correlations", "correlation_line",
           "reference_model", "param_rows", "param_table", "section_coefficients", "BODY_TABLE_MAX_PARAMS"]


def model_label(fit: StoredFit) -> str:
    """``heikkila (pinhole-brown)``: the fit's name and, when different, its lens model."""
    kind = fit.lens_model
    return f"{fit.name} ({kind})" if kind and kind != fit.name else fit.name


def accuracy_line(fit: StoredFit) -> str:
    """RMS figures, field of view and fit time of one model, as stored."""
    line = [f"RMS {fmt_px(fit.rms_per_point_px)} px per point",
            f"{fmt_px(fit.rms_per_coordinate_px)} px per coordinate"]
    if is_num(fit.cv_rms_px):
        line.append(f"cross-validation {fmt_px(fit.cv_rms_px)} px")
    if is_num(fit.rms_angle_rad):
        line.append(f"angular RMS {fmt_mrad(fit.rms_angle_rad)} mrad")
    fov = fit.fov_deg
    if fov:
        line.append("field of view {} x {} deg (diagonal {})".format(
            fmt_deg(fov.get("horizontal")), fmt_deg(fov.get("vertical")), fmt_deg(fov.get("diagonal"))))
    if is_num(fit.fit_time_s):
        line.append(f"fit {fit.fit_time_s:.3g} s")
    return "; ".join(line) + "."


def strong_correlations(fit: StoredFit, threshold: float = 0.95) -> list[tuple[str, str, float]]:
    """Parameter pairs whose stored correlation is at least ``threshold`` in magnitude, strongest first."""
    C = fit.correlation
    names = fit.param_names
    if C is None or len(names) < 2:
        return []
    i, j = np.triu_indices(len(names), 1)
    r = C[i, j]
    keep = np.isfinite(r) & (np.abs(r) >= threshold)
    order = np.argsort(-np.abs(r[keep]), kind="stable")
    return [(names[a], names[b], float(c)) for a, b, c in zip(i[keep][order], j[keep][order], r[keep][order])]


#: Models with more parameters than this have their coefficient table in the appendix.
BODY_TABLE_MAX_PARAMS = 12


def param_rows(fit: StoredFit) -> list[list[str]]:
    """``[name, value, std dev | "fixed"]`` per parameter, as stored."""
    fixed = set(fit.fixed)
    return [[n, fmt_num(v), "fixed" if (n in fixed and not np.isfinite(s)) else fmt_std(s)]
            for n, v, s in zip(fit.param_names, fit.params, fit.param_std)]


def param_table(doc, fit: StoredFit, label: str) -> None:
    """The coefficient table, in column groups read top to bottom when long (spline models)."""
    rows = param_rows(fit)
    header = ["parameter", "value", "std dev"]
    cap = f"{label}: fitted parameters with standard deviations (calibration.json)."
    if len(rows) > 24:
        g = 4
        n = math.ceil(len(rows) / g)
        cols = [rows[k * n:(k + 1) * n] for k in range(g)]
        rows = [[c for col in cols for c in (col[i] if i < len(col) else ["", "", ""])] for i in range(n)]
        header = header * g
        cap = cap[:-1] + f", {len(fit.param_names)} parameters in {g} column groups read top to bottom."
    doc.table(header, rows, caption=cap, size=7 if len(header) == 3 else 6.5)


def correlation_line(fit: StoredFit, most: int = 6) -> str | None:
    """The strongly correlated pairs (|r| >= 0.95), strongest first, or None."""
    pairs = strong_correlations(fit)
    if not pairs:
        return None
    return (f"{len(pairs)} strongly correlated parameter pair(s) (|r| >= 0.95), the strongest: "
            + "; ".join(f"{a}-{b} {r:+.3f}" for a, b, r in pairs[:most]) + ("; ..." if len(pairs) > most else "") + ".")


def _parameters(doc, cr: CalibrationSet, fit: StoredFit) -> None:
    if len(fit.param_names) > BODY_TABLE_MAX_PARAMS:
        doc.paragraph(f"{len(fit.param_names)} parameters ({fit.n_free} free): the coefficient table is in "
                      "Appendix B.", size=7.5)
    elif fit.param_names:
        param_table(doc, fit, fit.name)
    line = correlation_line(fit)
    if line:
        doc.paragraph(line, color="darkred", size=7.5)


def reference_model(cr: CalibrationSet, exclude: str) -> StoredFit | None:
    """The recommended model (or the best non-polynomial one) to compare others against."""
    rec = cr.cal.recommended.model if cr.cal.recommended else None
    order = [rec] + sorted(cr.models, key=lambda n: cr.models[n].rms_per_point_px or 1e9)
    return next((cr.models[n] for n in order if n and n != exclude and n in cr.models
                 and cr.models[n].lens_model != "poly"), None)


def section_geometry(doc, res: Results) -> None:
    if not res.calibrations:
        return
    doc.heading("3 Geometry")
    doc.paragraph("One subsection per fitted model, the recommended one first and in full, the others compact. "
                  "All numbers are those stored in calibration.json; maps are evaluated from the stored models. "
                  "How to read the figures:", size=8)
    doc.bullets(FIGURE_NOTES, size=7.5, color="0.25")
    for cr in res.calibrations:
        rec = cr.cal.recommended.model if cr.cal.recommended else None
        for fit in sorted(cr.models.values(), key=lambda f: f.name != rec):
            try:
                _geometry_model(doc, cr, fit, full=fit.name == rec)
            except Exception as e:  # noqa: BLE001 - one broken model must not lose the report
                res.skipped.append(Skipped(f"{cr.name}/{fit.name} geometry", f"{type(e).__name__}: {e}", str(cr.path)))
                doc.paragraph(f"(the rest of {fit.name} could not be drawn: {type(e).__name__}: {e})", color="darkred")


def _geometry_model(doc, cr: CalibrationSet, fit: StoredFit, full: bool) -> None:
    doc.heading(f"{cr.name} / {model_label(fit)}" + (" (recommended)" if full else ""), 2)
    doc.paragraph(accuracy_line(fit))
    for w in fit.warnings:
        doc.paragraph(f"Warning: {w}", color="darkred", size=7.5)
    _parameters(doc, cr, fit)
    _outliers_line(doc, fit)
    panels = _residual_panels(fit) + _map_panels(cr, fit)
    if full:  # the recommended model: residuals large, then the maps
        res_p = [p for p in panels if p in ("vectors", "hist")]
        _draw_panels(doc, cr, fit, res_p, 2.7, ncols=2)
        _draw_panels(doc, cr, fit, [p for p in panels if p == "per_view"], 1.9, ncols=1)
        _draw_panels(doc, cr, fit, [p for p in panels if p not in res_p and p != "per_view"], 2.45)
    else:  # compact: how it fits and how it differs from the recommended one, no arrows or angle maps
        _draw_panels(doc, cr, fit, [p for p in panels if p in COMPACT_PANELS], 2.3)
    if fit.uncertainty_error:
        doc.paragraph(f"Projection uncertainty: not available ({fit.uncertainty_error}).", size=7, color="0.35")
    elif fit.uncertainty is None:
        doc.paragraph("Projection uncertainty: not stored for this model.", size=7, color="0.35")


#: The panels of a model that is not the recommended one.
COMPACT_PANELS = ("hist", "per_view", "diff", "unc")

#: The figure captions, said once at the top of the section.
FIGURE_NOTES = [
    "Residual vectors (recommended model only): observed minus predicted at each feature, magnified (factor in the "
    "title; colour = length in px). Histogram: the x and y residual components.",
    "Per-view RMS (px) after outlier rejection; red = view holding rejected outliers; dashed = median.",
    "Distortion (recommended model only): displacement of the model's pixels from a pinhole with the same optical "
    "axis and focal length (arrows scaled to the grid; contours in px).",
    "Azimuth and inclination (polynomial angle models): each pixel's ray angles, the Mfitvid angle maps.",
    "Difference: reprojection difference to the recommended model (or the best non-polynomial one) after the best "
    "rotation fitted where there were observations (mrcal's 'diff'; hatched: cells no view reached; colour scale "
    "capped at the 95th percentile; the title prints calibration.json's model_diff maxima over the whole image and "
    "over the observed cells); for a polynomial model this is its systematic error.",
    "Projection uncertainty: the worst-direction standard deviation (px) of a point at the working distance (the "
    "median board distance), from the fit's intrinsics and board poses jointly (mrcal's mean-frames method), as "
    "stored in calibration.json.",
    "Imagecal error (recommended model): how far the rays of the Mfitvid file written for it are from the model's, "
    "in pixels, over the whole image (the file's header gives its maximum and RMS).",
]


def _residual_panels(fit: StoredFit) -> list[str]:
    out = []
    if fit.residuals is not None and len(fit.residuals.observed_px):
        out += ["vectors", "hist"]
    if fit.per_view_rms_px is not None and fit.per_view_rms_px.size:
        out.append("per_view")
    return out


def _map_panels(cr: CalibrationSet, fit: StoredFit) -> list[str]:
    recommended = cr.cal.recommended is not None and cr.cal.recommended.model == fit.name
    imagecal = recommended and fit.camera.name != "poly" and bool(fit.files.get("imagecal"))
    return (["distortion"] + (["az", "el"] if fit.camera.name == "poly" else [])
            + (["diff"] if reference_model(cr, fit.name) else []) + (["unc"] if fit.uncertainty is not None else [])
            + (["imagecal"] if imagecal else []))


def imagecal_error_map(model, poly, step: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """``(grid (M, 2), error (M,) px)``: how far the rays of the angle polynomial ``poly`` (an
    imagecal file) are from ``model``'s at each pixel of a grid, as pixels there (the angle
    between the rays over the angle one pixel spans, as the file's header figures)."""
    from camchar.calib.formats.imagecal import ray_angle

    g = model.pixel_grid(step)
    rays = model.unproject(g)
    one_px = np.sqrt(ray_angle(model.unproject(g + [1.0, 0.0]), rays) * ray_angle(model.unproject(g + [0.0, 1.0]),
                                                                                    rays))
    with np.errstate(invalid="ignore", divide="ignore"):
        return g, ray_angle(poly.unproject(g), rays) / one_px


def _panel_imagecal(doc, ax, cr, fit):
    from camchar.calib.formats.imagecal import read_imagecal

    f = fit.files["imagecal"]
    try:
        poly = read_imagecal(cr.path.parent / f).cameras[0]
    except Exception as e:  # noqa: BLE001 - the panel says why instead of taking the report down
        ax.set_axis_off()
        ax.set_title(f"{f}: not readable ({e})", fontsize=6)
        return
    g, err = imagecal_error_map(fit.camera, poly)
    mm = F.draw_scalar_map(ax, g, err, cr.image_size, label="imagecal error (px)", cmap="cividis",
                           vmax=float(np.nanpercentile(err, 95)))
    doc.fig.colorbar(mm, ax=ax, shrink=0.8)
    ax.set_title(f"{f}: order {poly.order} error (px)\nmedian {fmt_px(float(np.nanmedian(err)))}, "
                 f"max {fmt_px(float(np.nanmax(err)))}", fontsize=6.5)


def _draw_panels(doc, cr: CalibrationSet, fit: StoredFit, panels: list[str], row_h: float, ncols: int = 3) -> None:
    if not panels:
        return
    for k in range(0, len(panels), ncols):  # one band per row, so that rows fill the foot of a page
        row = panels[k:k + ncols]
        axs = doc.axes(row_h, ncols=ncols, wspace_in=0.75 if ncols == 3 else 0.55)
        for ax, p in zip(axs, row):
            _PANELS[p](doc, ax, cr, fit)
        for ax in axs[len(row):]:
            ax.set_axis_off()


def _outliers_line(doc, fit: StoredFit) -> None:
    if not fit.outliers:
        return

    def one(o):
        return (f"{_stem(o.view)} point {o.point if o.point is not None else '?'}"
                + (f" ({o.residual_px:.2f} px)" if is_num(o.residual_px) else ""))
    why = next((o.reason for o in fit.outliers if o.reason), None)
    doc.paragraph(f"Outliers rejected: {len(fit.outliers)}: " + "; ".join(one(o) for o in fit.outliers[:12])
                  + ("; ..." if len(fit.outliers) > 12 else "") + "." + (f" First reason: {why}." if why else ""),
                  size=7)
    flags = _outlier_views(fit)
    if flags.any():
        doc.paragraph("Views holding outliers: " + ", ".join(_stem(v) for v, f in zip(fit.views, flags) if f) + ".",
                      size=7)


def _outlier_views(fit: StoredFit) -> np.ndarray:
    """Per used view: does it hold at least one rejected outlier (``outliers[].view`` is a view name)?"""
    bad = {o.view for o in fit.outliers}
    return np.array([v in bad for v in fit.views], bool)


def _panel_vectors(doc, ax, cr, fit):
    r = fit.residuals
    s = F.draw_residual_vectors(ax, r.observed_px, r.residual_px, cr.image_size)
    ax.set_title(f"residual vectors (x{s:.0f})")


def _panel_hist(doc, ax, cr, fit):
    F.draw_residual_hist(ax, fit.residuals.residual_px)
    ax.set_title("residuals")


def _panel_per_view(doc, ax, cr, fit):
    pv = fit.per_view_rms_px
    flags = _outlier_views(fit) if len(fit.views) == pv.size else np.zeros(pv.size, bool)
    F.draw_per_view_rms(ax, pv, flags, [str(i) for i in range(len(pv))])
    ax.set_title("per-view RMS (px)")


def _panel_distortion(doc, ax, cr, fit):
    g, d = F.distortion_field(fit.camera)
    F.draw_vector_field(ax, g, d, cr.image_size, label="distortion from pinhole (px)")


def _panel_angle(which: int):
    def draw(doc, ax, cr, fit):
        g = fit.camera.pixel_grid(24)
        ang = np.degrees(fit.camera.angles(g))
        mm = F.draw_scalar_map(ax, g, ang[:, which], cr.image_size, cmap="coolwarm",
                               label="azimuth (deg)" if which == 0 else "inclination (deg)")
        doc.fig.colorbar(mm, ax=ax, shrink=0.8)
    return draw


def _panel_diff(doc, ax, cr, fit):
    _draw_diff(doc, ax, cr, fit, reference_model(cr, fit.name))


def _panel_unc(doc, ax, cr, fit):
    _draw_uncertainty(doc, ax, fit, cr.image_size)


#: Panel name -> function(doc, ax, calibration set, fit) drawing it.
_PANELS = {"vectors": _panel_vectors, "hist": _panel_hist, "per_view": _panel_per_view,
           "distortion": _panel_distortion, "az": _panel_angle(0), "el": _panel_angle(1), "diff": _panel_diff,
           "unc": _panel_unc, "imagecal": _panel_imagecal}


def _stem(name: str) -> str:
    from pathlib import Path

    return Path(name).stem


def _draw_uncertainty(doc, ax, fit: StoredFit, size) -> None:
    u = fit.uncertainty
    mm = F.draw_scalar_map(ax, u.grid_px, u.stdev_px, size, label="projection uncertainty (px)", cmap="magma",
                           vmax=float(np.nanpercentile(u.stdev_px, 95)))
    doc.fig.colorbar(mm, ax=ax, shrink=0.8)
    ax.set_title(f"projection uncertainty (px)\nmedian {fmt_px(u.median_px)}, max {fmt_px(u.max_px)}", fontsize=6.5)


def _draw_diff(doc, ax, cr: CalibrationSet, fit: StoredFit, ref: StoredFit) -> None:
    """The difference map with calibration.json's own numbers (same grid, rotation and cells)."""
    d = cr.cal.diff(fit.name, ref.name)
    a, b = (fit, ref) if d is None or d.a == fit.name else (ref, fit)
    obs = a.residuals.observed_px if a.residuals is not None else np.zeros((0, 2))
    g, diff, inside = F.model_difference(a.camera, b.camera, observed=obs if len(obs) else None)
    size = cr.image_size
    mm = F.draw_scalar_map(ax, g, diff, size, label=f"difference to {ref.name} (px)", cmap="inferno",
                           vmax=float(np.nanpercentile(diff, 95)))
    doc.fig.colorbar(mm, ax=ax, shrink=0.8)
    if len(obs):  # hatch the cells no observation reached: the difference there is extrapolation
        w, h = size
        centres = np.array([[(k % 10 + 0.5) * w / 10, (k // 10 + 0.5) * h / 10] for k in range(100)])
        from camchar.calib.diagnostics import observed_cells

        for k in np.flatnonzero(~observed_cells(centres, obs, size)):
            ax.add_patch(F.hatch_cell((k % 10) * w / 10 - 0.5, (k // 10) * h / 10 - 0.5, w / 10, h / 10))
    if d is not None:
        ax.set_title(f"vs {ref.name}: max {fmt_px(d.max_px)} px,\nobserved {fmt_px(d.max_observed_px)} px",
                     fontsize=6.5)
    else:
        ax.set_title(f"vs {ref.name}: max {np.nanmax(diff):.3f} px (not in model_diff)", fontsize=6.5)


def section_coefficients(doc, res: Results) -> None:
    """Appendix B: the coefficient tables too long for the body (spline and polynomial models)."""
    long = [(cr, f) for cr in res.calibrations for f in cr.models.values()
            if len(f.param_names) > BODY_TABLE_MAX_PARAMS]
    if not long:
        return
    doc.heading("Appendix B: model coefficients")
    for cr, fit in long:
        doc.heading(f"{cr.name} / {model_label(fit)}", 3)
        param_table(doc, fit, f"{cr.name} / {fit.name}")
