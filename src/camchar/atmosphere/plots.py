"""Figures of a visibility report: extinction, transmittance, camera SNR and detection range.

Each function takes the dict of :func:`camchar.atmosphere.visibility.visibility_report` (its
``curves`` block, documented there) and returns a :class:`matplotlib.figure.Figure` built
without pyplot, so no backend is chosen or switched (a notebook keeps its own) and no figure is
left open in pyplot's registry. Saving is the caller's:
:func:`camchar.atmosphere.outputs.write_visibility` writes them beside ``visibility.json``;
in a notebook ``display(fig)`` shows one.

References
----------
- Elterman (1968), AFCRL-68-0153 (the extinction curves); see :mod:`camchar.atmosphere`.
- matplotlib developers, "Embedding in a web application server": ``Figure`` without pyplot.

Examples
--------
>>> rep = {"inputs": {"altitude_km": 1.0}, "curves": {"snr_vs_range": {
...     "range_m": [1.0, 10.0, 100.0], "snr": {"red": [90.0, 20.0, 2.0]}, "threshold": 6.0}}}
>>> fig = figure_snr_vs_range(rep)
>>> ax = fig.axes[0]
>>> ax.get_ylabel(), [l.get_label() for l in ax.get_lines()]
('SNR', ['red', 'threshold 6'])
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "figure_extinction_vs_altitude", "figure_transmittance_vs_range", "figure_snr_vs_range",
    "figure_range_vs_background", "visibility_figures",
]


def _figure():
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5, 4))
    return fig, fig.subplots()


def _per_led_figure(series: dict, draw, also=None, **labels):
    """One line per LED: ``draw(ax, name, values)`` for each ``series`` item, then ``also(ax)``
    (reference lines), the axis ``labels`` and a legend."""
    fig, ax = _figure()
    for name, v in series.items():
        draw(ax, name, v)
    if also is not None:
        also(ax)
    ax.set(**labels)
    ax.legend(fontsize=7)
    return fig


def figure_extinction_vs_altitude(report: dict):
    """Total extinction (km^-1, log) against altitude (km), one line per LED."""
    c = report["curves"]["extinction_vs_altitude"]
    return _per_led_figure(c["total_km"], lambda ax, name, v: ax.semilogx(v, c["altitude_km"], label=name),
                           xlabel="extinction (km$^{-1}$)", ylabel="altitude (km)", title="Elterman extinction")


def figure_transmittance_vs_range(report: dict):
    """Horizontal-path transmittance against range (m, log) at the mission altitude."""
    c = report["curves"]["transmittance_vs_range"]
    return _per_led_figure(c["transmittance"], lambda ax, name, v: ax.semilogx(c["range_m"], v, label=name),
                           xlabel="range (m)", ylabel="transmittance",
                           title=f"Horizontal path at {report['inputs']['altitude_km']:g} km")


def figure_snr_vs_range(report: dict):
    """Camera SNR of each LED against range (log-log), with the detection threshold."""
    c = report["curves"]["snr_vs_range"]
    return _per_led_figure(
        c["snr"], lambda ax, name, v: ax.loglog(c["range_m"], np.maximum(np.asarray(v, float), 1e-3), label=name),
        also=lambda ax: ax.axhline(c["threshold"], color="k", ls="--", lw=1, label=f"threshold {c['threshold']:g}"),
        xlabel="range (m)", ylabel="SNR", title="Camera SNR of the LED")


def figure_range_vs_background(report: dict):
    """Largest detection range (m) against background luminance (cd/m^2), log-log."""
    c = report["curves"]["range_vs_background"]
    return _per_led_figure(
        c["max_range_m"],
        lambda ax, name, v: ax.loglog(c["luminance_cd_m2"], np.maximum(np.asarray(v, float), 1e-2), label=name),
        xlabel="background luminance (cd/m$^2$)", ylabel="max detection range (m)", title="Detection range")


#: The report's figures: file stem -> function(report) -> Figure.
_FIGURES = {
    "extinction_vs_altitude": figure_extinction_vs_altitude,
    "transmittance_vs_range": figure_transmittance_vs_range,
    "snr_vs_range": figure_snr_vs_range,
    "range_vs_background": figure_range_vs_background,
}


def visibility_figures(report: dict) -> dict:
    """Every figure of the report: ``{stem: Figure}`` (the stems ``visibility.json`` names)."""
    return {stem: make(report) for stem, make in _FIGURES.items()}
