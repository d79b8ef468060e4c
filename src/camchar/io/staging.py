"""A results folder that is whole or absent: built in a staging folder, swapped into place.

SYNOPSIS
--------
>>> import pathlib, tempfile
>>> out = pathlib.Path(tempfile.mkdtemp()) / "cal"
>>> with staged_output(out) as stage:
...     _ = (stage / "a.txt").write_text("first run")
>>> sorted(p.name for p in out.iterdir())
['.camchar-run.json', 'a.txt']
>>> with staged_output(out, force=True) as stage:
...     _ = (stage / "b.txt").write_text("second run, another set of files")
>>> sorted(p.name for p in out.iterdir())
['.camchar-run.json', 'b.txt']

A run writes into ``.<name>.staging-XXXX`` beside ``out`` (the same file system), and the
finished set replaces ``out`` in one step: on Linux by ``renameat2(..., RENAME_EXCHANGE)``
(rename(2)), which swaps the two folders atomically, elsewhere by two renames (a run killed
between them leaves the old set in ``.<name>.old-XXXX``, put back by the next run). So a reader
(or a crash) sees the complete old results or the complete new ones, never a mixture, and no
file of the old set survives into the new one. What goes wrong before the swap removes the
staging folder; what a killed run leaves is removed by the next run into the same ``out``.

The finished folder holds a run marker (:data:`RUN_MARKER`) listing its files. A folder is
replaced (with ``force``) only when camchar wrote everything in it: an empty folder, one whose
every file its marker lists, or one of ``legacy`` (a folder holding one of those names, written
before markers existed). A folder holding anything else is refused, ``force`` or not.

One run at a time writes a given ``out``: the run holds an exclusive ``flock(2)`` on
``.<name>.lock`` beside it (the kernel releases it when the process ends, however it ends), and
a second run is refused with :class:`OutputLocked`. The staging folder's mode honours the
umask (``mkdtemp`` would make it 0700).

References
----------
- rename(2), renameat2 ``RENAME_EXCHANGE`` (Linux 3.15); flock(2): Linux man-pages project.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import os
import shutil
import sys
import tempfile
from pathlib import Path
from typing import Iterator, Sequence

from camchar.errors import CamcharError, InputError, OutputExistsError
from camchar.io.atomic import atomic_write_json

try:
    import fcntl
except ImportError:  # not POSIX: no lock
    fcntl = None

__all__ = ["staged_output", "output_lock", "exchange", "OutputLocked", "RUN_MARKER", "RUN_SCHEMA"]

#: The file naming every file of a finished results folder (written last, into the staging folder).
RUN_MARKER = ".camchar-run.json"
RUN_SCHEMA = "camchar.run/1"

_AT_FDCWD = -100
_RENAME_EXCHANGE = 2


class OutputLocked(CamcharError):
    """Another run is writing the same output folder."""


def _umask() -> int:
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    old = os.umask(0o022)  # no /proc: read it by setting it (this process runs no other thread here)
    os.umask(old)
    return old


def _renameat2():
    if not sys.platform.startswith("linux"):
        return None
    try:
        import ctypes

        fn = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):  # a libc without renameat2 (glibc < 2.28)
        return None
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    return fn


def exchange(a: str | Path, b: str | Path) -> None:
    """Swap two existing paths on one file system atomically (``renameat2`` with ``RENAME_EXCHANGE``).

    Raises
    ------
    OSError
        Where the platform or the file system cannot (``errno`` ``ENOSYS``, ``EINVAL``, ...).
    """
    fn = _renameat2()
    if fn is None:
        raise OSError(errno.ENOSYS, "renameat2 is not available here")
    import ctypes

    if fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) != 0:
        e = ctypes.get_errno()
        raise OSError(e, os.strerror(e), str(a))


def _beside(out: Path, kind: str) -> str:
    return f".{out.name}.{kind}-"


def _lock_path(out: Path) -> Path:
    return out.parent / f".{out.name}.lock"


@contextlib.contextmanager
def output_lock(out: str | Path, shown: str | Path | None = None) -> Iterator[Path]:
    """Hold the exclusive lock of output folder ``out`` in the block (yields the lock file's
    path); errors name ``shown`` (default ``out``).

    Raises
    ------
    OutputLocked
        Another process holds it.
    InputError
        The lock file cannot be made (a folder that cannot be written).
    """
    out = Path(out)
    shown = out if shown is None else shown
    path = _lock_path(out)
    if fcntl is None:
        yield path
        return
    for _ in range(20):
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o666)
        except OSError as e:
            raise InputError(f"cannot write beside this folder: {path.name}: {e.strerror}", shown) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise OutputLocked(f"another camchar run is writing this folder (it holds {path.name}); "
                               "wait for it to end or choose another --out", shown) from None
        st = os.fstat(fd)
        try:
            now = os.stat(path)
        except FileNotFoundError:
            now = None
        if now is not None and (now.st_dev, now.st_ino) == (st.st_dev, st.st_ino):
            break
        os.close(fd)  # the run that held it removed the file as it ended: lock the new one
    else:
        raise OutputLocked(f"cannot take the lock {path.name}", shown)
    try:
        yield path
    finally:
        with contextlib.suppress(OSError):
            os.unlink(path)  # still held: a run that opened the old file finds it gone and retries
        os.close(fd)


def _files(folder: Path) -> set[str]:
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*") if not p.is_dir()}


def _marker_files(folder: Path) -> set[str] | None:
    import json

    try:
        d = json.loads((folder / RUN_MARKER).read_text())
        return set(d["files"]) if d.get("schema") == RUN_SCHEMA else None
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _check_replaceable(out: Path, force: bool, legacy: Sequence[str], shown: Path) -> None:
    if not out.exists():
        return
    if not out.is_dir():
        raise InputError("exists and is not a folder; choose another --out", shown)
    files = _files(out)
    if not files:
        return  # an empty folder
    listed = _marker_files(out)
    if listed is not None:
        foreign = sorted(files - listed - {RUN_MARKER})
    elif any(n in files for n in legacy):
        foreign = []
    else:
        foreign = sorted(files)
    if foreign:
        more = f" and {len(foreign) - 3} more" if len(foreign) > 3 else ""
        raise InputError(f"holds files camchar did not write ({', '.join(foreign[:3])}{more}); they would be "
                         "lost: choose another --out, or move them away", shown)
    if not force:
        raise OutputExistsError("holds the results of an earlier run; pass --force to replace them", shown)


def _clean_stale(out: Path) -> None:
    """Remove what runs killed before their end left beside ``out`` (called holding its lock)."""
    staging, old = _beside(out, "staging"), _beside(out, "old")
    for p in sorted(out.parent.iterdir()):
        if p.name.startswith(old) and p.is_dir() and not out.exists():
            os.rename(p, out)  # killed between the two renames: the old results go back
        elif (p.name.startswith(staging) or p.name.startswith(old)) and p.is_dir():
            shutil.rmtree(p, ignore_errors=True)


def _fsync_dir(folder: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _commit(stage: Path, out: Path) -> None:
    """Put the finished ``stage`` in the place of ``out``; what ``out`` held is deleted."""
    if not out.exists():
        os.rename(stage, out)
    else:
        try:
            exchange(stage, out)
            shutil.rmtree(stage, ignore_errors=True)  # now the old results
        except OSError as e:
            if e.errno not in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP, errno.EPERM):
                raise
            old = Path(tempfile.mkdtemp(prefix=_beside(out, "old"), dir=out.parent))
            os.rmdir(old)  # a fresh name (the lock keeps other camchar runs away)
            os.rename(out, old)
            os.rename(stage, out)
            shutil.rmtree(old, ignore_errors=True)
    _fsync_dir(out.parent)


def _write_marker(stage: Path, what: str) -> None:
    files = sorted(_files(stage))
    atomic_write_json(stage / RUN_MARKER, {
        "schema": RUN_SCHEMA, "what": what,
        "created": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"), "files": files,
    })


@contextlib.contextmanager
def staged_output(out: str | Path, force: bool = False, legacy: Sequence[str] = (),
                  what: str = "camchar results") -> Iterator[Path]:
    """Write a results folder whole: yields an empty staging folder, which replaces ``out`` when
    the block ends normally, or is removed when it raises (``out`` then stays as it was).

    Parameters
    ----------
    out : str or Path
        The results folder (its parent is created if missing).
    force : bool
        Replace an existing ``out`` written by camchar (without it: :class:`OutputExistsError`).
    legacy : sequence of str
        File names that mark a folder written by camchar before run markers existed.
    what : str
        Said in the run marker.

    Raises
    ------
    OutputLocked
        Another run is writing ``out``.
    OutputExistsError
        ``out`` holds earlier results and ``force`` is false.
    InputError
        ``out`` is not a folder, or holds files camchar did not write (never replaced).

    Examples
    --------
    See the module docstring.
    """
    shown, out = Path(out), Path(os.path.realpath(out))
    if not out.name:
        raise InputError("cannot write results into the root folder", shown)
    out.parent.mkdir(parents=True, exist_ok=True)
    with output_lock(out, shown):
        _clean_stale(out)
        _check_replaceable(out, force, legacy, shown)
        # named before it is made, so that an interrupt even as it is made removes it
        stage = out.parent / (_beside(out, "staging") + os.urandom(6).hex())  # not secrets: its import costs hmac
        try:
            stage.mkdir()  # (a name taken would be a stale staging folder: we hold the lock)
            os.chmod(stage, 0o777 & ~_umask())
            yield stage
            _write_marker(stage, what)
            _commit(stage, out)
        except BaseException:
            shutil.rmtree(stage, ignore_errors=True)
            raise
