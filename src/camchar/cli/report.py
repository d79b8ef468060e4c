"""``camchar report``: the PDF characterisation report from a results folder."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from camchar.cli.common import EXIT_OK, EXIT_PARTIAL, err_console, handle_errors, info, print_json


def register(app: typer.Typer) -> None:
    app.command("report")(report)


@handle_errors
def report(
    results_dir: Path = typer.Argument(..., help="Folder the camchar commands wrote into "
                                       "(calibration/, colour/, visibility/ or the JSON files themselves)."),
    out: Path = typer.Option(Path("camera.pdf"), "--out", "-o", help="PDF to write."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing PDF."),
    title: Optional[str] = typer.Option(None, "--title", help="Report title (default: from the folder name)."),
    pixel_pitch_um: Optional[float] = typer.Option(None, "--pixel-pitch-um", min=0.01,
                                                   help="Sensor pixel pitch in micrometres (the camera card then "
                                                        "gives focal lengths in mm too)."),
    as_json: bool = typer.Option(False, "--json", help="Print what was written as JSON."),
) -> None:
    """Build the PDF characterisation report from result files only (exit 1 if parts were skipped)."""
    from camchar.reports import build_report

    outcome = build_report(results_dir, out, title=title, force=force, pixel_pitch_um=pixel_pitch_um)
    if as_json:
        print_json({"path": str(outcome.path), "pages": outcome.n_pages, "sections": outcome.sections,
                    "skipped": [{"part": s.part, "reason": s.reason, "path": s.path} for s in outcome.skipped],
                    "seconds": round(outcome.seconds, 2)})
    else:
        info(f"report: {outcome.path} ({outcome.n_pages} pages, {outcome.seconds:.1f} s)")
        for s in outcome.skipped:
            err_console.print(f"skipped: {s.line()}", markup=False)
    raise typer.Exit(EXIT_OK if outcome.complete else EXIT_PARTIAL)
