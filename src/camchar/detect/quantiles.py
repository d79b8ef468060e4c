"""Medians and quantiles of small finite arrays, without what :func:`numpy.median` costs here.

``np.median`` and ``np.percentile`` import ``numpy.ma`` on their first call (tens of
milliseconds in every forked detection worker) and take 30-90 microseconds a call on arrays of
a few dozen values; the detectors call them per image and per dot. These give the same numbers
(NumPy's default "linear" method) for finite inputs, by :func:`numpy.partition`.

Examples
--------
>>> median([3.0, 1.0, 2.0, 10.0])
2.5
>>> quantile([1.0, 2.0, 3.0, 4.0, 5.0], 0.95)
4.8
"""

from __future__ import annotations

import numpy as np

__all__ = ["median", "quantile"]


def quantile(values, q: float) -> float:
    """The ``q`` quantile (0 <= q <= 1) of the finite ``values``, interpolated linearly between
    the two order statistics around ``q (n - 1)``, as ``np.quantile(values, q)``.

    Raises
    ------
    ValueError
        ``values`` is empty.
    """
    a = np.asarray(values, dtype=float).ravel()
    if a.size == 0:
        raise ValueError("the quantile of no values")
    pos = q * (a.size - 1)
    lo = int(np.floor(pos))
    hi = min(lo + 1, a.size - 1)
    part = np.partition(a, [lo, hi])
    return float(part[lo] + (pos - lo) * (part[hi] - part[lo]))


def median(values) -> float:
    """The median of the finite ``values`` (the mean of the middle two for an even count), as
    ``np.median(values)``."""
    return quantile(values, 0.5)
