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

__all__ = ["section_geometry", "model_label", "accuracy_line", "strong_correlations", "reference_model"]


def model_label(fit: StoredFit) -> str:
    """``heikkila (pinhole-brown)``: the fit's name and, when different, its lens model."""
    kind = fit.lens_model
    return f"{fit.name} ({kind})" if kind and kind != fit.name else fit.name


def accuracy_line(fit: StoredFit) -> str:
    """RMS figures, field of view and fit time of one model, as stored."""
    line = [f"RMS {fmt_px(fit.rms_per_point_px)} px per point", f"{fmt_px(fit.rms_per_coordinate_px)} px per coordinate"]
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


def _param_table(doc, fit: StoredFit) -> None:
    fixed = set(fit.fixed)
    rows = [[n, fmt_num(v), "fixed" if (n in fixed and not np.isfinite(s)) else fmt_std(s)]
            for n, v, s in zip(fit.param_names, fit.params, fit.param_std)]
    if not rows:
        return
    header = ["parameter", "value", "std dev"]
    cap = f"{fit.name}: fitted parameters with standard deviations (calibration.json)."
    if len(rows) > 24:  # long (spline) parameter lists: side-by-side column groups, read down each group
        g = 4
        n = int(math.ceil(len(rows) / g))
        cols = [rows[k * n:(k + 1) * n] for k in range(g)]
        rows = [sum((c[i] if i < len(c) else ["", "", ""] for c in cols), []) for i in range(n)]
        header = header * g
        cap = cap[:-1] + f", {len(fit.param_names)} parameters in {g} column groups read top to bottom."
    doc.table(header, rows, caption=cap, size=7 if len(header) == 3 else 6.5)
    pairs = strong_correlations(fit)
    if pairs:
        doc.paragraph("Strongly correlated parameters (|r| >= 0.95): "
                      + "; ".join(f"{a}-{b} {r:+.3f}" for a, b, r in pairs[:12])
                      + ("; ..." if len(pairs) > 12 else "") + ".", color="darkred")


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
    doc.paragraph("One subsection per fitted model: parameters, residuals, per-view RMS, distortion, and "
                  "(for the polynomial angle models) the angle maps and their systematic error. All numbers "
                  "are those stored in calibration.json; maps are evaluated from the stored models.")
    for cr in res.calibrations:
        for fit in cr.models.values():
            try:
                _geometry_model(doc, cr, fit)
            except Exception as e:  # noqa: BLE001 - one broken model must not lose the report
                res.skipped.append(Skipped(f"{cr.name}/{fit.name} geometry", f"{type(e).__name__}: {e}", str(cr.path)))
                doc.paragraph(f"(the rest of {fit.name} could not be drawn: {type(e).__name__}: {e})", color="darkred")


def _geometry_model(doc, cr: CalibrationSet, fit: StoredFit) -> None:
    doc.heading(f"{cr.name} / {model_label(fit)}", 2)
    doc.paragraph(accuracy_line(fit))
    for w in fit.warnings:
        doc.paragraph(f"Warning: {w}", color="darkred")
    _param_table(doc, fit)
    _residual_figures(doc, cr, fit)
    _map_figures(doc, cr, fit)


def _outlier_views(fit: StoredFit) -> np.ndarray:
    """Per used view: does it hold at least one rejected outlier (``outliers[].view`` is a view name)?"""
    bad = {o.view for o in fit.outliers}
    return np.array([v in bad for v in fit.views], bool)


def _residual_figures(doc, cr: CalibrationSet, fit: StoredFit) -> None:
    r = fit.residuals
    if r is not None and len(r.observed_px):
        ax1, ax2 = doc.axes(2.7, ncols=2, caption="Left: residuals (observed minus predicted) at each feature, "
                            "magnified (colour = length in px). Right: histogram of the residual components.")
        s = F.draw_residual_vectors(ax1, r.observed_px, r.residual_px, cr.image_size)
        ax1.set_title(f"residual vectors (x{s:.0f})")
        F.draw_residual_hist(ax2, r.residual_px)
        ax2.set_title("residuals")
    pv = fit.per_view_rms_px
    if pv is not None and pv.size:
        flags = _outlier_views(fit) if len(fit.views) == pv.size else np.zeros(pv.size, bool)
        (ax,) = doc.axes(1.9, caption="Per-view RMS (px) after outlier rejection; red = view holding rejected "
                         "outliers; dashed = median.")
        F.draw_per_view_rms(ax, pv, flags, [str(i) for i in range(len(pv))])
        if flags.any():
            doc.paragraph("Views holding outliers: " + ", ".join(
                _stem(v) for v, f in zip(fit.views, flags) if f) + ".", size=7.5)
    if fit.outliers:
        def one(o):
            return (f"{_stem(o.view)} point {o.point if o.point is not None else '?'}"
                    + (f" ({o.residual_px:.2f} px)" if is_num(o.residual_px) else ""))
        why = next((o.reason for o in fit.outliers if o.reason), None)
        doc.paragraph(f"Outliers rejected: {len(fit.outliers)}: " + "; ".join(one(o) for o in fit.outliers[:12])
                      + ("; ..." if len(fit.outliers) > 12 else "") + "." + (f" First reason: {why}." if why else ""),
                      size=7)


def _stem(name: str) -> str:
    from pathlib import Path

    return Path(name).stem


def _map_figures(doc, cr: CalibrationSet, fit: StoredFit) -> None:
    model = fit.camera
    size = cr.image_size
    ref = reference_model(cr, fit.name)
    panels = ["distortion"] + (["az", "el"] if model.name == "poly" else []) + (["diff"] if ref else []) \
        + (["unc"] if fit.uncertainty is not None else [])
    nrows = int(math.ceil(len(panels) / 3))
    axs = doc.axes(2.45 * nrows, ncols=3, nrows=nrows, hspace_in=0.6, wspace_in=0.75,
                   caption=_map_caption(panels, ref.name if ref else None))
    for ax, p in zip(axs, panels):
        if p == "distortion":
            g, d = F.distortion_field(model)
            F.draw_vector_field(ax, g, d, size, label="distortion from pinhole (px)")
        elif p in ("az", "el"):
            g = model.pixel_grid(24)
            ang = np.degrees(model.angles(g))
            mm = F.draw_scalar_map(ax, g, ang[:, 0 if p == "az" else 1], size,
                                   label="azimuth (deg)" if p == "az" else "inclination (deg)", cmap="coolwarm")
            doc.fig.colorbar(mm, ax=ax, shrink=0.8)
        elif p == "diff":
            _draw_diff(doc, ax, cr, fit, ref)
        elif p == "unc":
            _draw_uncertainty(doc, ax, fit, size)
    for ax in axs[len(panels):]:
        ax.set_axis_off()
    if fit.uncertainty_error:
        doc.paragraph(f"Projection uncertainty: not available ({fit.uncertainty_error}).", size=7.5, color="0.35")
    elif fit.uncertainty is None:
        doc.paragraph("Projection uncertainty over the image: not stored for this model (the mrcal fits, "
                      "e.g. --models mrcal-splined, store it in extra.uncertainty).", size=7.5, color="0.35")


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
        ax.set_title(f"vs {ref.name}: max {fmt_px(d.max_px)} px,\nobserved {fmt_px(d.max_observed_px)} px", fontsize=6.5)
    else:
        ax.set_title(f"vs {ref.name}: max {np.nanmax(diff):.3f} px (not in model_diff)", fontsize=6.5)


def _map_caption(panels, ref_name):
    bits = ["distortion: displacement of the model's pixels from a pinhole with the same optical axis and "
            "focal length (arrows scaled to the grid; contours in px)"]
    if "az" in panels:
        bits.append("azimuth and inclination of each pixel's ray (the Mfitvid angle maps)")
    if "diff" in panels:
        bits.append(f"reprojection difference to {ref_name} after the best rotation fitted where there were "
                    "observations (mrcal's 'diff'; hatched: cells no view reached; colour scale capped at the 95th "
                    "percentile; the title prints calibration.json's model_diff maxima over the whole image and "
                    "over the observed cells); for a polynomial model this is its systematic error")
    if "unc" in panels:
        bits.append("mrcal's projection uncertainty (worst-direction standard deviation, rays at infinity) from "
                    "the fit's covariance, as stored in extra.uncertainty")
    return "Maps: " + "; ".join(bits) + "."
