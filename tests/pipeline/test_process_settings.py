"""What the command-line entry point sets for its whole process (camchar.cli.common):
freed memory kept for reuse (keep_freed_memory: a NumPy temporary of a few megabytes made and
freed over and over no longer faults its pages in anew each time), and interrupts ignored once
the results are committed (results_committed), only where the entry point owns the signals."""

import subprocess
import sys

import pytest

CODE = """
import resource, sys
import numpy as np
from camchar.cli.common import keep_freed_memory

def faults():
    # three 4 MiB temporaries at once, as an expression's intermediates are: freed together,
    # they exceed glibc's own trim threshold (twice the largest block freed so far)
    for _ in range(2):
        a, b, c = np.ones(1 << 19), np.ones(1 << 19), np.ones(1 << 19)
        del a, b, c
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(20):
        a, b, c = np.ones(1 << 19), np.ones(1 << 19), np.ones(1 << 19)
        del a, b, c
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before

plain = faults()
ok = keep_freed_memory()
print(ok, plain, faults())
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's mallopt")
def test_freed_memory_is_reused():
    out = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, check=True).stdout.split()
    if out[0] != "True":
        pytest.skip("not glibc")
    plain, kept = int(out[1]), int(out[2])
    assert plain > 20 * 1024  # the arrays faulted in anew each round (3 x 1024 pages of 4 KiB)
    assert kept < plain / 20



LATE_SIGNALS = """
import os, signal, time
from camchar.cli import common
before = signal.getsignal(signal.SIGTERM)
common.results_committed()  # not the entry point's process: the handlers stay as they were
assert signal.getsignal(signal.SIGTERM) == before and signal.getsignal(signal.SIGINT) is signal.default_int_handler
common.sigterm_as_interrupt()
common.results_committed()
os.kill(os.getpid(), signal.SIGTERM)
os.kill(os.getpid(), signal.SIGINT)
time.sleep(0.2)
print("still running")
"""


def test_signals_after_the_results_are_committed_change_nothing():
    r = subprocess.run([sys.executable, "-c", LATE_SIGNALS], capture_output=True, text=True, timeout=30)
    assert (r.returncode, r.stdout.strip()) == (0, "still running"), r.stderr
