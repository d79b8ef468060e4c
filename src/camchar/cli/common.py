"""What every camchar command shares: output settings, one-line errors, exit codes, progress.

Exit codes: 0 success, 1 partial (some inputs rejected, the rest done), 2 usage or fatal
input error. Commands are thin: parse, call one library function, print a short summary.
"""

from __future__ import annotations

import functools
import os
import json
import sys
import traceback
from dataclasses import dataclass
from typing import Any, Callable, Iterable, TypeVar

import typer
from rich.console import Console

from camchar.errors import CamcharError
from camchar.io.atomic import json_default

__all__ = [
    "EXIT_OK", "EXIT_PARTIAL", "EXIT_FATAL", "state", "console", "err_console",
    "handle_errors", "fail", "print_json", "progress", "info",
]

EXIT_OK, EXIT_PARTIAL, EXIT_FATAL = 0, 1, 2

T = TypeVar("T")


@dataclass
class _State:
    quiet: bool = False
    verbose: bool = False


state = _State()
console = Console(highlight=False, soft_wrap=True)
err_console = Console(stderr=True, highlight=False, soft_wrap=True)
if not console.is_terminal and "COLUMNS" not in os.environ:
    # Piped or captured output: rich would squeeze tables to 80 columns and elide numbers.
    console.width = 160


def info(message: str) -> None:
    """Print a human message unless ``--quiet``."""
    if not state.quiet:
        console.print(message)


def fail(message: str, code: int = EXIT_FATAL) -> None:
    """Print ``error: message`` to stderr and exit with ``code``."""
    err_console.print(f"[bold red]error:[/] {message}", markup=True)
    raise typer.Exit(code)


def handle_errors(func: Callable[..., T]) -> Callable[..., T]:
    """Turn :class:`CamcharError` (and unexpected errors) into one line and exit code 2."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except (typer.Exit, typer.Abort, SystemExit):
            raise
        except CamcharError as e:
            if state.verbose:
                traceback.print_exc()
            fail(str(e), e.exit_code)
        except KeyboardInterrupt:
            fail("interrupted", 130)
        except Exception as e:  # noqa: BLE001 - last resort: never a bare traceback
            if state.verbose:
                traceback.print_exc()
            fail(f"{type(e).__name__}: {e} (run with --verbose for the traceback)")

    return wrapper


def print_json(obj: Any) -> None:
    """Print ``obj`` as JSON on stdout (numpy values converted)."""
    sys.stdout.write(json.dumps(obj, indent=2, default=json_default) + "\n")
    sys.stdout.flush()


def progress(items: Iterable[T], total: int | None = None, description: str = "") -> Iterable[T]:
    """Iterate with a rich progress bar on stderr (silent with ``--quiet`` or off a terminal)."""
    if state.quiet or not err_console.is_terminal:
        yield from items
        return
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    with Progress(
        TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
        console=err_console, transient=True,
    ) as bar:
        task = bar.add_task(description, total=total)
        for item in items:
            yield item
            bar.advance(task)
