"""Plots of Experiment 2: channels vs distance, rg scatter, ROC curves.

Each ``figure_*`` function returns a :class:`matplotlib.figure.Figure` built without pyplot
(no backend is chosen or switched, so a notebook keeps its own, and nothing is left open in
pyplot's registry); each ``plot_*`` function writes that figure in every requested format
(``png``, ``pdf``, ``svg``), atomically, and returns the file names.

References
----------
- Cranfield University MSc thesis (2008, College of Aeronautics), Experiment 2: RGB response
  of two Eyecams and an Olympus C-180 to a red LED (the tables these plots redraw).

Examples
--------
>>> import numpy as np
>>> led = np.array([[0.9, 0.1, 0.1]] * 3); ring = np.array([[0.3, 0.3, 0.3]] * 3)
>>> fig = figure_rg_scatter({"eyecam": (led, ring)})
>>> [ax.get_title() for ax in fig.axes]
['eyecam']
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = [
    "figure_channels_vs_distance", "figure_rg_scatter", "figure_roc",
    "plot_channels_vs_distance", "plot_rg_scatter", "plot_roc",
]

_COLOURS = {"R": "tab:red", "G": "tab:green", "B": "tab:blue", "V": "black"}


def _figure(n_panels: int, panel_size, **kw):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(panel_size[0] * n_panels, panel_size[1]))
    return fig, fig.subplots(1, n_panels, squeeze=False, **kw)


def _save(fig, stem: Path, formats) -> list[str]:
    import io

    from camchar.io.atomic import atomic_write_bytes

    out = []
    for fmt in formats:
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, dpi=120, bbox_inches="tight")
        p = Path(f"{stem}.{fmt}")
        atomic_write_bytes(p, buf.getvalue())
        out.append(str(p))
    return out


def figure_channels_vs_distance(rows):
    """Per-channel mean with sigma bars against distance, one panel per camera and lighting.

    ``rows`` are LED table rows (:class:`camchar.colour.tables.Row`); LEDs of one image are
    averaged (the Av.LED row) and their sigmas averaged. ``None`` when no row has a distance.
    """
    from camchar.colour.tables import aggregate_rows

    av = [r for r in aggregate_rows(rows, with_avg=False) if r.led == "Av.LED" and r.distance_m is not None]
    panels = sorted({(r.camera, r.lighting) for r in av})
    if not panels:
        return None
    fig, axes = _figure(len(panels), (4.2, 3.4), sharey=True)
    for ax, (cam, light) in zip(axes[0], panels):
        for ch in ("R", "G", "B", "V"):
            pts = sorted((r.distance_m, r.mean, r.sigma) for r in av
                         if (r.camera, r.lighting, r.channel) == (cam, light, ch))
            if not pts:
                continue
            d, m, s = (np.array(v) for v in zip(*pts))
            ax.errorbar(d, m, yerr=s, marker="o", capsize=3, color=_COLOURS[ch], label=ch)
        ax.set_title(f"{cam}, {light or 'unknown lighting'}")
        ax.set_xlabel("distance (m)")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("Av.LED mean +/- sigma (level)")
    axes[0][0].legend(loc="lower left")
    return fig


def figure_rg_scatter(pixels: dict, max_points: int = 4000, seed: int = 0):
    """rg chromaticity of LED pixels against background-ring pixels, one panel per camera.

    ``pixels`` maps camera -> (led (K, 3), ring (L, 3)) scaled RGB arrays; at most
    ``max_points`` of each are drawn (a random subset, ``seed``).
    """
    from camchar.colour.chromaticity import rg_chromaticity

    rng = np.random.default_rng(seed)
    cams = sorted(pixels)
    fig, axes = _figure(len(cams), (4.0, 3.8))
    for ax, cam in zip(axes[0], cams):
        for arr, colour, lab in ((pixels[cam][1], "0.6", "background ring"), (pixels[cam][0], "tab:red", "LED")):
            if len(arr) > max_points:
                arr = arr[rng.choice(len(arr), max_points, replace=False)]
            rg = rg_chromaticity(arr)
            ax.scatter(rg[:, 0], rg[:, 1], s=3, alpha=0.4, color=colour, label=lab, rasterized=True)
        ax.plot([1 / 3], [1 / 3], "k+", ms=10, label="white")
        ax.set_xlim(0, 1), ax.set_ylim(0, 0.7)
        ax.set_xlabel("r = R/(R+G+B)"), ax.set_ylabel("g = G/(R+G+B)")
        ax.set_title(cam)
        ax.legend(loc="upper right", fontsize=8)
    return fig


def figure_roc(separability: dict):
    """ROC curves of every feature, one panel per camera (``colour.json`` separability block)."""
    cams = sorted(separability)
    fig, axes = _figure(len(cams), (4.0, 3.8))
    for ax, cam in zip(axes[0], cams):
        for f in separability[cam]["features"]:
            roc = f["roc"]
            ax.plot(roc["fpr"], roc["tpr"], label=f"{f['feature']} {f['direction']} {f['threshold']:.3g} "
                                                  f"(AUC {f['auc']:.3f})")
        ax.plot([0, 1], [0, 1], "k:", lw=0.8)
        ax.set_xlabel("false-positive rate (background)"), ax.set_ylabel("true-positive rate (LED)")
        ax.set_title(cam)
        ax.legend(loc="lower right", fontsize=7)
    return fig


def plot_channels_vs_distance(rows, stem, formats=("png", "pdf")) -> list[str]:
    """:func:`figure_channels_vs_distance` written to ``<stem>.<format>``; no files when it is empty."""
    fig = figure_channels_vs_distance(rows)
    return [] if fig is None else _save(fig, Path(stem), formats)


def plot_rg_scatter(pixels: dict, stem, formats=("png", "pdf"), max_points: int = 4000, seed: int = 0) -> list[str]:
    """:func:`figure_rg_scatter` written to ``<stem>.<format>``."""
    return _save(figure_rg_scatter(pixels, max_points, seed), Path(stem), formats)


def plot_roc(separability: dict, stem, formats=("png", "pdf")) -> list[str]:
    """:func:`figure_roc` written to ``<stem>.<format>``."""
    return _save(figure_roc(separability), Path(stem), formats)
