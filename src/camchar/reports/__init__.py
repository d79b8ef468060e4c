"""The PDF characterisation report (``camchar report``) and what it is built from.

SYNOPSIS
--------
::

    from camchar.reports import build_report, load_results
    res = load_results("results")            # calibration/, colour/, visibility/ result files
    out = build_report("results", "camera.pdf", force=True, results=res)
    out.n_pages, [s.line() for s in out.skipped]

Modules: :mod:`~camchar.reports.results` (finding the result files; ``calibration.json`` is read
through :func:`camchar.calib.result.load_calibration`), :mod:`~camchar.reports.document` (the A4
page writer, matplotlib ``Figure`` objects only), :mod:`~camchar.reports.format` (every number's
digits), :mod:`~camchar.reports.figures` (plots on given axes), one module per section
(``summary``, ``dataset``, ``geometry``, ``comparison``, ``colour``, ``visibility``,
``appendix``), :mod:`~camchar.reports.sections` (their registry) and
:mod:`~camchar.reports.build` (putting them together).
"""

from camchar.reports.build import ReportOutcome, build_report
from camchar.reports.results import Results, Skipped, load_results

__all__ = ["build_report", "ReportOutcome", "load_results", "Results", "Skipped"]
