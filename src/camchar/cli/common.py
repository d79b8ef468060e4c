"""What every camchar command shares: output settings, one-line errors, exit codes, progress.

Exit codes: 0 success, 1 partial (some inputs rejected, the rest done), 2 usage or fatal
input error, 130 interrupted (Ctrl-C, SIGINT), 143 terminated (SIGTERM: :func:`sigterm_as_interrupt`
turns it into the same path as a Ctrl-C). Commands are thin: parse, call one library function,
print a short summary.
"""

from __future__ import annotations

import contextlib
import functools
import os
import json
import signal
import sys
import threading
import traceback
import warnings
from dataclasses import dataclass
from typing import Any, Callable, Iterable, TypeVar

import typer

from camchar.errors import CamcharError
from camchar.io.atomic import json_default

__all__ = [
    "EXIT_OK", "EXIT_PARTIAL", "EXIT_FATAL", "state", "console", "err_console",
    "handle_errors", "fail", "print_json", "progress", "info", "quiet_numpy", "Terminated",
    "sigterm_as_interrupt", "interrupt_exit_code", "keep_freed_memory", "results_committed",
]

EXIT_OK, EXIT_PARTIAL, EXIT_FATAL = 0, 1, 2

T = TypeVar("T")


@dataclass
class _State:
    quiet: bool = False
    verbose: bool = False


state = _State()


def _stdout_console():
    from rich.console import Console

    c = Console(highlight=False, soft_wrap=True)
    if not c.is_terminal and "COLUMNS" not in os.environ:
        # Piped or captured output: rich would squeeze tables to 80 columns and elide numbers.
        c.width = 160
    return c


def _stderr_console():
    from rich.console import Console

    return Console(stderr=True, highlight=False, soft_wrap=True)


class _LazyConsole:
    """A rich ``Console`` made on first use: importing rich costs 30 ms of every command's
    start-up, and a ``--quiet --json`` run never prints through it."""

    def __init__(self, make: Callable[[], Any]):
        self._make, self._console = make, None

    def __getattr__(self, name):
        if self._console is None:
            self._console = self._make()
        return getattr(self._console, name)


console = _LazyConsole(_stdout_console)
err_console = _LazyConsole(_stderr_console)


class Terminated(KeyboardInterrupt):
    """A SIGTERM, raised where the process is when it comes: a :class:`KeyboardInterrupt`, so
    whatever a Ctrl-C undoes (a staging folder, a lock, worker processes) is undone alike."""


def _raise_terminated(signum, frame) -> None:
    raise Terminated()  # (each time, as Python's SIGINT handler raises KeyboardInterrupt)


#: Whether the command-line entry point owns this process's signals (:func:`sigterm_as_interrupt`
#: was called): a command run in-process by a test leaves them alone.
_OWN_SIGNALS = [False]


def sigterm_as_interrupt() -> None:
    """From now on a SIGTERM to this process raises :class:`Terminated` in its main thread
    (exit code 143, ``128 + SIGTERM`` as a shell reports a killed process). Call from the
    main thread (the command-line entry point)."""
    signal.signal(signal.SIGTERM, _raise_terminated)
    _OWN_SIGNALS[0] = True


#: glibc malloc thresholds set by :func:`keep_freed_memory`: blocks up to this size come from
#: the heap (glibc's largest allowed value) ...
MMAP_THRESHOLD_BYTES = 32 * 2**20
#: ... and the heap keeps up to this much free memory at its top before giving it back.
TRIM_THRESHOLD_BYTES = 256 * 2**20


def keep_freed_memory() -> bool:
    """Let this process, and the workers it forks, reuse the memory it frees (glibc only; False
    elsewhere or when refused).

    glibc's malloc serves blocks above a threshold (128 KiB at first) by ``mmap`` and returns
    them by ``munmap``, so each NumPy temporary of a few megabytes (a grid's monomials, a
    Jacobian block) is mapped anew and pays a page fault on every page it touches. With the
    thresholds raised by ``mallopt(3)`` (``M_MMAP_THRESHOLD``, ``M_TRIM_THRESHOLD``) such blocks
    come from the heap, which keeps what is freed. Call once, early, from the command-line
    entry point: it is a setting of the whole process, not of the library."""
    if not sys.platform.startswith("linux"):
        return False
    import ctypes

    try:
        mallopt = ctypes.CDLL("libc.so.6").mallopt
    except (OSError, AttributeError):  # not glibc (musl has no mallopt)
        return False
    m_trim_threshold, m_mmap_threshold = -1, -3  # <malloc.h>
    return bool(mallopt(m_mmap_threshold, MMAP_THRESHOLD_BYTES)) and bool(
        mallopt(m_trim_threshold, TRIM_THRESHOLD_BYTES))


def results_committed() -> None:
    """The command's results are in place: from now on SIGINT and SIGTERM are ignored.

    What is left is printing a summary and exiting; an interrupt then would report a finished
    run as interrupted, or (in the interpreter's teardown, which puts the default handlers
    back) kill it with nothing to undo. Only where the command-line entry point owns the
    process's signals (:func:`sigterm_as_interrupt`)."""
    if _OWN_SIGNALS[0] and threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)


def interrupt_exit_code(e: KeyboardInterrupt) -> int:
    """130 for a Ctrl-C (``128 + SIGINT``), 143 for a SIGTERM (``128 + SIGTERM``)."""
    return 128 + (signal.SIGTERM if isinstance(e, Terminated) else signal.SIGINT)


def info(message: str) -> None:
    """Print a human message unless ``--quiet``."""
    if not state.quiet:
        console.print(message)


def fail(message: str, code: int = EXIT_FATAL) -> None:
    """Print ``error: message`` to stderr and exit with ``code``."""
    err_console.print(f"[bold red]error:[/] {message}", markup=True)
    raise typer.Exit(code)


#: NumPy's floating-point RuntimeWarnings (and its empty-slice statistics warnings): a command
#: validates its inputs and reports a non-finite result itself, so these lines are noise.
_NUMPY_WARNINGS = (r"(invalid value|divide by zero|overflow|underflow) encountered", r"Mean of empty slice",
                   r"Degrees of freedom <= 0", r"All-NaN (slice|axis) encountered", r"invalid value encountered")


@contextlib.contextmanager
def quiet_numpy():
    """Silence NumPy's floating-point warnings (only those; camchar's own warnings still show)."""
    import numpy as np

    with np.errstate(all="ignore"), warnings.catch_warnings():
        for pattern in _NUMPY_WARNINGS:
            warnings.filterwarnings("ignore", message=pattern, category=RuntimeWarning)
        yield


def _os_error_line(e: OSError) -> str:
    from camchar.errors import format_location
    from camchar.io.textfile import os_error_message

    name = e.filename if e.filename is not None else None
    return f"{format_location(name)}{os_error_message(e)}"


def handle_errors(func: Callable[..., T]) -> Callable[..., T]:
    """Turn :class:`CamcharError` (and unexpected errors) into one line and exit code 2.

    An :class:`OSError` with a file name (a folder where a file is meant, no permission) is
    an input error too: one line naming the file.
    """

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            with quiet_numpy():
                out = func(*args, **kwargs)
            results_committed()
            return out
        except typer.Exit:
            results_committed()  # the command ran to its end (its exit code says how it went)
            raise
        except (typer.Abort, SystemExit):
            raise
        except CamcharError as e:
            if state.verbose:
                traceback.print_exc()
            fail(str(e), e.exit_code)
        except KeyboardInterrupt as e:
            fail("interrupted", interrupt_exit_code(e))
        except OSError as e:
            if state.verbose:
                traceback.print_exc()
            fail(_os_error_line(e))
        except Exception as e:  # noqa: BLE001 - last resort: never a bare traceback
            if state.verbose:
                traceback.print_exc()
            fail(f"internal error ({type(e).__name__}: {e}); please report it (run with --verbose for the traceback)")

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
