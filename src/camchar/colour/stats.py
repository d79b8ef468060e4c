"""Per-region, per-channel statistics with GIMP's histogram definitions.

The study read mean, standard deviation and median from GIMP's histogram dialog. To make
its numbers reproducible, :func:`channel_statistics` uses GIMP 2's definitions exactly
(``app/core/gimphistogram.c``):

* mean   = sum(i * h[i]) / N over levels i with counts h[i];
* sigma  = sqrt(sum(h[i] * (i - mean)^2) / N)  -- population sigma, divides by N;
* median = the first level i whose cumulative count c(i) satisfies 2 * c(i) > N.

The GIMP median differs from :func:`numpy.median` when N is even and exactly half the
pixels lie at or below some level: numpy averages the two middle values, GIMP returns the
upper one (for ``[10, 20]``: numpy 15, GIMP 20). It is always an integer level. (GIMP 1.x
summed ``i * h[i]`` instead of ``h[i]`` in this loop, a bug fixed in GIMP 2; the study
(2008) used GIMP 2.) Robust extras: numpy median, median absolute deviation (MAD, unscaled)
and the 5/25/75/95 percentiles; the fraction of saturated pixels counts levels >= 250 on the
8-bit scale (64250 for 16-bit).

References
----------
- GIMP developers, ``app/core/gimphistogram.c``: ``gimp_histogram_get_mean``,
  ``gimp_histogram_get_std_dev``, ``gimp_histogram_get_median`` (GIMP 2.x).

Examples
--------
>>> import numpy as np
>>> s = channel_statistics(np.array([10, 20], np.uint8))
>>> s.median, float(np.median([10, 20])), s.mean, s.sigma
(20, 15.0, 15.0, 5.0)
>>> img = np.zeros((4, 4, 3), np.uint8); img[1:3, 1:3] = (255, 100, 0)
>>> r = region_statistics(img, (1, 1, 2, 2))
>>> r["R"].mean, r["R"].saturated_fraction, r["G"].median, r.count
(255.0, 1.0, 100, 4)
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from camchar.colour.images import as_channels, channel_names, saturation_level, white_level
from camchar.errors import InputError

__all__ = [
    "ChannelStats", "RegionStats", "MEDIAN_METHODS", "gimp_median", "gimp_mean_sigma",
    "channel_statistics", "region_statistics", "check_rect", "crop",
]


def _histogram(values: np.ndarray) -> np.ndarray:
    values = np.asarray(values).reshape(-1)
    return np.bincount(values.astype(np.int64), minlength=white_level(values.dtype) + 1)


def gimp_median(values: np.ndarray) -> int:
    """GIMP 2's median: the first level whose cumulative count exceeds half the pixels.

    Parameters
    ----------
    values : (N,) ndarray of uint8 or uint16
        Pixel levels of one channel.

    Returns
    -------
    int
        The median level.

    References
    ----------
    GIMP, ``app/core/gimphistogram.c``, ``gimp_histogram_get_median``: ``sum += h[i];
    if (sum * 2 > count) return i``.

    Examples
    --------
    >>> gimp_median(np.array([1, 2, 3, 4], np.uint8))
    3
    >>> gimp_median(np.array([5, 5, 9, 9, 9], np.uint8))
    9
    """
    hist = _histogram(values)
    n = hist.sum()
    if n == 0:
        raise InputError("empty region: no pixels to take a median of")
    return int(np.argmax(2 * np.cumsum(hist) > n))


def gimp_mean_sigma(values: np.ndarray) -> tuple[float, float]:
    """GIMP's mean and population standard deviation (divides by N), from the histogram.

    Examples
    --------
    >>> gimp_mean_sigma(np.array([1, 2, 3, 4], np.uint8))
    (2.5, 1.118033988749895)
    """
    hist = _histogram(values)
    n = hist.sum()
    if n == 0:
        raise InputError("empty region: no pixels")
    levels = np.arange(hist.size, dtype=float)
    mean = float((levels * hist).sum() / n)
    sigma = float(np.sqrt((hist * (levels - mean) ** 2).sum() / n))
    return mean, sigma


#: Median definitions by name; "GIMP" is the study's, "NumPy" :func:`numpy.median`.
MEDIAN_METHODS = {
    "GIMP": gimp_median,
    "NumPy": lambda v: float(np.median(np.asarray(v, dtype=float))),
}


@dataclass(frozen=True)
class ChannelStats:
    """Statistics of one channel over one region (levels in the image's own scale)."""

    mean: float
    sigma: float
    median: int
    count: int
    min: int
    max: int
    saturated_fraction: float
    median_numpy: float
    mad: float
    p05: float
    p25: float
    p75: float
    p95: float

    def to_dict(self) -> dict:
        return asdict(self)


def channel_statistics(values: np.ndarray, saturated_level: float | None = None) -> ChannelStats:
    """All statistics of one channel's pixel levels.

    Parameters
    ----------
    values : (N,) ndarray of uint8 or uint16
        Pixel levels.
    saturated_level : float, optional
        Levels >= this count as saturated; default 250 on the 8-bit scale (scaled for 16-bit).

    Returns
    -------
    ChannelStats
    """
    values = np.asarray(values).reshape(-1)
    if values.size == 0:
        raise InputError("empty region: no pixels")
    if saturated_level is None:
        saturated_level = saturation_level(values.dtype)
    mean, sigma = gimp_mean_sigma(values)
    f = values.astype(float)
    med = float(np.median(f))
    p05, p25, p75, p95 = (float(p) for p in np.percentile(f, [5, 25, 75, 95]))
    return ChannelStats(
        mean=mean, sigma=sigma, median=gimp_median(values), count=int(values.size),
        min=int(values.min()), max=int(values.max()),
        saturated_fraction=float(np.mean(f >= saturated_level)),
        median_numpy=med, mad=float(np.median(np.abs(f - med))),
        p05=p05, p25=p25, p75=p75, p95=p95,
    )


class RegionStats(dict):
    """Channel name -> :class:`ChannelStats` for one region, plus its pixel count."""

    @property
    def count(self) -> int:
        return next(iter(self.values())).count

    @property
    def average_sum_rgb(self) -> dict[str, float]:
        """The study's "average sum RGB": mean over channels of mean, sigma and median."""
        return {k: float(np.mean([getattr(s, k) for s in self.values()])) for k in ("mean", "sigma", "median")}

    def to_dict(self) -> dict:
        return {c: s.to_dict() for c, s in self.items()}


def check_rect(rect, image_shape, where=None) -> tuple[int, int, int, int]:
    """Validate a rectangle ``(x, y, w, h)`` (column, row of the top-left pixel; width, height).

    Raises
    ------
    InputError
        Empty (w or h < 1) or not wholly inside an image of shape ``image_shape``.
    """
    try:
        x, y, w, h = (int(round(float(v))) for v in rect)
    except (TypeError, ValueError):
        raise InputError(f"region {rect!r} is not four numbers x, y, w, h", where) from None
    if w < 1 or h < 1:
        raise InputError(f"empty region (w={w}, h={h})", where)
    rows, cols = image_shape[:2]
    if x < 0 or y < 0 or x + w > cols or y + h > rows:
        raise InputError(
            f"region x={x} y={y} w={w} h={h} lies outside the {cols} x {rows} image", where)
    return x, y, w, h


def crop(image: np.ndarray, rect, where=None) -> np.ndarray:
    """The pixels of ``image`` inside ``rect`` = (x, y, w, h), validated."""
    x, y, w, h = check_rect(rect, np.shape(image), where)
    return image[y:y + h, x:x + w]


def region_statistics(image: np.ndarray, rect=None, mask: np.ndarray | None = None,
                      where=None) -> RegionStats:
    """Per-channel statistics over a rectangle and/or a boolean mask.

    Parameters
    ----------
    image : (M, N[, 3]) ndarray of uint8 or uint16
        Grey or RGB image.
    rect : (4,) sequence, optional
        ``(x, y, w, h)``: columns x..x+w-1, rows y..y+h-1. Default: the whole image.
    mask : (M, N) bool ndarray, optional
        Only pixels where true (combined with ``rect``).
    where : str, optional
        Name of the image, for error messages.

    Returns
    -------
    RegionStats
        Keys "R", "G", "B" (or "V" for grey).
    """
    img = as_channels(image)
    names = channel_names(img)
    sel = np.ones(img.shape[:2], bool) if mask is None else np.asarray(mask, bool)
    if sel.shape != img.shape[:2]:
        raise InputError(f"mask shape {sel.shape} differs from image shape {img.shape[:2]}", where)
    if rect is not None:
        x, y, w, h = check_rect(rect, img.shape, where)
        box = np.zeros_like(sel)
        box[y:y + h, x:x + w] = True
        sel = sel & box
    if not sel.any():
        raise InputError("empty region: no pixels selected", where)
    return RegionStats({c: channel_statistics(img[:, :, k][sel]) for k, c in enumerate(names)})
