"""The PDF characterisation report (``camchar report``) and what it is built from.

SYNOPSIS
--------
::

    from camchar.reports import build_report, load_results
    res = load_results("results")            # calibration/, colour/, visibility/ result files
    out = build_report("results", "camera.pdf", force=True, results=res)
    out.n_pages, [s.line() for s in out.skipped]

Modules: :mod:`~camchar.reports.results` (finding and checking result files),
:mod:`~camchar.reports.document` (the A4 page writer), :mod:`~camchar.reports.figures`
(plots), :mod:`~camchar.reports.sections` (the sections, in a registry) and
:mod:`~camchar.reports.build` (putting them together).
"""

from camchar.reports.build import ReportOutcome, build_report
from camchar.reports.results import Results, Skipped, load_results

__all__ = ["build_report", "ReportOutcome", "load_results", "Results", "Skipped"]
