"""The ``camchar`` command line (typer).

Each command lives in its own module of this package and is registered by :func:`build_app`,
so a newcomer finds ``camchar detect`` in ``cli/detect.py``. A module that fails to import
(a feature under construction) does not take the whole CLI down. ``camchar.cli.app`` has every
command; the console script loads only the one it runs.
"""

from __future__ import annotations

import os

# Before NumPy loads: camchar's matrices are small, and OpenBLAS's threads only spin on them
# (and forked workers would each start two). A user's own setting wins.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import importlib  # noqa: E402
from typing import Optional

import typer  # noqa: E402

from camchar import __version__  # noqa: E402
from camchar.cli.common import state  # noqa: E402

def _version(value: bool) -> None:
    if value:
        typer.echo(f"camchar {__version__}")
        raise typer.Exit()


def _root(
    quiet: bool = typer.Option(False, "--quiet", "-q", help="Print only errors and requested output."),
    verbose: bool = typer.Option(False, "--verbose", "-v", help="More detail; tracebacks on errors."),
    version: Optional[bool] = typer.Option(None, "--version", callback=_version, is_eager=True,
                                           help="Show the version."),
) -> None:
    state.quiet = quiet
    state.verbose = verbose


#: Command modules: each has ``register(app)``.
_COMMANDS = [
    "synth", "detect", "calibrate", "convert", "ifov", "colour", "atmosphere", "led", "pose", "report", "demo",
]


def build_app(names=None) -> typer.Typer:
    """The ``camchar`` typer app with the commands ``names`` (default all)."""
    app = typer.Typer(
        name="camchar",
        help="Camera calibration and characterisation for machine-vision navigation.",
        no_args_is_help=True,
        add_completion=False,
        pretty_exceptions_enable=False,
        context_settings={"help_option_names": ["-h", "--help"]},
    )
    app.callback()(_root)
    for name in _COMMANDS if names is None else names:
        try:
            mod = importlib.import_module(f"camchar.cli.{name}")
        except ModuleNotFoundError as e:
            if e.name != f"camchar.cli.{name}":
                raise
            continue
        mod.register(app)
    return app


def _requested(argv: list[str]) -> list[str] | None:
    """The commands ``main`` loads: only the one named on the command line (typer builds the
    parser of every registered command at each start), else all (``None``: help,
    a typo).

    Examples
    --------
    >>> _requested(["-q", "ifov", "--square", "0.026"]), _requested(["ifov", "--help"])
    (['ifov'], ['ifov'])
    >>> _requested(["--help"]), _requested(["--help", "ifov"]), _requested(["ifo"])
    (None, None, None)
    """
    i = next((k for k, a in enumerate(argv) if not a.startswith("-")), None)
    if i is None or argv[i] not in _COMMANDS or {"-h", "--help"} & set(argv[:i]):
        return None  # the root's help lists every command
    return [argv[i]]


def __getattr__(name: str):
    # ``camchar.cli.app``, with every command, built on first use (tests, typer's CliRunner)
    if name == "app":
        globals()["app"] = build_app()
        return globals()["app"]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def main() -> None:
    """Console-script entry point (also ``python -m camchar``): runs the command named on the
    command line and exits with its code; a Ctrl-C outside a command's own handling is one
    line and exit code 130, a SIGTERM the same with 143 (:func:`~camchar.cli.common.sigterm_as_interrupt`).
    Freed memory is kept for reuse (:func:`~camchar.cli.common.keep_freed_memory`).

    When the command is done, the objects alive then (the modules of NumPy, SciPy, OpenCV,
    mrcal, and the results) are moved out of the garbage collector's view (``gc.freeze``):
    they live to the end anyway, and the interpreter's exit would otherwise scan them all in
    each of its collections. Exit handlers, stream flushes and finalizers run as usual."""
    import gc
    import sys

    from camchar.cli.common import interrupt_exit_code, keep_freed_memory, sigterm_as_interrupt

    sigterm_as_interrupt()
    keep_freed_memory()
    try:
        build_app(_requested(sys.argv[1:]))()
    except KeyboardInterrupt as e:
        print("error: interrupted", file=sys.stderr)
        sys.exit(interrupt_exit_code(e))
    finally:
        gc.freeze()
