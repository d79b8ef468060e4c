"""The sections of the characterisation report, one function each, in a registry.

Each section function takes the :class:`~camchar.reports.document.Document` and the loaded
:class:`~camchar.reports.results.Results`, writes its part, and returns nothing. Numbers are
printed from the result files as stored; formatting (digits) is the only thing done to them.
A section without data writes one line naming the command that would fill it.

Examples
--------
>>> fmt_px(0.21349)
'0.213'
>>> fmt_num(512.345678), fmt_std(0.0123456)
('512.346', '0.012')
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Callable

import numpy as np

from camchar.reports import colour as C
from camchar.reports import figures as F
from camchar.reports import visibility as V
from camchar.reports.results import FILL_COMMANDS, Results, Skipped

__all__ = ["SECTIONS", "fmt_px", "fmt_num", "fmt_std", "model_label"]


# --- formatting ------------------------------------------------------------------------
def _isnum(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


def fmt_px(v) -> str:
    """Pixel errors: three decimals."""
    if not _isnum(v) or not math.isfinite(float(v)):
        return "—" if v is None else str(v)
    return f"{float(v):.3f}"


def fmt_num(v) -> str:
    """General numbers: six significant digits."""
    if not _isnum(v):
        return "—" if v is None else str(v)
    v = float(v)
    if not math.isfinite(v):
        return str(v)
    return f"{v:.6g}"


def fmt_std(v) -> str:
    """Standard deviations: two significant digits."""
    if not _isnum(v):
        return "—" if v is None else str(v)
    return f"{float(v):.2g}"


def fmt_deg(v) -> str:
    return f"{float(v):.2f}" if _isnum(v) else "—"


def model_label(name: str, m: dict) -> str:
    kind = (m.get("model") or {}).get("model", "")
    return f"{name} ({kind})" if kind and kind != name else name


def _load_model(m: dict):
    from camchar.calib import model_from_dict

    return model_from_dict(m["model"])


def _first(d: dict, *keys, default=None):
    for k in keys:
        if isinstance(d, dict) and d.get(k) is not None:
            return d[k]
    return default


def _warnings_of(obj) -> list[str]:
    out = []
    for w in obj.get("warnings", []) or [] if isinstance(obj, dict) else []:
        out.append(w if isinstance(w, str) else str(_first(w, "message", "text", default=w)))
    return out


# --- summary -----------------------------------------------------------------------------
def recommended_name(cal: dict) -> str | None:
    """Name of the recommended model (``recommended`` is ``{"model", "reason"}`` or a name)."""
    rec = cal.get("recommended")
    if isinstance(rec, dict):
        rec = rec.get("model")
    return rec if isinstance(rec, str) else None


def recommendation_sentence(cal: dict) -> str | None:
    """One sentence: the recommended model and its accuracy, from ``calibration.json``."""
    rec = recommended_name(cal)
    m = (cal.get("models") or {}).get(rec) if rec else None
    if not m:
        return None
    parts = [f"The recommended model is {rec}"]
    acc = []
    if _isnum(m.get("rms_per_point_px")):
        acc.append(f"RMS reprojection error {fmt_px(m['rms_per_point_px'])} px per point")
    if _isnum(m.get("rms_per_coordinate_px")):
        acc.append(f"{fmt_px(m['rms_per_coordinate_px'])} px per coordinate")
    if _isnum(m.get("cv_rms_px")):
        acc.append(f"cross-validation RMS {fmt_px(m['cv_rms_px'])} px")
    if _isnum(m.get("rms_angle_rad")):
        acc.append(f"angular RMS {float(m['rms_angle_rad']) * 1e3:.4g} mrad")
    s = parts[0] + (": " + ", ".join(acc) if acc else "")
    data = cal.get("data") or {}
    if _isnum(data.get("n_views_used")):
        s += f", over {data['n_views_used']} views"
    s += "."
    why = cal["recommended"].get("reason") if isinstance(cal.get("recommended"), dict) else None
    return s + (f" Reason: {why}" if why else "")


def section_summary(doc, res: Results) -> None:
    doc.heading("1 Summary")
    rows = []
    for cr in res.calibrations:
        d = cr.data
        board = d.get("board") or {}
        w, h = d.get("image_size", ["?", "?"])
        data = d.get("data") or {}
        rows.append([
            cr.name, f"{w} x {h}",
            f"{board.get('pattern', '?')} {board.get('cols', '?')} x {board.get('rows', '?')}, "
            f"{fmt_num(board.get('spacing_m'))} m" if board else "—",
            str(data.get("n_views_total", "—")), str(data.get("n_views_used", "—")),
            str(len(data.get("rejected", []) or [])), str(recommended_name(d) or "—"),
        ])
    camera = None
    for cr in res.calibrations:
        camera = camera or _first(cr.data, "camera", default=None) or _first(cr.data.get("data") or {}, "camera")
    doc.paragraph(f"Camera: {camera or 'not named in the result files'}.  Results folder: {res.root}.")
    dates = sorted({str(x) for x in [*(cr.data.get("created") for cr in res.calibrations),
                                      (res.colour or {}).get("created"), (res.visibility or {}).get("created")] if x})
    if dates:
        doc.paragraph("Results created: " + ", ".join(dates) + ".")
    if rows:
        doc.table(["calibration set", "image (px)", "board", "views found", "used", "rejected", "recommended"],
                  rows, caption="Data used (from each calibration.json).")
        for cr in res.calibrations:
            s = recommendation_sentence(cr.data)
            if s:
                doc.paragraph(f"{cr.name}: {s}", weight="bold")
    else:
        doc.paragraph("No calibration results: run " + FILL_COMMANDS["calibration"] + ".", color="0.35")

    if res.colour:
        for cam, v in C.led_recommendations(res.colour).items():
            doc.paragraph(f"Colour, recommended LED detector: {v}.")
    if res.visibility:
        s = res.visibility.get("recommendation")
        if isinstance(s, dict):
            s = _first(s, "sentence", "text", "led")
        if s:
            doc.paragraph(f"LED visibility: {s}")

    warn = []
    for cr in res.calibrations:
        warn += [f"{cr.name}: {w}" for w in _warnings_of(cr.data)]
        rec = recommended_name(cr.data)
        if rec in cr.models:
            warn += [f"{cr.name}/{rec}: {w}" for w in _warnings_of(cr.models[rec])]
    if res.colour:
        warn += [f"colour: {w}" for w in _warnings_of(res.colour)] + [f"colour: {w}" for w in C.clipping_warnings(res.colour)]
    if res.visibility:
        warn += [f"visibility: {w}" for w in _warnings_of(res.visibility)]
    doc.heading("Warnings", 2)
    if warn:
        doc.bullets(warn, color="darkred")
    else:
        doc.paragraph("None recorded in the result files.")
    _skipped_list(doc, res)


def _skipped_list(doc, res: Results) -> None:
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


# --- data --------------------------------------------------------------------------------
def _resolve_image(name: str, cr) -> Path | None:
    p = Path(name)
    cands = [p] if p.is_absolute() else [cr.path.parent / p, cr.path.parent.parent / p, Path.cwd() / p]
    if cr.detections_path is not None and not p.is_absolute():
        cands.insert(0, cr.detections_path.parent / p)
    for c in cands:
        if c.is_file():
            return c
    return None


def _read_grey(path: Path) -> np.ndarray | None:
    try:
        import cv2

        im = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        return im
    except Exception:  # noqa: BLE001 - a missing thumbnail is not worth failing a report
        return None


def section_data(doc, res: Results) -> None:
    if not res.calibrations:
        return
    doc.heading("2 Data")
    for cr in res.calibrations:
        doc.heading(f"2.{res.calibrations.index(cr) + 1} {cr.name}", 2)
        size = tuple(cr.data["image_size"])
        data = cr.data.get("data") or {}
        doc.paragraph(f"Source: {data.get('source', '—')}. Views: {data.get('n_views_total', '—')} found, "
                      f"{data.get('n_views_used', '—')} used.")
        rej = data.get("rejected") or []
        if rej:
            doc.table(["rejected view", "reason"], [[str(r.get("image", "?")), str(r.get("reason", ""))] for r in rej],
                      align=["left", "left"], caption="Views not used by the calibration.")
        det = cr.detections
        if det is None:
            doc.paragraph(f"No detections.json beside {cr.path.name}: contact sheet and coverage map omitted "
                          "(camchar calibrate writes it).", color="0.35")
            continue
        views = det.views
        # contact sheet: up to 12 views spread over the set
        idx = np.unique(np.linspace(0, len(views) - 1, min(12, len(views))).round().astype(int)) if views else []
        rejected_names = {str(r.get("image")) for r in rej}
        ncols = 4
        nrows = int(math.ceil(len(idx) / ncols))
        if nrows:
            cell_h = doc.width_in / ncols * size[1] / size[0] + 0.2
            axs = doc.axes(cell_h * nrows + 0.1, ncols=ncols, nrows=nrows, wspace_in=0.08, hspace_in=0.2,
                           left_pad_in=0.0, bottom_pad_in=0.05, top_pad_in=0.15, right_pad_in=0.0,
                           caption=f"Contact sheet: {len(idx)} of {len(views)} views with the detected features "
                                   "(green; red = view not used).")
            for ax, k in zip(axs, idx):
                v = views[k]
                p = _resolve_image(v.image, cr)
                im = _read_grey(p) if p else None
                bad = (not v.usable) or v.image in rejected_names
                F.draw_view(ax, im, v.pixels, size, title=f"{Path(v.image).name} ({v.status}, {v.n_points})", bad=bad)
            for ax in axs[len(idx):]:
                ax.set_axis_off()
        allpx = np.concatenate([v.pixels for v in det.usable]) if det.usable else np.zeros((0, 2))
        has_poses = _poses(cr) is not None
        ax1, ax2 = doc.axes(3.0, ncols=2, caption="Left: every detected feature over the image; hatched cells "
                            "(16 x 12 grid) were reached by no view, so the model there is extrapolated. Right: "
                            + ("board distance and rotation angle of each view (poses stored by the fit)."
                               if has_poses else "board centre in the image and apparent board size per view "
                               "(poses are not stored in calibration.json)."))
        frac = F.draw_coverage(ax1, allpx, size)
        ax1.set_title(f"coverage: {frac * 100:.0f} % of cells reached")
        _draw_pose_distribution(ax2, cr, det, size)


def _poses(cr):
    rec = recommended_name(cr.data)
    m = cr.models.get(rec) or next(iter(cr.models.values()), {})
    return _first(m, "poses") or _first(m.get("extra") or {}, "poses")


def rec_name(cr) -> str:
    return recommended_name(cr.data) or next(iter(cr.models), "?")


def _draw_pose_distribution(ax, cr, det, size):
    poses = _poses(cr)
    if poses:
        P = np.array(poses, dtype=float).reshape(-1, 6)  # [rx, ry, rz, tx, ty, tz] board -> camera
        import cv2

        tilt = np.array([np.degrees(np.arccos(np.clip(abs(cv2.Rodrigues(r)[0][2, 2]), 0, 1))) for r in P[:, :3]])
        ax.scatter(np.linalg.norm(P[:, 3:], axis=1), tilt, c=np.arange(len(P)), s=12, cmap="viridis")
        ax.set_xlabel("board distance (m)")
        ax.set_ylabel("board tilt from fronto-parallel (deg)")
        ax.set_title(f"board poses of the {rec_name(cr)} fit")
        return
    c = np.array([v.pixels.mean(axis=0) for v in det.usable]) if det.usable else np.zeros((0, 2))
    s = np.array([np.sqrt(np.prod(np.ptp(v.pixels, axis=0))) for v in det.usable]) if det.usable else np.zeros(0)
    ax.scatter(c[:, 0], c[:, 1], s=np.clip(s / max(size) * 200, 4, 200), alpha=0.5, c="tab:green")
    F._frame(ax, size)
    ax.set_title("board centre and size per view (poses not stored)")


# --- geometry ----------------------------------------------------------------------------
def _per_view(m: dict):
    pv = m.get("per_view_rms_px")
    if isinstance(pv, dict):
        labels = list(pv.keys())
        vals = [pv[k] for k in labels]
    elif isinstance(pv, list):
        if pv and isinstance(pv[0], dict):
            labels = [str(_first(x, "image", "view", default=i)) for i, x in enumerate(pv)]
            vals = [_first(x, "rms_px", "rms", default=np.nan) for x in pv]
        else:
            names = m.get("views") if isinstance(m.get("views"), list) and len(m["views"]) == len(pv) else None
            labels, vals = (names or [str(i) for i in range(len(pv))]), pv
    else:
        return None, None
    vals = [np.nan if v is None else v for v in vals]
    return [Path(str(lab)).stem for lab in labels], np.array(vals, dtype=float)


def _outlier_views(m: dict, labels) -> np.ndarray:
    """Views holding at least one rejected outlier (point or whole view)."""
    flags = np.zeros(len(labels), bool)
    for o in m.get("outliers", []) or []:
        v = o if not isinstance(o, dict) else _first(o, "view", "image")
        if v is None:
            continue
        for i, lab in enumerate(labels):
            if str(v) == lab or str(v) == str(i) or Path(str(v)).stem == lab:
                flags[i] = True
    return flags


def _param_table(doc, name, m):
    names = m.get("param_names") or list(((m.get("model") or {}).get("params") or {}).keys())
    vals = m.get("params")
    if isinstance(vals, dict):
        vals = [vals.get(n) for n in names]
    if vals is None:
        vals = [((m.get("model") or {}).get("params") or {}).get(n) for n in names]
    std = m.get("param_std") or [None] * len(names)
    if isinstance(std, dict):
        std = [std.get(n) for n in names]
    fixed = set(m.get("fixed") or [])
    rows = [[n, fmt_num(v), "fixed" if (n in fixed and s is None) else fmt_std(s)] for n, v, s in zip(names, vals, std)]
    if rows:
        header = ["parameter", "value", "std dev"]
        cap = f"{name}: fitted parameters with standard deviations (calibration.json)."
        if len(rows) > 24:  # long (spline) parameter lists: side-by-side column groups, read down each group
            g = 4
            n = int(math.ceil(len(rows) / g))
            cols = [rows[k * n:(k + 1) * n] for k in range(g)]
            rows = [sum((c[i] if i < len(c) else ["", "", ""] for c in cols), []) for i in range(n)]
            header = header * g
            cap = cap[:-1] + f", {len(names)} parameters in {g} column groups read top to bottom."
        doc.table(header, rows, caption=cap, size=7 if len(header) == 3 else 6.5)
    corr = m.get("correlation")
    if corr is not None and len(names) > 1:
        C = np.array([[np.nan if x is None else x for x in row] if isinstance(row, list) else [np.nan] * len(names)
                      for row in corr], dtype=float)
        if C.shape == (len(names), len(names)):
            pairs = [(names[i], names[j], C[i, j]) for i in range(len(names)) for j in range(i + 1, len(names))
                     if np.isfinite(C[i, j]) and abs(C[i, j]) >= 0.95]
            if pairs:
                doc.paragraph("Strongly correlated parameters (|r| >= 0.95): "
                              + "; ".join(f"{a}-{b} {r:+.3f}" for a, b, r in pairs[:12])
                              + ("; ..." if len(pairs) > 12 else "") + ".", color="darkred")


def _reference_model(cr, exclude: str):
    """The recommended model (or the best non-polynomial one) to compare others against."""
    rec = recommended_name(cr.data)
    order = [rec] + sorted(cr.models, key=lambda n: cr.models[n].get("rms_per_point_px") or 1e9)
    for n in order:
        if n and n != exclude and n in cr.models and (cr.models[n].get("model") or {}).get("model") != "poly":
            try:
                return n, _load_model(cr.models[n])
            except Exception:  # noqa: BLE001
                continue
    return None, None


def section_geometry(doc, res: Results) -> None:
    if not res.calibrations:
        return
    doc.heading("3 Geometry")
    doc.paragraph("One subsection per fitted model: parameters, residuals, per-view RMS, distortion, and "
                  "(for the polynomial angle models) the angle maps and their systematic error. All numbers "
                  "are those stored in calibration.json; maps are evaluated from the stored models.")
    for cr in res.calibrations:
        size = tuple(cr.data["image_size"])
        for name, m in cr.models.items():
            try:
                _geometry_model(doc, cr, name, m, size)
            except Exception as e:  # noqa: BLE001 - one broken model must not lose the report
                res.skipped.append(Skipped(f"{cr.name}/{name} geometry", f"{type(e).__name__}: {e}", str(cr.path)))
                doc.paragraph(f"(the rest of {name} could not be drawn: {type(e).__name__}: {e})", color="darkred")


def _geometry_model(doc, cr, name, m, size):
    doc.heading(f"{cr.name} / {model_label(name, m)}", 2)
    line = [f"RMS {fmt_px(m.get('rms_per_point_px'))} px per point",
            f"{fmt_px(m.get('rms_per_coordinate_px'))} px per coordinate"]
    if _isnum(m.get("cv_rms_px")):
        line.append(f"cross-validation {fmt_px(m['cv_rms_px'])} px")
    if _isnum(m.get("rms_angle_rad")):
        line.append(f"angular RMS {float(m['rms_angle_rad']) * 1e3:.4g} mrad")
    fov = m.get("fov_deg") or {}
    if fov:
        line.append("field of view {} x {} deg (diagonal {})".format(
            fmt_deg(fov.get("horizontal")), fmt_deg(fov.get("vertical")), fmt_deg(fov.get("diagonal"))))
    if _isnum(m.get("fit_time_s")):
        line.append(f"fit {float(m['fit_time_s']):.3g} s")
    doc.paragraph("; ".join(line) + ".")
    for w in _warnings_of(m):
        doc.paragraph(f"Warning: {w}", color="darkred")
    _param_table(doc, name, m)

    r = m.get("residuals") or {}
    obs = np.array(r.get("observed_px") or [], dtype=float).reshape(-1, 2)
    rp = np.array(r.get("residual_px") or [], dtype=float).reshape(-1, 2)
    labels, pv = _per_view(m)
    if obs.size and rp.size == obs.size:
        ax1, ax2 = doc.axes(2.7, ncols=2, caption="Left: residuals (observed minus predicted) at each feature, "
                            "magnified (colour = length in px). Right: histogram of the residual components.")
        s = F.draw_residual_vectors(ax1, obs, rp, size)
        ax1.set_title(f"residual vectors (x{s:.0f})")
        F.draw_residual_hist(ax2, rp)
        ax2.set_title("residuals")
    if pv is not None and pv.size:
        flags = _outlier_views(m, labels)
        (ax,) = doc.axes(1.9, caption="Per-view RMS (px) after outlier rejection; red = view holding rejected "
                         "outliers; dashed = median.")
        F.draw_per_view_rms(ax, pv, flags, [str(i) for i in range(len(pv))])
        if flags.any():
            doc.paragraph("Views holding outliers: " + ", ".join(lab for lab, f in zip(labels, flags) if f) + ".",
                          size=7.5)
    outl = m.get("outliers") or []
    if outl:
        def one(o):
            if not isinstance(o, dict):
                return str(o)
            r = o.get("residual_px")
            return (f"{Path(str(o.get('view', '?'))).stem} point {o.get('point', '?')}"
                    + (f" ({float(r):.2f} px)" if _isnum(r) else ""))
        why = next((o.get("reason") for o in outl if isinstance(o, dict) and o.get("reason")), None)
        doc.paragraph(f"Outliers rejected: {len(outl)}: " + "; ".join(one(o) for o in outl[:12])
                      + ("; ..." if len(outl) > 12 else "") + "." + (f" First reason: {why}." if why else ""),
                      size=7)

    model = _load_model(m)
    kind = model.name
    ref_name, ref = _reference_model(cr, name)
    panels = ["distortion"]
    if kind == "poly":
        panels += ["az", "el"]
    if ref is not None:
        panels.append("diff")
    unc = (m.get("extra") or {}).get("uncertainty")
    unc_ok = isinstance(unc, dict) and unc.get("grid_px") and unc.get("stdev_px")
    if unc_ok:
        panels.append("unc")
    nrows = int(math.ceil(len(panels) / 3))
    axs = doc.axes(2.45 * nrows, ncols=3, nrows=nrows, hspace_in=0.6, wspace_in=0.75,
                   caption=_map_caption(panels, ref_name))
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
            _draw_diff(doc, ax, cr, name, model, ref_name, ref, size)
        elif p == "unc":
            gg = np.array(unc["grid_px"], dtype=float)
            sd = np.array([np.nan if x is None else x for x in unc["stdev_px"]], dtype=float)
            mm = F.draw_scalar_map(ax, gg, sd, size, label="projection uncertainty (px)", cmap="magma",
                                   vmax=float(np.nanpercentile(sd, 95)))
            doc.fig.colorbar(mm, ax=ax, shrink=0.8)
            ax.set_title(f"projection uncertainty (px)\nmedian {fmt_px(unc.get('median_px'))}, "
                         f"max {fmt_px(unc.get('max_px'))}", fontsize=6.5)
    for ax in axs[len(panels):]:
        ax.set_axis_off()
    if isinstance(unc, dict) and unc.get("error"):
        doc.paragraph(f"Projection uncertainty: not available ({unc['error']}).", size=7.5, color="0.35")
    elif not unc_ok:
        doc.paragraph("Projection uncertainty over the image: not stored for this model (the mrcal fits, "
                      "e.g. --models mrcal-splined, store it in extra.uncertainty).", size=7.5, color="0.35")


def _diff_entry(cr, a: str, b: str) -> dict | None:
    for d in cr.data.get("model_diff") or []:
        if {d.get("a"), d.get("b")} == {a, b}:
            return d
    return None


def _draw_diff(doc, ax, cr, name, model, ref_name, ref, size):
    """The difference map with calibration.json's own numbers (same grid, rotation and cells)."""
    d = _diff_entry(cr, name, ref_name)
    a_name, ma, mb = (name, model, ref) if d is None or d.get("a") == name else (ref_name, ref, model)
    obs = np.array((cr.models[a_name].get("residuals") or {}).get("observed_px") or [], float).reshape(-1, 2)
    g, diff, inside = F.model_difference(ma, mb, observed=obs if len(obs) else None)
    mm = F.draw_scalar_map(ax, g, diff, size, label=f"difference to {ref_name} (px)", cmap="inferno",
                           vmax=float(np.nanpercentile(diff, 95)))
    doc.fig.colorbar(mm, ax=ax, shrink=0.8)
    if len(obs):  # hatch the cells no observation reached: the difference there is extrapolation
        w, h = size
        for k in range(100):
            cx, cy = (k % 10) * w / 10, (k // 10) * h / 10
            if not F.observed_cells(np.array([[cx + w / 20, cy + h / 20]]), obs, size)[0]:
                ax.add_patch(F._rect(cx - 0.5, cy - 0.5, w / 10, h / 10))
    if d is not None:
        ax.set_title(f"vs {ref_name}: max {fmt_px(d.get('max_px'))} px,\nobserved {fmt_px(d.get('max_observed_px'))} px",
                     fontsize=6.5)
    else:
        ax.set_title(f"vs {ref_name}: max {np.nanmax(diff):.3f} px (not in model_diff)", fontsize=6.5)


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


# --- comparison + appendix -----------------------------------------------------------------
_COMPARISON_COLUMNS = [
    ("model", "model"), ("rms_per_point_px", "RMS/point px"), ("rms_per_coordinate_px", "RMS/coord px"),
    ("cv_rms_px", "CV RMS px"), ("fov_h_deg", "FOV h deg"), ("fov_v_deg", "FOV v deg"), ("fov_d_deg", "FOV d deg"),
    ("fx_px", "fx px"), ("fy_px", "fy px"), ("cx_px", "cx px"), ("cy_px", "cy px"),
    ("max_diff_px", "max diff px"),
]


_COMPARISON_NAMES = {
    "model": "model", "n_params": "params", "rms_per_point_px": "RMS/point px",
    "rms_per_coordinate_px": "RMS/coord px", "cv_rms_px": "CV RMS px", "fx": "fx px", "fy": "fy px",
    "cx": "cx px", "cy": "cy px", "fov_deg.horizontal": "FOV h deg", "fov_deg.vertical": "FOV v deg",
    "fov_deg.diagonal": "FOV d deg", "max_diff_px": "max diff px (vs)",
}


def _flatten_row(row: dict) -> dict:
    out = {}
    for k, v in row.items():
        if k == "max_diff_px" and isinstance(v, dict):
            good = {o: x for o, x in v.items() if _isnum(x) and math.isfinite(float(x))}
            out[k] = (f"{fmt_px(max(good.values()))} ({max(good, key=good.get)})" if good else "—")
        elif isinstance(v, dict):
            for kk, vv in v.items():
                out[f"{k}.{kk}"] = vv
        else:
            out[k] = v
    return out


def _fmt_cell(k: str, v) -> str:
    if not _isnum(v):
        return "—" if v is None else str(v)
    if k.endswith("_px"):
        return fmt_px(v)
    if "deg" in k:
        return fmt_deg(v)
    if k in ("fx", "fy", "cx", "cy"):
        return f"{float(v):.2f}"
    return fmt_num(v)


def comparison_rows(cal: dict) -> tuple[list[str], list[list[str]]]:
    """Header and formatted rows of the model comparison, from ``calibration.json``.

    Uses the file's ``comparison`` rows when present (every column they hold; ``fov_deg`` split
    into three columns; ``max_diff_px`` shown as the largest difference to any other model),
    else the per-model entries.

    Examples
    --------
    >>> h, r = comparison_rows({"comparison": [{"model": "poly1", "rms_per_point_px": 1.23456,
    ...                          "fov_deg": {"horizontal": 92.0}, "max_diff_px": {"heikkila": 7.5}}]})
    >>> h, r
    (['model', 'RMS/point px', 'FOV h deg', 'max diff px (vs)'], [['poly1', '1.235', '92.00', '7.500 (heikkila)']])
    """
    comp = cal.get("comparison")
    if isinstance(comp, list) and comp and isinstance(comp[0], dict):
        flat = [_flatten_row(r) for r in comp]
        keys: list[str] = []
        for row in flat:
            keys += [k for k in row if k not in keys]
        return [_COMPARISON_NAMES.get(k, k) for k in keys], [[_fmt_cell(k, row.get(k)) for k in keys] for row in flat]
    header = ["model", "RMS/point px", "RMS/coord px", "CV RMS px", "FOV h deg", "FOV v deg", "FOV d deg"]
    rows = []
    for name, m in (cal.get("models") or {}).items():
        fov = m.get("fov_deg") or {}
        rows.append([name, fmt_px(m.get("rms_per_point_px")), fmt_px(m.get("rms_per_coordinate_px")),
                     fmt_px(m.get("cv_rms_px")), fmt_deg(fov.get("horizontal")), fmt_deg(fov.get("vertical")),
                     fmt_deg(fov.get("diagonal"))])
    return header, rows


def section_comparison(doc, res: Results) -> None:
    if not res.calibrations:
        return
    doc.heading("4 Model comparison")
    for cr in res.calibrations:
        header, rows = comparison_rows(cr.data)
        doc.table(header, rows, caption=f"{cr.name}: models compared (from calibration.json 'comparison'). "
                  "RMS per point is OpenCV's figure, RMS per coordinate mrcal's.", size=7)
        diffs = cr.data.get("model_diff") or []
        if diffs:
            doc.table(["model A", "model B", "max diff px", "RMS diff px", "rotation deg"],
                      [[str(d.get("a")), str(d.get("b")), fmt_px(d.get("max_px")), fmt_px(d.get("rms_px")),
                        fmt_deg(d.get("rotation_deg"))] for d in diffs],
                      caption=f"{cr.name}: projection differences between models over the whole image, after the "
                              "best-fitting rotation (mrcal's 'diff'), from calibration.json 'model_diff'.")
        s = recommendation_sentence(cr.data)
        if s:
            doc.paragraph(s)
    doc.paragraph("The Mfitvid image-calibration files are printed verbatim in the appendix.")


def section_appendix(doc, res: Results) -> None:
    files = []
    for cr in res.calibrations:
        for name, m in cr.models.items():
            f = (m.get("files") or {}).get("imagecal")
            if f:
                files.append((cr, name, cr.path.parent / f))
    if not files:
        return
    doc.heading("Appendix A: Mfitvid image-calibration files")
    for cr, name, p in files:
        doc.heading(f"{cr.name} / {name}: {p.name}", 3)
        try:
            text = p.read_text(encoding="utf-8")
        except OSError as e:
            res.skipped.append(Skipped(f"{cr.name}/{name} imagecal", f"cannot read: {e.strerror}", str(p)))
            doc.paragraph(f"(file not readable: {e.strerror})", color="darkred")
            continue
        doc.verbatim(text.rstrip("\n"))


#: Report sections in order: name -> function(doc, results).
SECTIONS: dict[str, Callable[[Any, Results], None]] = {
    "summary": section_summary,
    "data": section_data,
    "geometry": section_geometry,
    "comparison": section_comparison,
    "colour": C.section_colour,
    "visibility": V.section_visibility,
    "appendix": section_appendix,
}
