"""camchar.cli.common.keep_freed_memory: after it, a NumPy temporary of a few megabytes made
and freed over and over no longer faults its pages in anew each time (glibc serves it from the
heap instead of a fresh mmap)."""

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

