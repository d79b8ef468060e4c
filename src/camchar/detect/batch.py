"""Detection over many images: inputs, reading with clear reasons, parallel workers.

``detect_images(inputs, board)`` takes files, folders (their images, sorted), glob patterns
and video frames (``collect_video_frames`` / ``"clip.mp4#frame=120"``), and returns a
:class:`DetectionSet` with one :class:`Detection` per input and a status for each:

* ``found`` / ``partial`` - usable features;
* ``not-found`` - the image was read but the board was not found (with the reason);
* ``unreadable`` - empty file, not an image, truncated or corrupt data (with the reason);
* ``wrong-size`` - readable, but not the size of the majority of readable images (all views
  of one calibration must come from one camera mode); ties go to the size seen first.

The batch never stops at a bad image. Images are processed by a pool of ``workers``
threads, each reading and detecting its own files; OpenCV releases the GIL and its own
threading is set to one thread per call meanwhile, so two workers use two cores (nothing
to start or pickle, and no ``__main__`` guard needed in scripts). ``executor="process"``
forks worker processes instead (where it is safe, see :mod:`camchar.parallel`): the
caller's own thread then runs beside them without sharing their interpreter lock, which is how ``camchar
calibrate`` loads its fitting modules while the images are searched (``on_submitted``).

Examples
--------
>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> _ = (d / "empty.png").write_bytes(b"")
>>> _ = (d / "notes.png").write_text("not an image")
>>> s = detect_images([d], Board("chessboard", 9, 6, 0.026), workers=1)
>>> [(pathlib.Path(v.image).name, v.status, v.reason) for v in s.views]
[('empty.png', 'unreadable', 'empty file (0 bytes)'), ('notes.png', 'unreadable', 'not a decodable image')]
"""

from __future__ import annotations

import contextlib
import glob
import os
import re
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Callable, Iterable, Sequence

import cv2
import numpy as np

from camchar.detect.board import detect_board
from camchar.detect.image import DEFAULT_MAX_PIXELS
from camchar.detect.image import read_image as read_image_file
from camchar.detect.result import Detection, DetectionSet
from camchar.errors import InputError
from camchar.parallel import WorkerDied, fork_pool, one_opencv_thread, run_isolated
from camchar.targets import Board

__all__ = ["IMAGE_SUFFIXES", "expand_inputs", "read_image", "detect_one", "detect_images", "collect_video_frames",
           "VIDEO_FRAME_RE"]

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".pgm", ".ppm", ".pnm", ".webp")
VIDEO_FRAME_RE = re.compile(r"^(?P<path>.+)#frame=(?P<frame>\d+)$")


def expand_inputs(inputs: Iterable[str | Path]) -> list[str]:
    """Files, folders and glob patterns to a list of image paths (in order, no duplicates).

    Folders and patterns contribute their files with image suffixes (``IMAGE_SUFFIXES``);
    a file named explicitly is always taken (and reported if it is not an image).

    Raises
    ------
    InputError
        For a path that does not exist and matches nothing, or when nothing at all is found.
    """
    out: list[str] = []
    seen = set()

    def add(p):
        k = os.path.abspath(p)
        if k not in seen:
            seen.add(k)
            out.append(str(p))

    any_input = False
    for item in inputs:
        any_input = True
        s = str(item)
        p = Path(s)
        if VIDEO_FRAME_RE.match(s):
            add(s)
        elif p.is_dir():
            files = sorted(f for f in p.iterdir() if f.is_file() and f.suffix.lower() in IMAGE_SUFFIXES)
            if not files:
                raise InputError(f"folder has no images ({', '.join(IMAGE_SUFFIXES)})", p)
            for f in files:
                add(f)
        elif p.exists():
            add(p)
        elif glob.has_magic(s):
            # like a folder, a pattern selects image files (``calib/*`` skips truth.json)
            matches = sorted(m for m in glob.glob(s, recursive=True)
                             if Path(m).is_file() and Path(m).suffix.lower() in IMAGE_SUFFIXES)
            if not matches:
                raise InputError(f"pattern matches no image files ({', '.join(IMAGE_SUFFIXES)})", s)
            for m in matches:
                add(m)
        else:
            raise InputError("no such file or folder", s)
    if not any_input or not out:
        raise InputError("no input images given")
    return out


def read_image(path: str | Path, max_pixels: int = DEFAULT_MAX_PIXELS) -> tuple[np.ndarray | None, str]:
    """Read an image (or ``video#frame=N``) as stored; return ``(image, "")`` or ``(None, reason)``.

    Files: :func:`camchar.detect.image.read_image` (header checked against ``max_pixels`` first)."""
    s = str(path)
    m = VIDEO_FRAME_RE.match(s)
    if m and not Path(s).exists():
        cap = cv2.VideoCapture(m["path"])
        try:
            if not cap.isOpened():
                return None, "video cannot be opened"
            cap.set(cv2.CAP_PROP_POS_FRAMES, int(m["frame"]))
            ok, frame = cap.read()
        finally:
            cap.release()
        return (frame, "") if ok else (None, f"frame {m['frame']} cannot be read")
    return read_image_file(s, max_pixels)


def detect_one(source: str, board: Board, image: np.ndarray | None = None, options: dict | None = None) -> Detection:
    """Read (unless ``image`` is given) and detect one view; never raises for bad data.

    ``options`` go to the pattern's detector, except ``max_pixels`` (see :func:`read_image`)."""
    options = dict(options or {})
    max_pixels = options.pop("max_pixels", DEFAULT_MAX_PIXELS)
    if image is None:
        image, reason = read_image(source, max_pixels)
        if image is None:
            return Detection(source, "unreadable", reason)
    size = (int(image.shape[1]), int(image.shape[0]))
    try:
        det = detect_board(image, board, **(options or {}))
    except cv2.error as e:
        return Detection(source, "not-found", f"OpenCV error: {str(e).strip().splitlines()[-1]}", image_size=size)
    except InputError as e:
        return Detection(source, "unreadable", e.message, image_size=size)
    det.image = source
    return det


def collect_video_frames(path: str | Path, every: int = 1) -> list[str]:
    """Names ``"path#frame=N"`` of every ``every``-th frame of a video.

    Raises
    ------
    InputError
        When the video cannot be opened or has no frames.
    """
    if every < 1:
        raise InputError(f"--every must be >= 1, got {every}")
    cap = cv2.VideoCapture(str(path))
    if not Path(path).is_file():
        raise InputError("no such video file", path)
    if not cap.isOpened():
        raise InputError("cannot open video (unknown format or codec)", path)
    n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
    if n <= 0:  # some containers do not say: count by reading
        n = 0
        while cap.grab():
            n += 1
    cap.release()
    if n == 0:
        raise InputError("video has no frames", path)
    return [f"{path}#frame={i}" for i in range(0, n, every)]


def _video_frames(path: str, frames: Sequence[int]):
    """Yield ``(index, frame)`` reading the video once, in order."""
    want = set(frames)
    cap = cv2.VideoCapture(path)
    i = 0
    try:
        while want:
            ok, frame = cap.read()
            if not ok:
                break
            if i in want:
                want.discard(i)
                yield i, frame
            i += 1
    finally:
        cap.release()


def _process_task(args) -> Detection:
    return detect_one(*args)


def _mark_sizes(views: list[Detection], expected: tuple[int, int] | None) -> tuple[int, int] | None:
    sizes = [v.image_size for v in views if v.status != "unreadable" and v.image_size is not None]
    if not sizes:
        return expected
    if expected is None:
        counts = Counter(sizes)
        best = max(counts.values())
        expected = next(s for s in sizes if counts[s] == best)
    for i, v in enumerate(views):
        if v.status != "unreadable" and v.image_size is not None and tuple(v.image_size) != tuple(expected):
            views[i] = Detection(v.image, "wrong-size",
                                 f"image is {v.image_size[0]}x{v.image_size[1]}, the set is {expected[0]}x{expected[1]}",
                                 image_size=v.image_size)
    return expected


def detect_images(
    inputs: Iterable[str | Path],
    board: Board,
    workers: int = 2,
    image_size: tuple[int, int] | None = None,
    options: dict | None = None,
    progress: Callable[[Iterable], Iterable] | None = None,
    executor: str = "thread",
    on_submitted: Callable[[], None] | None = None,
) -> DetectionSet:
    """Detect ``board`` in every input image, in parallel.

    Parameters
    ----------
    inputs : iterable of str or Path
        Files, folders, glob patterns, or ``"video.mp4#frame=N"`` names.
    board : Board
    workers : int
        Worker threads (1 = serial, OpenCV's own threading left as it is). Batches smaller
        than ``2 * workers`` run serially.
    image_size : (int, int), optional
        Expected ``(width, height)``; default: the most common size of the readable images.
    options : dict, optional
        Passed to the pattern's detector (e.g. ``{"refine": None}``).
    progress : callable, optional
        Wraps the iterator of finished views (a progress bar).
    executor : {"thread", "process"}
        Worker threads, or forked worker processes (threads where the platform cannot fork
        or where other threads already run in this process).
    on_submitted : callable, optional
        Called once the images are handed to the workers, in the caller's thread, while they work.

    Returns
    -------
    detections : DetectionSet
        One view per input, in input order.
    """
    sources = expand_inputs(inputs)
    video = {}
    for k, s in enumerate(sources):
        m = VIDEO_FRAME_RE.match(s)
        if m and not Path(s).exists():
            video.setdefault(m["path"], []).append((k, int(m["frame"])))
    in_video = {k for lst in video.values() for k, _ in lst}
    files = [k for k in range(len(sources)) if k not in in_video]
    views: list[Detection | None] = [None] * len(sources)
    total = len(sources)
    use_pool = workers > 1 and total >= 2 * workers
    # One OpenCV thread per call while the batch's own workers share the cores (and none
    # running when worker processes fork); the pools start before a progress display starts
    # its thread.
    one_thread = one_opencv_thread() if use_pool else contextlib.nullcontext()
    one_thread.__enter__()
    try:
        procs = (fork_pool(workers, nice=5 if on_submitted else 0) if use_pool and executor == "process" and files
                 else None)
        pool = ThreadPoolExecutor(max_workers=workers) if use_pool and (procs is None or video) else None
    except BaseException:
        one_thread.__exit__(None, None, None)
        raise

    def finished():
        # video frames: read once, in order, detected here or in the thread pool
        if procs is not None:
            it = procs.map(_process_task, [(sources[k], board, None, options) for k in files])
        elif pool is not None:
            it = pool.map(lambda k: detect_one(sources[k], board, options=options), files)
        else:
            it = (detect_one(sources[k], board, options=options) for k in files)
        if on_submitted is not None:
            on_submitted()
        done = 0
        try:
            for k, det in zip(files, it):
                views[k] = det
                done += 1
                yield det
        except BrokenProcessPool:
            # A worker process died (a crash in a native library, or out of memory): the rest
            # one by one, each in a process of its own, so an image that crashes the detector
            # again is reported instead of taking this process down; here where forking is
            # not safe any more (a progress display's thread).
            procs.shutdown(wait=True, cancel_futures=True)
            rest = files[done:]
            again = run_isolated(lambda k: detect_one(sources[k], board, options=options), rest)
            for k, det in zip(rest, again or [None] * len(rest)):
                if isinstance(det, WorkerDied):
                    det = Detection(sources[k], "unreadable", "the detector's worker process died on this image "
                                    "(a crash in OpenCV, or out of memory), also when tried again alone")
                views[k] = det if det is not None else detect_one(sources[k], board, options=options)
                yield views[k]
        for vpath, items in video.items():
            frames = {f: k for k, f in items}
            futs = []
            for f, frame in _video_frames(vpath, list(frames)):
                k = frames.pop(f)
                if pool is not None:
                    futs.append((k, pool.submit(detect_one, sources[k], board, frame, options)))
                else:
                    views[k] = detect_one(sources[k], board, frame, options)
                    yield views[k]
            for k, fut in futs:
                views[k] = fut.result()
                yield views[k]
            for f, k in frames.items():  # past the end of the video
                views[k] = Detection(sources[k], "unreadable", f"frame {f} cannot be read")
                yield views[k]

    try:
        it = finished()
        for _ in (progress(it) if progress else it):
            pass
    finally:
        for p in (pool, procs):
            if p is not None:
                p.shutdown(cancel_futures=True)
        one_thread.__exit__(None, None, None)
    out = [v for v in views if v is not None]
    size = _mark_sizes(out, image_size)
    usable = {v.image_size for v in out if v.usable}
    return DetectionSet(board, out, image_size=size if usable else None,
                        meta={"inputs": len(sources), "workers": workers,
                              "executor": "process" if procs is not None else "thread" if pool is not None else "serial"})
