"""camchar.detect.quantiles against NumPy's own median and quantile (the independent
implementation), and what the detectors rely on: no numpy.ma import."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from camchar.detect.quantiles import median, quantile


@pytest.mark.parametrize("n", [1, 2, 3, 4, 7, 40, 901])
def test_same_values_as_numpy(n):
    rng = np.random.default_rng(n)
    x = rng.normal(100, 30, n)
    for q in (0.0, 0.02, 0.1, 0.5, 0.95, 1.0):
        assert quantile(x, q) == pytest.approx(float(np.quantile(x, q)), rel=1e-13, abs=1e-12)
    assert median(x) == pytest.approx(float(np.median(x)), rel=1e-13)
    assert median(x.reshape(-1, 1)) == pytest.approx(float(np.median(x)), rel=1e-13)  # any shape, flattened


def test_no_values_is_an_error():
    with pytest.raises(ValueError):
        median([])


def test_does_not_import_numpy_ma():
    code = ("import sys, numpy as np; from camchar.detect.quantiles import median, quantile; "
            "median(np.arange(5.0)); quantile(np.arange(5.0), 0.3); print('numpy.ma' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
