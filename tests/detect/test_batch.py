"""Batch detection: inputs, statuses with reasons, sizes, video frames, parallel workers."""

from pathlib import Path

import cv2
import numpy as np
import pytest

from camchar.detect.batch import collect_video_frames, detect_images, expand_inputs, read_image
from camchar.errors import InputError
from camchar.targets import Board

BOARD = Board("chessboard", 6, 4, 0.03)  # as in conftest.small_views


def _by_name(dets):
    return {Path(v.image.split("#")[0]).name if "#" not in v.image else v.image: v for v in dets.views}


def test_every_bad_file_gets_a_status_and_reason(bad_dir):
    dets = detect_images([bad_dir], BOARD, workers=1)
    v = _by_name(dets)
    assert len(v) == 9
    for i in range(3):
        assert v[f"view{i}.png"].status == "found"
    assert v["corrupt.jpg"].status == "unreadable" and v["corrupt.jpg"].reason == "not a decodable image"
    assert v["truncated.jpg"].status == "unreadable" and "truncated JPEG" in v["truncated.jpg"].reason
    assert v["text.png"].status == "unreadable" and v["text.png"].reason == "not a decodable image"
    assert v["zero.png"].status == "unreadable" and v["zero.png"].reason == "empty file (0 bytes)"
    assert v["other_size.png"].status == "wrong-size"
    assert v["other_size.png"].reason == "image is 400x300, the set is 320x240"
    assert v["blank.png"].status == "not-found" and "--cols/--rows" in v["blank.png"].reason
    assert dets.image_size == (320, 240)
    assert dets.counts() == {"found": 3, "partial": 0, "not-found": 1, "unreadable": 4, "wrong-size": 1}


def test_majority_size_wins(tmp_path, small_views):
    for i in range(2):
        cv2.imwrite(str(tmp_path / f"small{i}.png"), small_views[i])
    for i in range(3):
        cv2.imwrite(str(tmp_path / f"big{i}.png"), cv2.resize(small_views[i], (640, 480)))
    dets = detect_images([tmp_path], BOARD, workers=1)
    assert dets.image_size == (640, 480)
    assert sorted(Path(v.image).name for v in dets.views if v.status == "wrong-size") == ["small0.png", "small1.png"]
    # an explicit size overrides the vote
    dets = detect_images([tmp_path], BOARD, workers=1, image_size=(320, 240))
    assert sum(v.status == "wrong-size" for v in dets.views) == 3


def test_wrong_cols_rows(good_dir):
    dets = detect_images([good_dir], Board("chessboard", 7, 4, 0.03), workers=1)
    assert all(v.status == "not-found" for v in dets.views)
    assert "no 7x4 chessboard found" in dets.views[0].reason
    assert dets.image_size is None and not dets.usable


def test_input_expansion(tmp_path, good_dir):
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(InputError, match="folder has no images"):
        expand_inputs([empty])
    with pytest.raises(InputError, match="no such file or folder"):
        expand_inputs([tmp_path / "missing.png"])
    with pytest.raises(InputError, match="pattern matches no image files"):
        expand_inputs([str(tmp_path / "*.tif")])
    (good_dir / "truth.json").write_text("{}")
    assert len(expand_inputs([str(good_dir / "*")])) == 4  # non-images skipped
    assert len(expand_inputs([good_dir / "truth.json"])) == 1  # named explicitly: kept
    with pytest.raises(InputError, match="no input images"):
        expand_inputs([])
    files = expand_inputs([str(good_dir / "view*.png"), good_dir / "view0.png", good_dir])
    assert [Path(f).name for f in files] == ["view0.png", "view1.png", "view2.png", "view3.png"]


def test_read_image_reasons(tmp_path):
    (tmp_path / "a.png").write_bytes(b"")
    assert read_image(tmp_path / "a.png") == (None, "empty file (0 bytes)")
    img, reason = read_image(tmp_path / "missing.png")
    assert img is None and reason.startswith("cannot read")


def test_parallel_equals_serial(tmp_path, small_views):
    for i, img in enumerate(small_views):
        cv2.imwrite(str(tmp_path / f"v{i}.png"), img)
    (tmp_path / "zz_bad.png").write_text("x")
    serial = detect_images([tmp_path], BOARD, workers=1)
    parallel = detect_images([tmp_path], BOARD, workers=2)
    assert [v.status for v in serial.views] == [v.status for v in parallel.views]
    assert [v.image for v in serial.views] == [v.image for v in parallel.views]
    for a, b in zip(serial.views, parallel.views):
        assert np.allclose(a.pixels, b.pixels)


_PROCESS_SCRIPT = """
import os, sys, threading
import camchar.detect.batch as B
from camchar.targets import Board
board = Board("chessboard", 6, 4, 0.03)
real = B.detect_one
def recording(*a, **k):
    det = real(*a, **k)
    det.meta["pid"], det.meta["thread"] = os.getpid(), threading.get_ident()
    return det
B.detect_one = recording
procs = B.detect_images([sys.argv[1]], board, workers=2)
ev = threading.Event()
t = threading.Thread(target=ev.wait)
t.start()   # another thread: no fork, threads instead
threads = B.detect_images([sys.argv[1]], board, workers=2)
ev.set(); t.join()
me = os.getpid()
assert all(v.meta["pid"] != me for v in procs.views), [v.meta for v in procs.views]
assert all(v.meta["pid"] == me and v.meta["thread"] != threading.get_ident() for v in threads.views)
assert [(v.image, v.status, v.reason) for v in procs.views] == [(v.image, v.status, v.reason) for v in threads.views]
for a, b in zip(procs.views, threads.views):
    assert (a.pixels is None and b.pixels is None) or (a.pixels == b.pixels).all()
print(sum(v.status == "found" for v in procs.views), threading.active_count())
"""


def test_process_workers_equal_threads(tmp_path, small_views):
    # forked workers (where no other thread runs) give the same views as threads (where one
    # does); in a fresh interpreter, since this one may have threads (no fork then, by design)
    import subprocess
    import sys

    for i, img in enumerate(small_views):
        cv2.imwrite(str(tmp_path / f"v{i}.png"), img)
    (tmp_path / "zz_bad.png").write_text("x")
    r = subprocess.run([sys.executable, "-c", _PROCESS_SCRIPT, str(tmp_path)], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == [str(len(small_views)), "1"]


_CRASH_SCRIPT = """
import os, sys, signal
import camchar.detect.batch as B
from camchar.parallel import fork_map
from camchar.targets import Board
parent = os.getpid()
real = B.detect_one
def crashing(source, *a, **k):
    if os.getpid() != parent and source.endswith("v2.png"):
        os.kill(os.getpid(), signal.SIGSEGV)   # a native crash in a worker
    return real(source, *a, **k)
B.detect_one = crashing
dets = B.detect_images([sys.argv[1]], Board("chessboard", 6, 4, 0.03), workers=2)
print(sum(v.status == "found" for v in dets.views), len(dets.views))
bad = [v for v in dets.views if v.status != "found"]
print(len(bad), bad[0].image.endswith("v2.png"), bad[0].status, "worker process died" in bad[0].reason)
calls = []
def f(x):
    calls.append(x)
    if os.getpid() != parent and x == 3:
        os._exit(3)
    return x
print([type(r).__name__ if isinstance(r, Exception) else r for r in fork_map(f, [1, 2, 3, 4])], calls)
"""


def test_a_dying_worker_does_not_hang_or_lose_images(tmp_path, small_views):
    import subprocess
    import sys

    for i, img in enumerate(small_views):
        cv2.imwrite(str(tmp_path / f"v{i}.png"), img)
    r = subprocess.run([sys.executable, "-c", _CRASH_SCRIPT, str(tmp_path)], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    lines = r.stdout.splitlines()
    # every other image found despite the crash; the one that crashes its worker each time is
    # reported (tried again in a process of its own, never in this one, which it would kill)
    assert lines[0].split() == [str(len(small_views) - 1), str(len(small_views))]
    assert lines[1].split() == ["1", "True", "unreadable", "True"]
    # fork_map: the others' results, WorkerDied for the item that dies again; none ran here
    assert lines[2] == "[1, 2, 'WorkerDied', 4] []"


def test_no_fork_beside_other_threads():
    import threading

    from camchar.parallel import can_fork, fork_imap, fork_map, fork_pool

    ev = threading.Event()
    t = threading.Thread(target=ev.wait)
    t.start()
    try:
        # no fork beside a thread: the work is done here, or in threads where asked
        assert not can_fork() and fork_pool(2) is None
        me = threading.get_ident()
        assert fork_map(lambda x: (abs(x), threading.get_ident()), [1, -2]) == [(1, me), (2, me)]
        got = list(fork_imap(lambda x: (abs(x), threading.get_ident()), [1, -2, 3], 2, threads=True))
        assert [v for v, _ in got] == [1, 2, 3] and me not in {i for _, i in got}
    finally:
        ev.set()
        t.join()


def test_video_frames(tmp_path, small_views):
    path = tmp_path / "clip.avi"
    vw = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 25, (320, 240), False)
    assert vw.isOpened()
    for img in small_views[:4] + [np.full((240, 320), 128, np.uint8)]:
        vw.write(img)
    vw.release()
    names = collect_video_frames(path, every=2)
    assert names == [f"{path}#frame=0", f"{path}#frame=2", f"{path}#frame=4"]
    dets = detect_images(names, BOARD, workers=1)
    assert [v.status for v in dets.views] == ["found", "found", "not-found"]
    assert dets.views[0].image == f"{path}#frame=0"
    with pytest.raises(InputError, match="no such video"):
        collect_video_frames(tmp_path / "none.mp4")
    (tmp_path / "fake.mp4").write_text("not a video")
    with pytest.raises(InputError):
        collect_video_frames(tmp_path / "fake.mp4")


def test_many_images_without_a_board(tmp_path):
    rng = np.random.default_rng(3)
    for i in range(30):
        cv2.imwrite(str(tmp_path / f"n{i:02d}.png"), rng.integers(0, 256, (48, 64), dtype=np.uint8))
    dets = detect_images([tmp_path], BOARD, workers=2)
    assert len(dets.views) == 30
    assert dets.counts()["not-found"] == 30
