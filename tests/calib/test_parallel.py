"""Fits and exports in forked workers give what the serial path gives, and the workers stop
with their parent (run in a fresh interpreter: a test process may have threads, and then
camchar does not fork, by design)."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

SCRIPT = r"""
import sys, tempfile, pathlib, threading
import numpy as np
from camchar.calib import PinholeBrown
from camchar.calib.bundle import synthetic_data
from camchar.calib.calibrate import calibrate
from camchar.calib.export import export_models
from camchar.parallel import can_fork, fork_map
from camchar.targets import Board

assert can_fork(), threading.enumerate()
assert fork_map(lambda x: x * 2, [1, 2, 3]) == [2, 4, 6]
cam = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=321.0, cy=238.0, k1=-0.2, k2=0.05)
rng = np.random.default_rng(1)
poses = np.array([[*rng.normal(0, 0.35, 3), -0.1, -0.07, rng.uniform(0.35, 0.6)] for _ in range(8)])
data = synthetic_data(cam, Board("chessboard", 9, 6, 0.026), poses, noise_px=0.2)
models = ["heikkila", "poly1", "poly3", "opencv5"]
serial = calibrate(data, models, workers=1)
forked = calibrate(data, models, workers=2)
assert list(serial.fits) == list(forked.fits) == models
for n in models:
    a, b = serial.fits[n], forked.fits[n]
    assert np.allclose(a.model.params, b.model.params, rtol=1e-12, atol=1e-12), n
    assert a.cv_rms_px == b.cv_rms_px and np.allclose(a.cov, b.cov, equal_nan=True), n
    assert a.warnings == b.warnings, n
d1, d2 = pathlib.Path(tempfile.mkdtemp()), pathlib.Path(tempfile.mkdtemp())
f1 = export_models(serial, d1, workers=1)
f2 = export_models(forked, d2, workers=2)
assert f1 == f2
for p in sorted(d1.iterdir()):
    t1, t2 = p.read_text(), (d2 / p.name).read_text()
    strip = lambda t: [l for l in t.splitlines() if not any(w in l.lower() for w in ("created", "date", "written 20"))]
    assert strip(t1) == strip(t2), p.name
assert serial.fits["heikkila"].imagecal_approximation == forked.fits["heikkila"].imagecal_approximation
# fork_map: work done where it was computed, in order; meanwhile runs once, here; serial fallback
import os
from camchar.parallel import fork_map
for workers in (1, 2):
    calls = []
    got = fork_map(lambda n: (n, os.getpid()), models, workers, lambda: calls.append(os.getpid()))
    pids = {p for _, p in got}
    assert [n for n, _ in got] == list(models)
    assert calls == [os.getpid()], calls
    assert (pids == {os.getpid()}) if workers == 1 else (os.getpid() not in pids), (workers, pids)
print("ok", len(f1))
"""


def test_forked_fits_and_exports_equal_serial():
    r = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    assert r.stdout.split() == ["ok", "4"]


_LONG = r"""
import os, sys, time
from pathlib import Path
from camchar.parallel import fork_imap, fork_map
d = Path(sys.argv[1])
def slow(x):
    (d / f"{x}.{os.getpid()}").write_text("")
    if x != 3:   # item 3's worker then waits for work, idle
        time.sleep(60)
if sys.argv[2] == "error":   # an exception in a worker reaches here; the other worker is stopped
    def f(x):
        if x == 1:
            time.sleep(0.3)
            raise ValueError("bad item")
        slow(x)
    try:
        fork_map(f, [1, 2], 2)
    except ValueError as e:
        print("raised", e)
    sys.exit(0)
if sys.argv[2] == "close":   # leaving the results early stops the workers
    it = fork_imap(slow, [1, 2], 2)
    while len(list(d.iterdir())) < 2:
        time.sleep(0.01)
    it.close()
    print("closed")
    sys.exit(0)
if sys.argv[2] == "SIGTERM":   # as the command line does: a SIGTERM takes a Ctrl-C's path
    from camchar.cli.common import sigterm_as_interrupt
    sigterm_as_interrupt()
try:
    fork_map(slow, [1, 2, 3], 3)
except KeyboardInterrupt:
    print("interrupted")
"""


def _pids(d):
    return [int(p.name.split(".")[1]) for p in d.iterdir()]


def _alive(pid):
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(") ")[1][0] != "Z"
    except (OSError, IndexError):
        return False


def _wait(pred, timeout=10.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if pred():
            return True
        time.sleep(0.01)
    return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG and /proc are Linux's")
@pytest.mark.parametrize("how", ["SIGKILL parent", "SIGINT group", "SIGTERM group", "error", "close"])
def test_workers_stop_with_their_parent(tmp_path, how):
    # killed with it (even by SIGKILL); a Ctrl-C (SIGINT to the whole group) is the parent's
    # alone: the workers ignore it and the parent stops them at once, no worker traceback; a
    # SIGTERM to the group ends the workers and, turned into an interrupt, the parent's work
    p = subprocess.Popen([sys.executable, "-c", _LONG, str(tmp_path), how.split()[0]], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        n = {"error": 1, "close": 2}.get(how, 3)
        assert _wait(lambda: len(list(tmp_path.iterdir())) >= n, 60)
        workers = _pids(tmp_path)
        t0 = time.monotonic()
        if how == "SIGKILL parent":
            p.send_signal(signal.SIGKILL)
        elif how == "SIGINT group":
            for w in workers:  # the workers alone: ignored
                os.kill(w, signal.SIGINT)
            time.sleep(0.5)
            assert all(_alive(w) for w in workers) and p.poll() is None
            os.killpg(p.pid, signal.SIGINT)
        elif how == "SIGTERM group":
            os.killpg(p.pid, signal.SIGTERM)
        out, err = p.communicate(timeout=30)
        assert time.monotonic() - t0 < 20  # not after the workers' 60 s
        assert _wait(lambda: not any(_alive(w) for w in workers)), workers
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
    assert "Traceback" not in err, err
    expected = {"SIGKILL parent": "", "SIGINT group": "interrupted", "SIGTERM group": "interrupted",
                "error": "raised bad item", "close": "closed"}
    assert out.strip() == expected[how] and p.returncode == (-9 if how == "SIGKILL parent" else 0), (out, err)


def test_the_last_item_may_use_every_worker_core():
    """Workers run OpenCV on one thread each, but the task's last item on as many as the pool
    has workers (the others are finishing theirs); the parent's setting is restored."""
    code = ("import cv2; from camchar.parallel import can_fork, fork_map; assert can_fork(); "
            "cv2.setNumThreads(3); print(fork_map(lambda x: cv2.getNumThreads(), range(5), workers=2), "
            "fork_map(lambda x: cv2.getNumThreads(), range(1), workers=2), cv2.getNumThreads())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "[1, 1, 1, 1, 2] [3] 3"


HALF_SENT = r"""
import inspect, os, signal, struct, sys, time
from camchar.parallel import can_fork, fork_map
assert can_fork()

def half_sent(x):
    if x == 1:  # this worker sends the start of a result message, and is then killed
        frame = inspect.currentframe()
        while "result_queue" not in frame.f_locals:
            frame = frame.f_back
        os.write(frame.f_locals["result_queue"]._writer.fileno(), struct.pack("!i", 1000) + b"x" * 10)
    time.sleep(60)

def interrupt(*_):
    raise KeyboardInterrupt

signal.signal(signal.SIGALRM, interrupt)
signal.setitimer(signal.ITIMER_REAL, 1.0)
t = time.monotonic()
try:
    fork_map(half_sent, [0, 1], workers=2)
except KeyboardInterrupt:
    print(f"interrupted, stopped in {time.monotonic() - t:.1f} s")
"""


def test_an_interrupt_while_a_worker_sends_its_result_does_not_hang():
    # the pool's manager thread is left reading a message that a killed worker never finished
    r = subprocess.run([sys.executable, "-c", HALF_SENT], capture_output=True, text=True, timeout=30)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("interrupted"), (r.stdout, r.stderr)
    assert float(r.stdout.split()[-2]) < 10
