"""Per-pixel features that could single out a red LED, and LED / background pixel sets.

Every feature takes ``(..., 3)`` RGB values scaled to [0, 1] by the white level (so a
threshold carries over between 8- and 16-bit images) and returns ``(...)`` values:

* ``brightness``         (R + G + B) / 3
* ``red_chromaticity``   r = R / (R + G + B)
* ``saturation``         HSV saturation (max - min) / max
* ``colour_difference``  (R - max(G, B)) / (R + G + B): positive only for reddish pixels

A region's LED pixels are its rectangle; its background is a ring around the rectangle's
centre (inner radius a little beyond the rectangle, so the LED's own blur is excluded),
without pixels of any other region.

Examples
--------
>>> import numpy as np
>>> px = np.array([[1.0, 0.5, 0.5], [0.5, 0.5, 0.5]])
>>> np.round(FEATURES["colour_difference"](px), 3).tolist()
[0.25, 0.0]
>>> np.round(FEATURES["red_chromaticity"](px), 4).tolist()
[0.5, 0.3333]
"""

from __future__ import annotations

import numpy as np

from camchar.colour.images import as_channels, white_level

__all__ = ["FEATURES", "feature_map", "scaled_rgb", "ring_mask", "rect_mask", "led_and_ring_pixels"]


def _brightness(rgb):
    return rgb.mean(axis=-1)


def _red_chromaticity(rgb):
    s = rgb.sum(axis=-1)
    return np.where(s > 0, rgb[..., 0] / np.where(s > 0, s, 1), 1 / 3)


def _saturation(rgb):
    mx, mn = rgb.max(axis=-1), rgb.min(axis=-1)
    return np.where(mx > 0, (mx - mn) / np.where(mx > 0, mx, 1), 0.0)


def _colour_difference(rgb):
    s = rgb.sum(axis=-1)
    d = rgb[..., 0] - np.maximum(rgb[..., 1], rgb[..., 2])
    return np.where(s > 0, d / np.where(s > 0, s, 1), 0.0)


#: Candidate LED features by name: (..., 3) scaled RGB -> (...) values.
FEATURES = {
    "brightness": _brightness,
    "red_chromaticity": _red_chromaticity,
    "saturation": _saturation,
    "colour_difference": _colour_difference,
}


def scaled_rgb(image: np.ndarray) -> np.ndarray:
    """``(M, N, 3)`` float RGB in [0, 1] (grey images repeated into three channels)."""
    img = as_channels(image)
    f = img.astype(float) / white_level(img.dtype)
    return np.repeat(f, 3, axis=2) if f.shape[2] == 1 else f


def feature_map(image: np.ndarray, feature: str) -> np.ndarray:
    """``(M, N)`` map of one feature over an image."""
    from camchar.registry import dispatch

    return dispatch(FEATURES, feature, "feature")(scaled_rgb(image))


def rect_mask(shape, rect) -> np.ndarray:
    """Boolean ``(M, N)`` mask of rectangle ``(x, y, w, h)``."""
    m = np.zeros(shape[:2], bool)
    x, y, w, h = (int(v) for v in rect)
    m[max(0, y):y + h, max(0, x):x + w] = True
    return m


def ring_mask(shape, rect, inner_gap_px: float = 3.0, width_px: float | None = None) -> np.ndarray:
    """Background ring around ``rect``: radii from half its diagonal + gap to that + width.

    The default width makes the ring's area several times the rectangle's (at least 6 px).
    """
    x, y, w, h = rect
    cx, cy = x + (w - 1) / 2.0, y + (h - 1) / 2.0
    r_in = 0.5 * np.hypot(w, h) + inner_gap_px
    r_out = r_in + (width_px if width_px is not None else max(6.0, 0.75 * r_in))
    rr, cc = np.ogrid[0:shape[0], 0:shape[1]]
    d2 = (rr - cy) ** 2 + (cc - cx) ** 2
    return (d2 >= r_in**2) & (d2 <= r_out**2)


def led_and_ring_pixels(image: np.ndarray, rect, others=(), inner_gap_px: float | None = None):
    """Scaled RGB of a region's pixels and of its background ring.

    Parameters
    ----------
    image : (M, N[, 3]) ndarray
    rect : (x, y, w, h)
    others : sequence of rects
        Other regions in the image, excluded from the ring (dilated by the same gap).
    inner_gap_px : float, optional
        Gap between rectangle and ring; default ``max(3, w / 2)`` to clear the LED's blur.

    Returns
    -------
    led : (K, 3) ndarray
    ring : (L, 3) ndarray
    """
    rgb = scaled_rgb(image)
    gap = max(3.0, rect[2] / 2.0) if inner_gap_px is None else inner_gap_px
    led_m = rect_mask(rgb.shape, rect)
    ring = ring_mask(rgb.shape, rect, gap)
    for o in others:
        g = int(np.ceil(gap))
        ring &= ~rect_mask(rgb.shape, (o[0] - g, o[1] - g, o[2] + 2 * g, o[3] + 2 * g))
    return rgb[led_m], rgb[ring]
