"""Build the PDF characterisation report from a results folder.

SYNOPSIS
--------
::

    from camchar.reports import build_report
    out = build_report("results", "camera.pdf", force=True)
    print(out.path, out.n_pages, [s.line() for s in out.skipped])

The report reads only the result files (see :mod:`camchar.reports.results`); its sections are
listed in :data:`camchar.reports.sections.SECTIONS`. A part that is missing or corrupt does not
stop the report: it is listed as skipped, with the reason, on the summary page and at the end.
The PDF is written to a temporary file beside the target and renamed, so a failed build leaves
no half-written report.
"""

from __future__ import annotations

import os
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from camchar.errors import InputError
from camchar.io.atomic import check_writable
from camchar.reports.document import Document
from camchar.reports.results import Results, Skipped, load_results
from camchar.reports.sections import SECTIONS

__all__ = ["ReportOutcome", "build_report"]


@dataclass
class ReportOutcome:
    """What :func:`build_report` wrote."""

    path: Path
    n_pages: int
    sections: list[str]
    skipped: list[Skipped] = field(default_factory=list)
    seconds: float = 0.0

    @property
    def complete(self) -> bool:
        return not self.skipped


def build_report(results_dir: str | Path, out: str | Path, title: str | None = None, force: bool = False,
                 results: Results | None = None, pixel_pitch_um: float | None = None) -> ReportOutcome:
    """Write the characterisation report for ``results_dir`` to ``out`` (PDF).

    Parameters
    ----------
    results_dir : str or Path
        Folder holding ``calibration/``, ``colour/``, ``visibility/`` (or the files themselves).
    out : str or Path
        PDF to write; refused if it exists and ``force`` is false.
    title : str, optional
        Report title; default "Camera characterisation: <folder name>".
    results : Results, optional
        Already loaded results (skips reading ``results_dir`` again).
    pixel_pitch_um : float, optional
        The sensor's pixel pitch (micrometres): the camera card adds focal lengths in mm.

    Raises
    ------
    InputError
        When the folder does not exist, holds no camchar result file at all, or only unreadable ones
        (nothing to report; the error names the first unreadable file). Nothing is written then.
    """
    t0 = time.perf_counter()
    out = check_writable(Path(out), force)
    res = results if results is not None else load_results(results_dir)
    if pixel_pitch_um is not None:
        if not pixel_pitch_um > 0:
            raise InputError(f"pixel pitch must be positive, got {pixel_pitch_um} um")
        res.pixel_pitch_um = float(pixel_pitch_um)
    if res.empty:
        bad = [s for s in res.skipped if s.path]
        if bad:  # every result file found is unreadable: a report of nothing but its skipped list is no report
            raise InputError(f"no readable result file: {bad[0].reason}"
                             + (f" (and {len(bad) - 1} more unreadable)" if len(bad) > 1 else ""), bad[0].path)
        raise InputError("no camchar result files here or one folder down (expected calibration.json, "
                         "colour.json or visibility.json, as written by calibrate, colour analyse "
                         "and led choose --out)", res.root)
    title = title or f"Camera characterisation: {Path(res.root).resolve().name}"
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent)
    os.close(fd)
    doc = Document(tmp, title=title)
    try:
        _title_block(doc, title)
        n_loaded = len(res.skipped)
        for name, fn in SECTIONS.items():
            try:
                fn(doc, res)
            except Exception as e:  # noqa: BLE001 - one section's failure must not lose the others
                res.skipped.append(Skipped(f"section {name}", f"{type(e).__name__}: {e}"))
        if len(res.skipped) > n_loaded:
            doc.heading("Skipped while drawing")
            doc.paragraph("These parts failed while the report was drawn (after the summary page was written):")
            doc.bullets([s.line() for s in res.skipped[n_loaded:]], color="darkred")
        n = doc.close()
    except BaseException:
        doc.abort()
        Path(tmp).unlink(missing_ok=True)
        raise
    os.replace(tmp, out)
    return ReportOutcome(out, n, list(doc.headings), list(res.skipped), time.perf_counter() - t0)


def _title_block(doc: Document, title: str) -> None:
    import datetime as dt

    doc.new_page()
    doc._text(doc.left, doc.y, title, fontsize=18, weight="bold")
    doc.y += 0.38
    doc._text(doc.left, doc.y, f"camchar report, generated {dt.datetime.now().strftime('%Y-%m-%d %H:%M')}",
              fontsize=8.5, color="0.35")
    doc.y += 0.15
    # the summary heading must not start a new page: draw it as a level-2 style first heading
    doc._first_on_page = True
