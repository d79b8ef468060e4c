"""Saturation and exposure diagnostics: how much of an LED is clipped, and what it does to hue.

Two clip measures per region and channel:

* ``saturated_fraction``: levels >= 250 on the 8-bit scale (one fixed threshold for every camera);
* ``clipped_fraction``: levels within ``margin`` of the image's own top level (see
  :func:`image_top_level`), because a camera behind an analogue video link clips at about
  235, not 255 -- the Eyecam's LEDs are clipped but never reach 250. (In an image with no
  clipping at all this counts the pixels near its brightest level; read it with
  ``top_level``.)

``all_clipped_fraction`` counts pixels clipped in *every* channel: those are recorded as
white whatever the LED's colour. The hue effect is shown by comparing the chromaticity of
the region (the LED core) with that of its unclipped rim -- the pixels around the core that
are bright (above a quarter of the way from background to top) but clipped in no channel. On a camera
with crosstalk, the rim keeps the LED's red while the core is white.

Examples
--------
>>> import numpy as np
>>> img = np.full((9, 9, 3), 30, np.uint8); img[3:6, 3:6] = 236; img[2, 3:6] = (220, 120, 110)
>>> d = saturation_diagnostics(img, (3, 3, 3, 3))
>>> d["all_clipped_fraction"], d["saturated_fraction"]["R"], d["rim"]["n"]
(1.0, 0.0, 3)
"""

from __future__ import annotations

import numpy as np

from camchar.colour.chromaticity import dominant_wavelength, rg_chromaticity
from camchar.colour.features import rect_mask, ring_mask, scaled_rgb
from camchar.colour.images import as_channels, channel_names, saturation_level, white_level

__all__ = ["image_top_level", "saturation_diagnostics", "colour_of_pixels"]


def image_top_level(image: np.ndarray, window_8bit: float = 12.0) -> float:
    """The image's effective clip level: the median of the pixels near its maximum.

    The maximum itself is a noise peak when noise is added after clipping (analogue video),
    so the level is the median of the per-pixel maximum channel over pixels within
    ``window_8bit`` levels of the image maximum.
    """
    img = as_channels(image)
    m = img.max(axis=2).astype(float)
    win = window_8bit * white_level(img.dtype) / 255.0
    return float(np.median(m[m >= m.max() - win]))


def colour_of_pixels(rgb_scaled: np.ndarray) -> dict:
    """Mean rg, CIE xy (sRGB assumed, decoded per pixel), dominant wavelength and purity."""
    if rgb_scaled.size == 0:
        return {"n": 0}
    mean = rgb_scaled.mean(axis=0)
    from camchar.colour.chromaticity import srgb_to_linear
    import colour

    lin = srgb_to_linear(rgb_scaled, 1.0).mean(axis=0)
    if lin.sum() <= 0:
        return {"n": int(len(rgb_scaled)), "rg": [1 / 3, 1 / 3]}
    from camchar.colour.chromaticity import _srgb_matrix

    xy = colour.XYZ_to_xy(lin @ _srgb_matrix().T)
    wl, pur = dominant_wavelength(xy)
    return {"n": int(len(rgb_scaled)), "mean_rgb_scaled": mean.tolist(), "rg": rg_chromaticity(mean).tolist(),
            "xy": [float(v) for v in xy], "dominant_nm": wl, "purity": pur}


def saturation_diagnostics(image: np.ndarray, rect, margin_8bit: float = 6.0, top_level: float | None = None) -> dict:
    """Clip fractions of a region and the colour of its core against its unclipped rim.

    Parameters
    ----------
    image : (M, N[, 3]) ndarray of uint8 or uint16
    rect : (x, y, w, h)
        The LED region.
    margin_8bit : float
        A level counts as clipped within this many 8-bit levels (scaled for 16-bit) of the top.
    top_level : float, optional
        The clip level; default :func:`image_top_level`.

    Returns
    -------
    dict
        ``top_level``, ``saturated_fraction`` and ``clipped_fraction`` per channel,
        ``all_clipped_fraction``, ``any_clipped_fraction``, ``core`` and ``rim`` colours.
    """
    img = as_channels(image)
    names = channel_names(img)
    wl = white_level(img.dtype)
    top = image_top_level(img) if top_level is None else float(top_level)
    margin = margin_8bit * wl / 255.0
    reg = rect_mask(img.shape, rect)
    px = img[reg].astype(float)
    clipped = px >= top - margin
    sat = px >= saturation_level(img.dtype)
    out = {
        "top_level": top,
        "saturated_fraction": {c: float(sat[:, k].mean()) for k, c in enumerate(names)},
        "clipped_fraction": {c: float(clipped[:, k].mean()) for k, c in enumerate(names)},
        "all_clipped_fraction": float(clipped.all(axis=1).mean()),
        "any_clipped_fraction": float(clipped.any(axis=1).mean()),
    }
    if len(names) == 3:
        rgb = scaled_rgb(img)
        bright = rgb.mean(axis=2)
        bg = float(np.median(bright))
        x, y, w, h = rect
        near = ring_mask(img.shape, rect, inner_gap_px=-0.5 * np.hypot(w, h), width_px=0.5 * np.hypot(w, h) + 4)
        unclipped = (img.astype(float) < top - margin).all(axis=2)
        rim = near & ~reg & unclipped & (bright > bg + 0.25 * (top / wl - bg))
        out["core"] = colour_of_pixels(rgb[reg])
        out["rim"] = colour_of_pixels(rgb[rim])
    return out
