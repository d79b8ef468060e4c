"""Figures for the characterisation report: small functions that draw arrays onto given axes.

Each function takes a matplotlib ``Axes`` and plain arrays, so it can be used outside the
report (in a notebook) as well. What is derived from a camera model (distortion field, angle
maps, model differences) is evaluated from the stored model, never refitted.

References
----------
.. [1] Kogan, D. mrcal, "Differencing": comparing two models by the reprojection difference
   after the best-fitting rotation between their frames. https://mrcal.secretsauce.net/differencing.html

Examples
--------
>>> import numpy as np
>>> cells = coverage_grid(np.array([[1.0, 1.0], [90.0, 70.0]]), (100, 80), (4, 4))
>>> cells.shape, int(cells.sum())
((4, 4), 2)
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "coverage_grid", "draw_coverage", "draw_view", "draw_residual_vectors", "draw_residual_hist",
    "draw_per_view_rms", "distortion_field", "draw_vector_field", "model_difference",
    "draw_scalar_map", "frame_image", "hatch_cell", "draw_distortion_grid",
]


def coverage_grid(pixels: np.ndarray, image_size: tuple[int, int], cells: tuple[int, int] = (16, 12)) -> np.ndarray:
    """Count features per cell of a regular grid over the image.

    Parameters
    ----------
    pixels : (N, 2) ndarray
        ``(col, row)`` feature positions.
    image_size : (int, int)
        ``(width, height)``.
    cells : (int, int)
        Grid ``(n_cols, n_rows)``.

    Returns
    -------
    counts : (n_rows, n_cols) ndarray of int
    """
    w, h = image_size
    nc, nr = cells
    px = np.asarray(pixels, dtype=float).reshape(-1, 2)
    ok = np.all(np.isfinite(px), axis=1)
    counts, _, _ = np.histogram2d(px[ok, 1], px[ok, 0], bins=[nr, nc], range=[[-0.5, h - 0.5], [-0.5, w - 0.5]])
    return counts.astype(int)


def frame_image(ax, image_size) -> None:
    """Axes limits, aspect and labels of an image frame (rows down)."""
    w, h = image_size
    ax.set_xlim(-0.5, w - 0.5)
    ax.set_ylim(h - 0.5, -0.5)
    ax.set_aspect("equal")
    ax.set_xlabel("column (px)")
    ax.set_ylabel("row (px)")


def draw_coverage(ax, pixels: np.ndarray, image_size, cells=(16, 12)) -> float:
    """All features over the image frame; cells no feature reached are hatched red.

    Returns the fraction of grid cells reached.
    """
    w, h = image_size
    counts = coverage_grid(pixels, image_size, cells)
    nc, nr = cells
    cw, ch = w / nc, h / nr
    for i in range(nr):
        for j in range(nc):
            if counts[i, j] == 0:
                ax.add_patch(hatch_cell(j * cw - 0.5, i * ch - 0.5, cw, ch))
    px = np.asarray(pixels).reshape(-1, 2)
    ax.scatter(px[:, 0], px[:, 1], s=0.6, c="tab:blue", linewidths=0, rasterized=len(px) > 4000)
    frame_image(ax, image_size)
    return float((counts > 0).mean())


def hatch_cell(x, y, w, h):
    """A hatched red rectangle marking an image cell no observation reached."""
    from matplotlib.patches import Rectangle

    return Rectangle((x, y), w, h, facecolor=(1, 0.3, 0.3, 0.15), edgecolor=(0.8, 0, 0, 0.3), lw=0.2, hatch="///")


def draw_view(ax, image: np.ndarray | None, pixels: np.ndarray, image_size, title: str = "", bad: bool = False) -> None:
    """One view of the contact sheet: the image (grey) with its detected features."""
    w, h = image_size
    if image is not None:
        step = max(1, int(np.ceil(image.shape[1] / 240)))  # keep the PDF small: ~240 px wide thumbnails
        thumb = image[::step, ::step]
        ax.imshow(thumb, cmap="gray", extent=(-0.5, w - 0.5, h - 0.5, -0.5), interpolation="bilinear",
                  vmin=0, vmax=255 if thumb.dtype == np.uint8 else None)
    else:
        ax.set_facecolor("0.92")
        ax.text(w / 2, h / 2, "image not found", ha="center", va="center", fontsize=6, color="0.4")
    px = np.asarray(pixels).reshape(-1, 2)
    if len(px):
        ax.plot(px[:, 0], px[:, 1], "+", ms=2.5, mew=0.5, color="tab:red" if bad else "lime")
    ax.set_xlim(-0.5, w - 0.5)
    ax.set_ylim(h - 0.5, -0.5)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title(title, fontsize=6, color="tab:red" if bad else "black", pad=2)


def draw_residual_vectors(ax, observed_px: np.ndarray, residual_px: np.ndarray, image_size,
                          scale_px: float | None = None) -> float:
    """Residual arrows at the observed features, magnified; returns the magnification used."""
    obs = np.asarray(observed_px, dtype=float).reshape(-1, 2)
    res = np.asarray(residual_px, dtype=float).reshape(-1, 2)
    mag = np.hypot(res[:, 0], res[:, 1])
    w, h = image_size
    if scale_px is None:
        ref = np.percentile(mag, 95) if mag.size else 1.0
        scale_px = (0.04 * max(w, h)) / max(ref, 1e-9)  # the 95th-percentile arrow is 4 % of the image
    # angles="xy" on an inverted row axis: data-coordinate vectors point the right way as they are
    ax.quiver(obs[:, 0], obs[:, 1], res[:, 0] * scale_px, res[:, 1] * scale_px, mag, angles="xy",
              scale_units="xy", scale=1, width=0.002, cmap="viridis")
    frame_image(ax, image_size)
    return float(scale_px)


def draw_residual_hist(ax, residual_px: np.ndarray) -> None:
    """Histogram of the x and y residual components."""
    res = np.asarray(residual_px, dtype=float).reshape(-1, 2)
    lim = np.nanpercentile(np.abs(res), 99.5) if res.size else 1.0
    bins = np.linspace(-lim, lim, 41)
    ax.hist(res[:, 0], bins=bins, histtype="step", label="x (column)", color="tab:blue")
    ax.hist(res[:, 1], bins=bins, histtype="step", label="y (row)", color="tab:orange")
    ax.set_xlabel("residual (px)")
    ax.set_ylabel("count")
    ax.legend(frameon=False)


def draw_per_view_rms(ax, rms_px: np.ndarray, flagged: np.ndarray | None = None, labels=None) -> None:
    """Bar chart of per-view RMS; flagged views (outliers) in red."""
    rms = np.asarray(rms_px, dtype=float)
    flagged = np.zeros(rms.size, bool) if flagged is None else np.asarray(flagged, bool)
    colours = np.where(flagged, "tab:red", "tab:blue")
    ax.bar(np.arange(rms.size), rms, color=colours, width=0.8)
    med = np.nanmedian(rms) if rms.size else 0
    ax.axhline(med, color="0.3", lw=0.6, ls="--")
    ax.set_xlabel("view")
    ax.set_ylabel("RMS (px)")
    if labels is not None and rms.size <= 40 and max((len(str(x)) for x in labels), default=0) <= 4:
        ax.set_xticks(np.arange(rms.size), labels, fontsize=5)
    ax.set_xlim(-0.7, rms.size - 0.3)


def distortion_field(model, step: int = 32):
    """Displacement of ``model``'s pixels from the pinhole with the same axis and focal length.

    Returns
    -------
    grid : (M, 2) ndarray
        Pixel positions (model's image).
    displacement : (M, 2) ndarray
        ``grid - pinhole(ray(grid))`` in pixels; NaN beyond the pinhole's domain (rays at or
        past 90 degrees).
    """
    grid = model.pixel_grid(step)
    rays = model.unproject(grid)
    from camchar.reports.lens import axis_pinhole

    f, c = axis_pinhole(model)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(rays[:, 2] > 1e-6, rays[:, 2], np.nan)
        pin = np.column_stack([f[0] * rays[:, 0] / z + c[0], f[1] * rays[:, 1] / z + c[1]])
    return grid, grid - pin


def draw_vector_field(ax, grid, disp, image_size, label="displacement (px)") -> None:
    """Arrows of a displacement field, scaled so the largest spans one grid step, plus contours."""
    ok = np.all(np.isfinite(disp), axis=1)
    mag = np.hypot(disp[:, 0], disp[:, 1])
    g = grid[ok]
    d = disp[ok]
    if g.shape[0] > 1:
        step = np.min(np.diff(np.unique(g[:, 0]))) if np.unique(g[:, 0]).size > 1 else 1
        # wide lenses: the corners move tens of times more than the middle; scale so that the
        # 90th-percentile arrow spans one grid step and shorten the longest to 1.5 steps
        ref = max(float(np.nanpercentile(mag[ok], 90)), 1e-9)
        s = step / ref
        d = d * s
        L = np.hypot(d[:, 0], d[:, 1])
        d = d * np.minimum(1.0, 1.5 * step / np.maximum(L, 1e-12))[:, None]
        ax.quiver(g[:, 0], g[:, 1], d[:, 0], d[:, 1], angles="xy", scale_units="xy",
                  scale=1, width=0.003, color="tab:red")
        cols = np.unique(grid[:, 0])
        rows = np.unique(grid[:, 1])
        if cols.size * rows.size == grid.shape[0]:
            M = mag.reshape(rows.size, cols.size)
            cs = ax.contour(cols, rows, M, levels=6, colors="0.4", linewidths=0.4)
            ax.clabel(cs, fontsize=5, fmt="%.0f")
    frame_image(ax, image_size)
    ax.set_title(label)


def draw_scalar_map(ax, grid, values, image_size, label: str, cmap="viridis", levels=None, vmax=None):
    """Filled contours of a scalar over the image grid; returns the mappable (for a colour bar).

    ``vmax`` caps the colour scale (values above it share the top colour), so that a few large
    values at the corners do not flatten the rest of the map.
    """
    cols = np.unique(grid[:, 0])
    rows = np.unique(grid[:, 1])
    V = np.asarray(values, dtype=float).reshape(rows.size, cols.size)
    if vmax is not None and np.isfinite(vmax) and vmax > np.nanmin(V):
        levels = np.linspace(np.nanmin(V), vmax, 12)
        m = ax.contourf(cols, rows, V, levels=levels, cmap=cmap, extend="max")
    else:
        m = ax.contourf(cols, rows, V, levels=levels or 12, cmap=cmap)
    ax.contour(cols, rows, V, levels=m.levels, colors="k", linewidths=0.2)
    frame_image(ax, image_size)
    ax.set_title(label)
    return m


def model_difference(model_a, model_b, step: int = 16, observed: np.ndarray | None = None):
    """Reprojection difference between two models over the image, after the best rotation.

    mrcal's differencing [1]_ as :func:`camchar.calib.diagnostics.projection_diff` computes it for
    ``calibration.json``'s ``model_diff`` (the same function, :func:`~camchar.calib.diagnostics.projection_diff_map`,
    on the same 16 px grid), so the map's maximum is the file's ``max_px`` and, over ``inside``,
    its ``max_observed_px``.

    Returns
    -------
    grid : (M, 2) ndarray
    diff_px : (M,) ndarray
        NaN where either model is undefined.
    inside : (M,) ndarray of bool
        Grid points in observed cells (all True without ``observed``).
    """
    from camchar.calib.diagnostics import projection_diff_map

    return projection_diff_map(model_a, model_b, step_px=step, observed=observed)


def draw_distortion_grid(ax, model, n_lines: int = 9, max_angle_deg: float = 80.0) -> None:
    """A square grid as the lens images it: straight lines of the axis pinhole (dashed grey) and
    the same lines through ``model`` (red), over the image frame.

    The grid spans the rays of the image edges, up to ``max_angle_deg`` from the axis (a pinhole
    cannot image rays at 90 degrees, so very wide lenses show their central part).
    """
    from matplotlib.patches import Rectangle

    from camchar.reports.lens import axis_pinhole, corner_pixels

    w, h = model.image_size
    f, c = axis_pinhole(model)
    edge = np.vstack([corner_pixels(model.image_size), [[0, c[1]], [w - 1, c[1]], [c[0], 0], [c[0], h - 1]]])
    r = model.unproject(edge)
    lim = np.tan(np.radians(max_angle_deg))
    with np.errstate(divide="ignore", invalid="ignore"):
        xy = np.abs(r[:, :2] / np.where(r[:, 2:] > 1e-9, r[:, 2:], np.nan))
    xmax = float(np.nanmin([np.nanmax(np.r_[xy[:, 0], 0.0]), lim])) or lim
    ymax = float(np.nanmin([np.nanmax(np.r_[xy[:, 1], 0.0]), lim])) or lim
    t = np.linspace(-1.0, 1.0, 81)
    for k in np.linspace(-1.0, 1.0, n_lines):
        for line in (np.column_stack([np.full_like(t, k * xmax), t * ymax]),
                     np.column_stack([t * xmax, np.full_like(t, k * ymax)])):
            pin = line * f + c
            ax.plot(pin[:, 0], pin[:, 1], color="0.6", lw=0.4, ls="--")
            px = model.project(np.column_stack([line, np.ones(len(line))]))
            ax.plot(px[:, 0], px[:, 1], color="tab:red", lw=0.7)
    ax.add_patch(Rectangle((-0.5, -0.5), w, h, fill=False, lw=0.8, color="k"))
    frame_image(ax, model.image_size)
