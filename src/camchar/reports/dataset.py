"""Report section 2, the data: rejected views, a contact sheet of the views with their detected
features, the coverage of the image and the board poses (from ``calibration.json`` and the
``detections.json`` beside it).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from camchar.calib.diagnostics import board_tilts_deg
from camchar.reports import figures as F
from camchar.reports.format import DASH
from camchar.reports.results import CalibrationSet, Results

__all__ = ["section_data", "resolve_image"]


def resolve_image(name: str, cr: CalibrationSet) -> Path | None:
    """The image file a detection names, looked up beside the result files and the working folder."""
    p = Path(name)
    cands = [p] if p.is_absolute() else [cr.path.parent / p, cr.path.parent.parent / p, Path.cwd() / p]
    if cr.detections_path is not None and not p.is_absolute():
        cands.insert(0, cr.detections_path.parent / p)
    return next((c for c in cands if c.is_file()), None)


def _read_grey(path: Path) -> np.ndarray | None:
    import cv2

    return cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)  # None when unreadable: the sheet says so


def _contact_sheet(doc, cr: CalibrationSet, det) -> None:
    """Up to 12 views spread over the set, with their features (red: not used)."""
    size = cr.image_size
    views = det.views
    idx = np.unique(np.linspace(0, len(views) - 1, min(12, len(views))).round().astype(int)) if views else []
    rejected = {str(r.get("image")) for r in cr.cal.data.rejected}
    ncols = 4
    nrows = int(math.ceil(len(idx) / ncols))
    if not nrows:
        return
    cell_h = doc.width_in / ncols * size[1] / size[0] + 0.2
    axs = doc.axes(cell_h * nrows + 0.1, ncols=ncols, nrows=nrows, wspace_in=0.08, hspace_in=0.2,
                   left_pad_in=0.0, bottom_pad_in=0.05, top_pad_in=0.15, right_pad_in=0.0,
                   caption=f"Contact sheet: {len(idx)} of {len(views)} views with the detected features "
                           "(green; red = view not used).")
    for ax, k in zip(axs, idx):
        v = views[k]
        p = resolve_image(v.image, cr)
        bad = (not v.usable) or v.image in rejected
        F.draw_view(ax, _read_grey(p) if p else None, v.pixels, size,
                    title=f"{Path(v.image).name} ({v.status}, {v.n_points})", bad=bad)
    for ax in axs[len(idx):]:
        ax.set_axis_off()


def section_data(doc, res: Results) -> None:
    if not res.calibrations:
        return
    doc.heading("2 Data")
    for i, cr in enumerate(res.calibrations):
        doc.heading(f"2.{i + 1} {cr.name}", 2)
        d = cr.cal.data
        doc.paragraph(f"Source: {d.source or DASH}. Views: {d.n_views_total or DASH} found, "
                      f"{d.n_views_used or DASH} used.")
        if d.rejected:
            doc.table(["rejected view", "reason"], [[str(r.get("image", "?")), str(r.get("reason", ""))]
                                                    for r in d.rejected],
                      align=["left", "left"], caption="Views not used by the calibration.")
        det = cr.detections
        if det is None:
            doc.paragraph(f"No detections.json beside {cr.path.name}: contact sheet and coverage map omitted "
                          "(camchar calibrate writes it).", color="0.35")
            continue
        _contact_sheet(doc, cr, det)
        allpx = np.concatenate([v.pixels for v in det.usable]) if det.usable else np.zeros((0, 2))
        fit = _pose_fit(cr)
        ax1, ax2 = doc.axes(3.0, ncols=2, caption="Left: every detected feature over the image; hatched cells "
                            "(16 x 12 grid) were reached by no view, so the model there is extrapolated. Right: "
                            + ("board distance and tilt of each view (poses stored by the fit)." if fit else
                               "board centre in the image and apparent board size per view "
                               "(poses are not stored in calibration.json)."))
        frac = F.draw_coverage(ax1, allpx, cr.image_size)
        ax1.set_title(f"coverage: {frac * 100:.0f} % of cells reached")
        _draw_poses(ax2, fit, det, cr.image_size)


def _pose_fit(cr: CalibrationSet):
    """The recommended fit (else the first) when it stores board poses."""
    fit = cr.cal.recommended_fit or next(iter(cr.models.values()), None)
    return fit if fit is not None and fit.rt_cam_board is not None and len(fit.rt_cam_board) else None


def _draw_poses(ax, fit, det, size) -> None:
    if fit is not None:
        P = fit.rt_cam_board  # [rx, ry, rz, tx, ty, tz] board -> camera
        ax.scatter(np.linalg.norm(P[:, 3:], axis=1), board_tilts_deg(P), c=np.arange(len(P)), s=12, cmap="viridis")
        ax.set_xlabel("board distance (m)")
        ax.set_ylabel("board tilt from fronto-parallel (deg)")
        ax.set_title(f"board poses of the {fit.name} fit")
        return
    c = np.array([v.pixels.mean(axis=0) for v in det.usable]).reshape(-1, 2)
    s = np.array([np.sqrt(np.prod(np.ptp(v.pixels, axis=0))) for v in det.usable])
    ax.scatter(c[:, 0], c[:, 1], s=np.clip(s / max(size) * 200, 4, 200), alpha=0.5, c="tab:green")
    F.frame_image(ax, size)
    ax.set_title("board centre and size per view (poses not stored)")
