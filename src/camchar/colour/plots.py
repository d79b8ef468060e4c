"""Plots of Experiment 2 (matplotlib, Agg backend): channels vs distance, rg scatter, ROC curves.

Each function writes one figure in every requested format (``png``, ``pdf``, ``svg``) and
returns the file names.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_channels_vs_distance", "plot_rg_scatter", "plot_roc"]

_COLOURS = {"R": "tab:red", "G": "tab:green", "B": "tab:blue", "V": "black"}


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _save(fig, stem: Path, formats) -> list[str]:
    from camchar.io.atomic import atomic_write_bytes
    import io

    out = []
    for fmt in formats:
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, dpi=120, bbox_inches="tight")
        p = Path(f"{stem}.{fmt}")
        atomic_write_bytes(p, buf.getvalue())
        out.append(str(p))
    _plt().close(fig)
    return out


def plot_channels_vs_distance(rows, stem, formats=("png", "pdf")) -> list[str]:
    """Per-channel mean with sigma bars against distance, one panel per camera and lighting.

    ``rows`` are LED table rows (:class:`camchar.colour.tables.Row`); LEDs of one image are
    averaged (the Av.LED row) and their sigmas averaged.
    """
    from camchar.colour.tables import aggregate_rows

    plt = _plt()
    av = [r for r in aggregate_rows(rows, with_avg=False) if r.led == "Av.LED" and r.distance_m is not None]
    panels = sorted({(r.camera, r.lighting) for r in av})
    if not panels:
        return []
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.4), squeeze=False, sharey=True)
    for ax, (cam, light) in zip(axes[0], panels):
        for ch in ("R", "G", "B", "V"):
            pts = sorted((r.distance_m, r.mean, r.sigma) for r in av if (r.camera, r.lighting, r.channel) == (cam, light, ch))
            if not pts:
                continue
            d, m, s = (np.array(v) for v in zip(*pts))
            ax.errorbar(d, m, yerr=s, marker="o", capsize=3, color=_COLOURS[ch], label=ch)
        ax.set_title(f"{cam}, {light or 'unknown lighting'}")
        ax.set_xlabel("distance (m)")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("Av.LED mean +/- sigma (level)")
    axes[0][0].legend(loc="lower left")
    return _save(fig, Path(stem), formats)


def plot_rg_scatter(pixels: dict, stem, formats=("png", "pdf"), max_points: int = 4000, seed: int = 0) -> list[str]:
    """rg chromaticity of LED pixels against background-ring pixels, one panel per camera.

    ``pixels`` maps camera -> (led (K, 3), ring (L, 3)) scaled RGB arrays.
    """
    from camchar.colour.chromaticity import rg_chromaticity

    plt = _plt()
    rng = np.random.default_rng(seed)
    cams = sorted(pixels)
    fig, axes = plt.subplots(1, len(cams), figsize=(4.0 * len(cams), 3.8), squeeze=False)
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
    return _save(fig, Path(stem), formats)


def plot_roc(separability: dict, stem, formats=("png", "pdf")) -> list[str]:
    """ROC curves of every feature, one panel per camera (``colour.json`` separability block)."""
    plt = _plt()
    cams = sorted(separability)
    fig, axes = plt.subplots(1, len(cams), figsize=(4.0 * len(cams), 3.8), squeeze=False)
    for ax, cam in zip(axes[0], cams):
        for f in separability[cam]["features"]:
            roc = f["roc"]
            ax.plot(roc["fpr"], roc["tpr"], label=f"{f['feature']} {f['direction']} {f['threshold']:.3g} "
                                                  f"(AUC {f['auc']:.3f})")
        ax.plot([0, 1], [0, 1], "k:", lw=0.8)
        ax.set_xlabel("false-positive rate (background)"), ax.set_ylabel("true-positive rate (LED)")
        ax.set_title(cam)
        ax.legend(loc="lower right", fontsize=7)
    return _save(fig, Path(stem), formats)
