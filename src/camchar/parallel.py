"""Forked worker processes for independent pieces of work, where forking is safe.

A fork copies the whole process (imported modules, data) at once, so workers start in a few
milliseconds and need nothing pickled but their results. It also copies only the calling
thread: a lock another thread held stays locked in the child forever. So camchar forks only
where the platform can, from a process with no other Python thread, and with OpenCV's own
thread pool stopped first (:func:`one_opencv_thread`); OpenBLAS stops its threads itself
before a fork. A worker runs OpenCV on one thread, but a task's last item on as many as the
pool has workers: the others finish their items and would otherwise leave their cores idle.
Elsewhere the work is done serially (or, for work that releases the interpreter lock, in
threads).

The workers belong to the process that started them: on Linux they are killed when it dies
(``prctl(PR_SET_PDEATHSIG, SIGKILL)``, see prctl(2)), even by ``SIGKILL``; they ignore
``SIGINT`` (a Ctrl-C reaches the terminal's whole process group), so the parent alone
handles an interrupt, and stops them. ``SIGTERM`` ends a worker at once, whatever handler
the parent had when it forked (the executor terminates the workers of a broken pool so).

Examples
--------
>>> fork_map(lambda x: x * x, [1, 2, 3], workers=2)
[1, 4, 9]
>>> list(fork_imap(abs, [-1, 2, -3], workers=2))
[1, 2, 3]
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import sys
import threading
import warnings
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Callable, Iterator, Sequence

import cv2

__all__ = ["can_fork", "fork_pool", "fork_map", "fork_imap", "run_isolated", "one_opencv_thread", "WorkerDied"]

#: prctl(2) option: the signal a process gets when the thread that forked it ends.
_PR_SET_PDEATHSIG = 1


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


def _die_with_parent(parent: int) -> None:
    """Ask the kernel to kill this process when ``parent`` ends (Linux); end now if it already has."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # no prctl here: the worker outlives a killed parent
            pass
    if os.getppid() != parent:  # the parent died before the request was made
        os._exit(1)


#: Held back while forking: a worker must not run the parent's handlers before :func:`_init`.
_PARENT_SIGNALS = {signal.SIGINT, signal.SIGTERM}


#: The size of the pool this worker belongs to (set by :func:`_init`; 1 in the parent).
_POOL_SIZE = 1


def _init(parent: int, nice: int, pool_size: int = 1) -> None:
    global _POOL_SIZE
    _POOL_SIZE = pool_size
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, _PARENT_SIGNALS)  # blocked by the parent while forking
    _die_with_parent(parent)
    cv2.setNumThreads(1)
    if nice:
        try:
            os.nice(nice)
        except OSError:  # not allowed here: run at the parent's priority
            pass


@contextlib.contextmanager
def _sigint_blocked() -> Iterator[None]:
    """SIGINT and SIGTERM held back in the block (a worker forked meanwhile starts with them
    blocked, so it ignores a Ctrl-C from its first instruction and never runs the parent's
    SIGTERM handler); one that came meanwhile is delivered after."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, _PARENT_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


#: Seconds a killed worker is waited for before the pool is shut down regardless.
KILL_WAIT_S = 5.0


def _stop(pool: ProcessPoolExecutor, kill: bool) -> None:
    """Shut ``pool`` down; with ``kill``, its workers are killed first instead of finishing their items.

    A worker killed half-way through sending its result leaves part of a message in the result
    pipe, and the pool's manager thread would wait for the rest forever (``shutdown`` with it):
    this process holds the pipe's write end too. Once the workers are dead that end is closed,
    so the manager thread reads the end of the pipe and shuts down as for a broken pool."""
    if kill:
        procs = list((getattr(pool, "_processes", None) or {}).values())
        for p in procs:
            with contextlib.suppress(Exception):
                p.kill()
        for p in procs:
            with contextlib.suppress(Exception):
                p.join(KILL_WAIT_S)
        queue = getattr(pool, "_result_queue", None)
        if queue is not None and not any(p.is_alive() for p in procs):
            with contextlib.suppress(Exception):
                queue._writer.close()
    pool.shutdown(wait=True, cancel_futures=True)


def fork_pool(workers: int, nice: int = 0) -> ProcessPoolExecutor | None:
    """A :class:`~concurrent.futures.ProcessPoolExecutor` of forked workers (one OpenCV thread
    each, but for a task's last item; ignoring SIGINT, ended by SIGTERM, killed with this
    process), started, or ``None`` when
    :func:`can_fork` says no. Call inside :func:`one_opencv_thread`. A worker that dies (a
    crash in a native library) breaks the pool: its ``map`` raises
    :class:`~concurrent.futures.process.BrokenProcessPool` instead of waiting forever.

    ``nice`` lowers the workers' scheduling priority, for when the parent's own work meanwhile
    is on the critical path."""
    if not can_fork():
        return None
    ex = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork"), initializer=_init,
                             initargs=(os.getpid(), nice, workers))
    try:
        with _sigint_blocked(), warnings.catch_warnings():
            # Python counts native threads too (OpenBLAS's, which it stops itself before a fork)
            warnings.filterwarnings("ignore", message=r"This process .* is multi-threaded", category=DeprecationWarning)
            ex.submit(int).result()  # with fork, the first task starts every worker, before any thread
    except BaseException:
        _stop(ex, kill=True)
        raise
    return ex


class WorkerDied(RuntimeError):
    """A worker process ended abruptly on this item (a crash in a native library, or killed),
    also when the item was tried again in a process of its own."""


_TASK: tuple[Callable, Sequence] | None = None


def _run(i: int) -> Any:
    fn, items = _TASK
    if i == len(items) - 1 and _POOL_SIZE > 1:
        # The last item: the other workers finish theirs and then idle, so OpenCV may spread
        # this one over their cores (a hard image last no longer runs alone on one core).
        cv2.setNumThreads(_POOL_SIZE)
    return fn(items[i])


@contextlib.contextmanager
def _task(fn: Callable, items: Sequence) -> Iterator[None]:
    """``(fn, items)`` as the task workers forked in the block inherit, OpenCV on one thread
    meanwhile; the previous task is put back after (a fork_map inside a worker's task leaves
    that worker's own task in place)."""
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
        ok = False
        try:
            out[i] = pool.submit(_run, i).result()
            ok = True
        except BrokenProcessPool:
            out[i] = WorkerDied(f"the worker process died on item {i} (twice)")
            ok = True
        finally:
            _stop(pool, kill=not ok)
    return out


def _forked(fn: Callable, items: list, workers: int, meanwhile, nice: int) -> Iterator:
    """Generator behind :func:`fork_imap` with worker processes; its first ``next`` starts them."""
    with _task(fn, items):
        pool = fork_pool(workers, nice)
    if pool is None:  # a thread started in between: here, one after the other
        if meanwhile is not None:
            meanwhile()
        yield None
        yield from (fn(x) for x in items)
        return
    finished, lost_from = False, len(items)
    out: dict = {}
    try:
        pending = [pool.submit(_run, i) for i in range(len(items))]
        if meanwhile is not None:
            meanwhile()
        yield None
        for i, f in enumerate(pending):
            try:
                r = f.result()
            except BrokenProcessPool:
                lost_from = i
                break
            yield r
        # results that arrived before the pool broke are kept
        out = {j: f.result() for j, f in enumerate(pending[lost_from:], lost_from)
               if f.done() and not f.cancelled() and f.exception() is None}
        finished = True
    finally:
        _stop(pool, kill=not finished)
    lost = [j for j in range(lost_from, len(items)) if j not in out]
    if lost:
        with _task(fn, items):
            out.update(_isolated(lost))
    # where forking stopped being possible mid-way (_isolated could not fork), the rest is done here
    for j in range(lost_from, len(items)):
        yield out[j] if j in out else fn(items[j])


def _threaded(fn: Callable, items: list, workers: int, meanwhile) -> Iterator:
    """Generator behind :func:`fork_imap` with worker threads; its first ``next`` starts them."""
    with one_opencv_thread(), ThreadPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(fn, x) for x in items]
        try:
            if meanwhile is not None:
                meanwhile()
            yield None
            for f in futures:
                yield f.result()
        finally:
            for f in futures:
                f.cancel()


def fork_imap(fn: Callable[[Any], Any], items: Sequence, workers: int = 2,
              meanwhile: Callable[[], None] | None = None, nice: int = 0, threads: bool = False) -> Iterator:
    """``fn(x) for x in items``, in order, computed in forked workers where that pays and is safe.

    Like :func:`fork_map`, but the results come as they are ready (for a progress display).
    The workers are started, and ``meanwhile`` has run, when this returns: a thread the
    caller starts afterwards (a progress bar's) does not stop them forking. ``nice`` lowers
    the workers' priority (see :func:`fork_pool`). ``threads``: where forking is not safe,
    worker threads instead of serial work (for work that releases the interpreter lock, as
    OpenCV's does; OpenCV then runs each call on one thread).

    Closing the iterator early (or an exception in this process, a Ctrl-C) kills the workers.
    """
    items = list(items)
    if workers < 2 or len(items) < 2:
        gen = None
    elif can_fork():
        gen = _forked(fn, items, min(workers, len(items)), meanwhile, nice)
    else:
        gen = _threaded(fn, items, min(workers, len(items)), meanwhile) if threads else None
    if gen is None:
        if meanwhile is not None:
            meanwhile()
        return (fn(x) for x in items)
    next(gen)  # start the workers and run meanwhile now
    return gen


def fork_map(fn: Callable[[Any], Any], items: Sequence, workers: int = 2,
             meanwhile: Callable[[], None] | None = None, nice: int = 0) -> list:
    """``[fn(x) for x in items]``, computed in forked workers where that pays and is safe, in order.

    ``fn`` may be any callable (a closure too): the workers inherit it with the process, and
    only the results travel back (they must pickle). ``meanwhile`` runs once in this process:
    while the workers work, or before the items when they are done here. The items are done
    here, one after the other, when there is too little work to share, ``workers < 2`` or
    forking is not safe (see :func:`can_fork`). A worker that dies takes its pool down: the
    items left unfinished are then tried again one by one, each in a process of its own, and an
    item whose process dies again gives a :class:`WorkerDied` in its place (not retried in this
    process, which it would take down too). An exception raised by ``fn`` in a worker is raised
    here (the other workers are stopped).
    """
    return list(fork_imap(fn, items, workers, meanwhile, nice))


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
