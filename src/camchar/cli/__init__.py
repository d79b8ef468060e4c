"""The ``camchar`` command line (typer).

Each command lives in its own module of this package and is registered below, so a
newcomer finds ``camchar detect`` in ``cli/detect.py``. A module that fails to import
(a feature under construction) does not take the whole CLI down.
"""

from __future__ import annotations

import os

# Before NumPy loads: camchar's matrices are small, and OpenBLAS's threads only spin on them
# (a calibration fits 15 % faster on one BLAS thread, and forked workers would each start
# two). A user's own setting wins.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import importlib  # noqa: E402
from typing import Optional

import typer  # noqa: E402

from camchar import __version__  # noqa: E402
from camchar.cli.common import state  # noqa: E402

app = typer.Typer(
    name="camchar",
    help="Camera calibration and characterisation for machine-vision navigation.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"camchar {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    quiet: bool = typer.Option(False, "--quiet", "-q", help="Print only errors and requested output."),
    verbose: bool = typer.Option(False, "--verbose", "-v", help="More detail; tracebacks on errors."),
    version: Optional[bool] = typer.Option(None, "--version", callback=_version, is_eager=True, help="Show the version."),
) -> None:
    state.quiet = quiet
    state.verbose = verbose


# (module, attribute): a typer.Typer sub-app named like the module, or a register(app) function.
_COMMANDS = [
    "synth", "detect", "calibrate", "convert", "ifov", "colour", "atmosphere", "led", "pose", "report", "demo",
]

for _name in _COMMANDS:
    try:
        _mod = importlib.import_module(f"camchar.cli.{_name}")
    except ModuleNotFoundError as _e:
        if _e.name != f"camchar.cli.{_name}":
            raise
        continue
    _mod.register(app)


def main() -> None:
    """Console-script entry point.

    Ends with ``os._exit`` after the exit handlers and a flush: the interpreter's own teardown
    of NumPy, SciPy, OpenCV and mrcal takes about 0.15 s and writes nothing (every result is
    already on disk, written atomically)."""
    import atexit
    import sys

    try:
        app()
        code = 0
    except SystemExit as e:
        code = e.code
    if code is None:
        code = 0
    elif not isinstance(code, int):
        print(code, file=sys.stderr)
        code = 1
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # closed pipe: nothing more can be said
            pass
    os._exit(code)
