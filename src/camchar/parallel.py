"""Forked worker processes for independent pieces of work, where forking is safe.

A fork copies the whole process (imported modules, data) at once, so workers start in a few
milliseconds and need nothing pickled but their results. It also copies only the calling
thread: a lock another thread held stays locked in the child forever. So camchar forks only
where the platform can, from a process with no other Python thread, and with OpenCV's own
thread pool stopped first (:func:`one_opencv_thread`); OpenBLAS stops its threads itself
before a fork. Elsewhere the callers fall back to threads or to serial work.

Examples
--------
>>> fork_map(lambda x: x * x, [1, 2, 3], workers=2)
[1, 4, 9]
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import threading
import warnings
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Callable, Iterator, Sequence

import cv2

__all__ = ["can_fork", "fork_pool", "fork_map", "run_isolated", "one_opencv_thread", "WorkerDied"]


@contextlib.contextmanager
def one_opencv_thread() -> Iterator[None]:
    """Within the block OpenCV runs each call on one thread (its pool stopped); restored after."""
    n = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        yield
    finally:
        cv2.setNumThreads(n)


def can_fork() -> bool:
    """True where ``fork`` exists and no other Python thread runs in this process."""
    return "fork" in multiprocessing.get_all_start_methods() and threading.active_count() == 1


def _init(nice: int) -> None:
    cv2.setNumThreads(1)
    if nice:
        try:
            os.nice(nice)
        except OSError:  # not allowed here: run at the parent's priority
            pass


def fork_pool(workers: int, nice: int = 0) -> ProcessPoolExecutor | None:
    """A :class:`~concurrent.futures.ProcessPoolExecutor` of forked workers (one OpenCV thread
    each), started, or ``None`` when :func:`can_fork` says no. Call inside
    :func:`one_opencv_thread`. A worker that dies (a crash in a native library) breaks the
    pool: its ``map`` raises :class:`~concurrent.futures.process.BrokenProcessPool` instead of
    waiting forever.

    ``nice`` lowers the workers' scheduling priority: the parent's own work, when it is on
    the critical path (``camchar calibrate`` loading SciPy while images are searched), then
    gets a core to itself instead of a third of two."""
    if not can_fork():
        return None
    ex = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork"), initializer=_init,
                             initargs=(nice,))
    with warnings.catch_warnings():
        # Python counts native threads too (OpenBLAS's, which it stops itself before a fork)
        warnings.filterwarnings("ignore", message=r"This process .* is multi-threaded", category=DeprecationWarning)
        ex.submit(int).result()  # with fork, the first task starts every worker, before any thread
    return ex


class WorkerDied(RuntimeError):
    """A worker process ended abruptly on this item (a crash in a native library, or killed),
    also when the item was tried again in a process of its own."""


_TASK: tuple[Callable, Sequence] | None = None


def _run(i: int) -> Any:
    fn, items = _TASK
    return fn(items[i])


@contextlib.contextmanager
def _task(fn: Callable, items: Sequence) -> Iterator[None]:
    """``(fn, items)`` as the task forked workers inherit, one OpenCV thread meanwhile; the
    previous task is put back after (a fork_map inside a worker's task leaves that worker's
    own task in place)."""
    global _TASK
    previous, _TASK = _TASK, (fn, items)
    try:
        with one_opencv_thread():
            yield
    finally:
        _TASK = previous


def _isolated(indices) -> dict:
    """Run each ``_TASK`` item of ``indices`` in a fresh one-worker pool: ``{i: result or WorkerDied}``."""
    out = {}
    for i in indices:
        pool = fork_pool(1)
        if pool is None:  # cannot fork here any more: the caller's items stay undone
            break
        try:
            out[i] = pool.submit(_run, i).result()
        except BrokenProcessPool:
            out[i] = WorkerDied(f"the worker process died on item {i} (twice)")
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
    return out


def fork_map(fn: Callable[[Any], Any], items: Sequence, workers: int = 2,
             meanwhile: Callable[[], None] | None = None) -> list:
    """``[fn(x) for x in items]``, computed in forked workers where that pays and is safe, in order.

    ``fn`` may be any callable (a closure too): the workers inherit it with the process, and
    only the results travel back (they must pickle). ``meanwhile`` runs once in this process:
    while the workers work, or before the items when they are done here. The items are done
    here, one after the other, when there is too little work to share, ``workers < 2`` or
    forking is not safe (see :func:`can_fork`). A worker that dies takes its pool down: the
    items left unfinished are then tried again one by one, each in a process of its own, and an
    item whose process dies again gives a :class:`WorkerDied` in its place (not retried in this
    process, which it would take down too).
    """
    items = list(items)
    if workers < 2 or len(items) < 2 or not can_fork():
        if meanwhile is not None:
            meanwhile()
        return [fn(x) for x in items]
    with _task(fn, items):
        pool = fork_pool(min(workers, len(items)))
        out: dict = {}
        try:
            pending = [pool.submit(_run, i) for i in range(len(items))]
            if meanwhile is not None:
                meanwhile()
            for i, f in enumerate(pending):
                try:
                    out[i] = f.result()
                except BrokenProcessPool:
                    pass
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        lost = [i for i in range(len(items)) if i not in out]
        if lost:
            out.update(_isolated(lost))
    # where forking stopped being possible mid-way (_isolated could not fork), the rest is done here
    return [out[i] if i in out else fn(items[i]) for i in range(len(items))]


def run_isolated(fn: Callable[[Any], Any], items: Sequence) -> list | None:
    """``[fn(x) for x in items]``, each item in a forked process of its own, in turn: an item
    that kills its process gives a :class:`WorkerDied` instead of taking this process down.
    For redoing work after a worker died; ``None`` where forking is not safe (see
    :func:`can_fork`)."""
    items = list(items)
    if not can_fork():
        return None
    with _task(fn, items):
        out = _isolated(range(len(items)))
    return [out[i] for i in range(len(items))] if len(out) == len(items) else None
