"""Files of a visibility run: ``visibility.json`` and its figures (PNG, with a PDF of each beside it).

The physics (:mod:`camchar.atmosphere.visibility`) builds the report dict and
:mod:`camchar.atmosphere.plots` its figures; this module only writes them, atomically
(:mod:`camchar.io.atomic`), refusing to overwrite ``visibility.json`` without ``force``.
The file's schema (``"camchar.visibility/1"``) is documented in
:mod:`camchar.atmosphere.visibility`.

Examples
--------
>>> import tempfile
>>> from matplotlib.figure import Figure
>>> fig = Figure(figsize=(2, 2)); _ = fig.subplots().plot([0, 1], [0, 1])
>>> with tempfile.TemporaryDirectory() as d:
...     [p.name for p in save_figure(fig, f"{d}/line")]
['line.png', 'line.pdf']
"""

from __future__ import annotations

import io
from pathlib import Path

from camchar.io.atomic import atomic_write_bytes, atomic_write_json, check_writable

__all__ = ["save_figure", "write_visibility"]


def save_figure(fig, stem, formats=("png", "pdf"), dpi: int = 120) -> list[Path]:
    """Write a :class:`matplotlib.figure.Figure` to ``<stem>.<format>`` for each format, atomically."""
    out = []
    for fmt in formats:
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, dpi=dpi, bbox_inches="tight")
        out.append(atomic_write_bytes(Path(f"{stem}.{fmt}"), buf.getvalue()))
    return out


def write_visibility(out_dir, report: dict, force: bool = False) -> dict:
    """Write ``visibility.json`` and the plots into ``out_dir`` (refuses to overwrite without ``force``).

    Parameters
    ----------
    out_dir : str or Path
        Folder to write into (created).
    report : dict
        :func:`camchar.atmosphere.visibility.visibility_report`'s result.
    force : bool
        Overwrite an existing ``visibility.json``.

    Returns
    -------
    report : dict
        A copy of ``report`` with ``"plots"`` set to ``{stem: "<stem>.png"}``.
    """
    from camchar.atmosphere.plots import visibility_figures

    out_dir = Path(out_dir)
    check_writable(out_dir / "visibility.json", force)
    out_dir.mkdir(parents=True, exist_ok=True)
    report = dict(report)
    plots = {}
    for stem, fig in visibility_figures(report).items():
        save_figure(fig, out_dir / stem)
        plots[stem] = f"{stem}.png"
    report["plots"] = plots
    atomic_write_json(out_dir / "visibility.json", report, force=True)
    return report
