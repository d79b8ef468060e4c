"""``camchar demo``: the whole chain on synthetic data, ending in a PDF report."""

from __future__ import annotations

from pathlib import Path

import typer

from camchar.cli.common import EXIT_OK, EXIT_PARTIAL, console, err_console, handle_errors, info


def register(app: typer.Typer) -> None:
    app.command("demo")(demo)


@handle_errors
def demo(
    out: Path = typer.Option(Path("demo-output"), "--out", "-o", help="Folder for the demo results and report."),
    force: bool = typer.Option(False, "--force", help="Replace an existing demo output."),
    quick: bool = typer.Option(False, "--quick", help="Fewer views per set (faster, for tests)."),
    seed: int = typer.Option(0, "--seed", help="Random seed of the synthetic data."),
) -> None:
    """Render an eyecam-like camera's calibration and LED images, run every analysis, write report.pdf."""
    from camchar.demo import run_demo

    outcome = run_demo(out, force=force, quick=quick, seed=seed, log=info)
    for s in outcome.skipped:
        err_console.print(f"skipped: {s.line()}", markup=False)
    total = sum(outcome.timings_s.values())
    console.print(f"report: {outcome.report}  ({total:.0f} s)", markup=False)
    raise typer.Exit(EXIT_OK if not outcome.skipped else EXIT_PARTIAL)
