"""Detection over many images: inputs, reading with clear reasons, parallel workers.

``detect_images(inputs, board)`` takes files, folders (their images, sorted), glob patterns
and video frames (``collect_video_frames`` / ``"clip.mp4#frame=120"``), and returns a
:class:`DetectionSet` with one :class:`Detection` per input and a status for each:

* ``found`` / ``partial`` - usable features;
* ``not-found`` - the image was read but the board was not found (with the reason);
* ``unreadable`` - empty file, not an image, truncated or corrupt data (with the reason);
* ``wrong-size`` - readable, but not the size of the majority of readable images (all views
  of one calibration must come from one camera mode); ties go to the size seen first.

The batch never stops at a bad image. Images are read and searched by ``workers`` forked
worker processes where that is safe (see :mod:`camchar.parallel`; nothing to pickle but the
results, and no ``__main__`` guard needed in scripts), else by as many threads (OpenCV
releases the interpreter lock, and runs each call on one thread meanwhile). Frames of a video
are read once, in order, and searched by threads. The pieces - :func:`expand_inputs`,
:func:`detect_one` per view, :func:`detection_set` for the batch - are public, for a caller
that schedules the work itself (:mod:`camchar.pipeline`).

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
import functools
import glob
import os
import re
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Callable, Iterable, Sequence

import cv2
import numpy as np

from camchar.detect.board import detect_board
from camchar.detect.image import DEFAULT_MAX_PIXELS
from camchar.detect.image import read_image as read_image_file
from camchar.detect.result import Detection, DetectionSet
from camchar.errors import InputError
from camchar.parallel import WorkerDied, fork_imap, one_opencv_thread
from camchar.targets import Board

__all__ = ["IMAGE_SUFFIXES", "expand_inputs", "read_image", "detect_one", "detect_images", "detection_set",
           "collect_video_frames", "VIDEO_FRAME_RE", "WORKER_DIED_REASON"]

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
                                 f"image is {v.image_size[0]}x{v.image_size[1]}, "
                                 f"the set is {expected[0]}x{expected[1]}",
                                 image_size=v.image_size)
    return expected


#: The reason given for a view whose detector's worker process died on it (twice).
WORKER_DIED_REASON = ("the detector's worker process died on this image (a crash in OpenCV, or out of memory), "
                      "also when tried again alone")


def detection_set(board: Board, sources: Sequence[str], views: Sequence[Detection | WorkerDied],
                  image_size: tuple[int, int] | None = None, meta: dict | None = None) -> DetectionSet:
    """The :class:`DetectionSet` of one batch from each source's :func:`detect_one` outcome.

    Parameters
    ----------
    board : Board
    sources : sequence of str
        The inputs, in order (as :func:`expand_inputs` gives them).
    views : sequence of Detection or WorkerDied
        One per source, in the same order; a :class:`~camchar.parallel.WorkerDied` (the
        detector's worker process died on that image) becomes an ``unreadable`` view.
    image_size : (int, int), optional
        Expected ``(width, height)``; default: the most common size of the readable images.
        Views of another size become ``wrong-size``.
    meta : dict, optional
        Kept in the set's ``meta`` (with ``inputs``, the number of sources).

    Examples
    --------
    >>> a = Detection("a.png", "not-found", "no board", image_size=(640, 480))
    >>> b = Detection("b.png", "not-found", "no board", image_size=(480, 640))
    >>> s = detection_set(Board("chessboard", 9, 6, 0.026), ["a.png", "b.png", "c.png"], [a, b, WorkerDied()])
    >>> [(v.status, v.reason[:19]) for v in s.views]
    [('not-found', 'no board'), ('wrong-size', 'image is 480x640, t'), ('unreadable', "the detector's work")]
    """
    out = [Detection(src, "unreadable", WORKER_DIED_REASON) if isinstance(v, WorkerDied) else v
           for src, v in zip(sources, views, strict=True)]
    size = _mark_sizes(out, image_size)
    usable = {v.image_size for v in out if v.usable}
    return DetectionSet(board, out, image_size=size if usable else None,
                        meta={"inputs": len(sources), **(meta or {})})


def _detect_video(path: str, sources: list[str], items: list[tuple[int, int]], board: Board, workers: int,
                  options: dict | None):
    """``(index, Detection)`` of one video's frames ``items`` (``(index, frame)``), the video
    read once, in order; the frames detected in ``workers`` threads (OpenCV releases the
    interpreter lock)."""
    frames = {f: k for k, f in items}
    with contextlib.ExitStack() as stack:
        pool = None
        if workers > 1:
            stack.enter_context(one_opencv_thread())
            pool = stack.enter_context(ThreadPoolExecutor(max_workers=workers))
        futs = []
        for f, frame in _video_frames(path, list(frames)):
            k = frames.pop(f)
            if pool is None:
                yield k, detect_one(sources[k], board, frame, options)
            else:
                futs.append((k, pool.submit(detect_one, sources[k], board, frame, options)))
        for k, fut in futs:
            yield k, fut.result()
    for f, k in frames.items():  # past the end of the video
        yield k, Detection(sources[k], "unreadable", f"frame {f} cannot be read")


def detect_images(
    inputs: Iterable[str | Path],
    board: Board,
    workers: int = 2,
    image_size: tuple[int, int] | None = None,
    options: dict | None = None,
    progress: Callable[[Iterable], Iterable] | None = None,
) -> DetectionSet:
    """Detect ``board`` in every input image, in parallel.

    Parameters
    ----------
    inputs : iterable of str or Path
        Files, folders, glob patterns, or ``"video.mp4#frame=N"`` names.
    board : Board
    workers : int
        Worker processes (forked where that is safe, see :mod:`camchar.parallel`; threads
        elsewhere). 1: serial, OpenCV's own threading left as it is.
    image_size : (int, int), optional
        Expected ``(width, height)``; default: the most common size of the readable images.
    options : dict, optional
        Passed to the pattern's detector (e.g. ``{"refine": None}``).
    progress : callable, optional
        Wraps the iterator of finished views (a progress bar).

    Returns
    -------
    detections : DetectionSet
        One view per input, in input order.
    """
    sources = expand_inputs(inputs)
    video: dict[str, list[tuple[int, int]]] = {}
    for k, s in enumerate(sources):
        m = VIDEO_FRAME_RE.match(s)
        if m and not Path(s).exists():
            video.setdefault(m["path"], []).append((k, int(m["frame"])))
    in_video = {k for lst in video.values() for k, _ in lst}
    files = [k for k in range(len(sources)) if k not in in_video]
    views: list = [None] * len(sources)
    found = fork_imap(functools.partial(detect_one, board=board, options=options), [sources[k] for k in files],
                      workers, threads=True)

    def finished():
        for k, det in zip(files, found):
            views[k] = det
            yield det
        for path, items in video.items():
            for k, det in _detect_video(path, sources, items, board, workers, options):
                views[k] = det
                yield det

    for _ in (progress(finished()) if progress else finished()):
        pass
    return detection_set(board, sources, views, image_size, meta={"workers": workers})
