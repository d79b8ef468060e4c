"""What a user reads off a camera model: focal length on the axis, angle per pixel, distortion at
the corners, projection uncertainty at given pixels. Each quantity is a small named function of
a stored :class:`~camchar.calib.model.CameraModel` (or of the stored uncertainty map), so every
number on the report's camera card can be traced to ``calibration.json``.

Definitions
-----------
* The axis pinhole: the pinhole camera with the model's projection and first derivative on the
  optical axis (focal lengths ``f = d pixel / d (x/z)`` at ``x = y = 0``).
* Angle per pixel (instantaneous field of view) at pixel ``p``: the angle between the rays of
  ``p`` and of the neighbouring pixel one step towards the image centre, horizontally and
  vertically (at the centre: the pixel to the right and the one below, as
  ``camchar led choose --camera-model`` computes its ``ifov_rad``).
* Distortion at a corner: the distance between the corner pixel and where the axis pinhole
  images the corner's ray, in pixels, and as a percentage of the pinhole's radius,
  ``100 (r_model - r_pinhole) / r_pinhole`` (negative: barrel), following the radial
  distortion percentage of ISO 9039:2008 / ISO 17850:2015.

References
----------
- ISO 17850:2015 Photography - Digital cameras - Geometric distortion (GD) measurements.
- Kogan, D. mrcal, "Projection uncertainty" (https://mrcal.secretsauce.net/uncertainty.html).

Examples
--------
>>> from camchar.calib import PinholeBrown
>>> cam = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=319.5, cy=239.5)
>>> f, c = axis_pinhole(cam)
>>> [round(float(v), 3) for v in (*f, *c)]
[500.0, 500.0, 319.5, 239.5]
>>> round(float(angle_per_pixel_rad(cam, [[319.5, 239.5]])[0, 0]) * 1e3, 4)  # 1/f rad
2.0
>>> px, pct = corner_distortion(cam)
>>> float(abs(px).max()) < 1e-6 and float(abs(pct).max()) < 1e-6
True
"""

from __future__ import annotations

import numpy as np

__all__ = ["axis_pinhole", "centre_pixel", "corner_pixels", "angle_per_pixel_rad", "corner_distortion",
           "uncertainty_at"]


def axis_pinhole(model) -> tuple[np.ndarray, np.ndarray]:
    """Focal lengths ``(fx, fy)`` (px) and image ``(cx, cy)`` of the optical axis: the axis pinhole."""
    c = model.project(np.array([[0.0, 0.0, 1.0]]))[0]
    e = 1e-4
    px = model.project(np.array([[e, 0.0, 1.0], [0.0, e, 1.0], [-e, 0.0, 1.0], [0.0, -e, 1.0]]))
    f = np.array([(px[0, 0] - px[2, 0]) / (2 * e), (px[1, 1] - px[3, 1]) / (2 * e)])
    return f, c


def centre_pixel(image_size) -> np.ndarray:
    """``(2,)`` the image centre ``((w - 1) / 2, (h - 1) / 2)`` in pixel-centre coordinates."""
    w, h = image_size
    return np.array([(w - 1) / 2, (h - 1) / 2])


def corner_pixels(image_size) -> np.ndarray:
    """``(4, 2)`` centres of the corner pixels: top-left, top-right, bottom-left, bottom-right."""
    w, h = image_size
    return np.array([[0.0, 0.0], [w - 1.0, 0.0], [0.0, h - 1.0], [w - 1.0, h - 1.0]])


def _angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a = a / np.linalg.norm(a, axis=1, keepdims=True)
    b = b / np.linalg.norm(b, axis=1, keepdims=True)
    return np.arccos(np.clip(np.sum(a * b, axis=1), -1.0, 1.0))


def angle_per_pixel_rad(model, pixels) -> np.ndarray:
    """``(N, 2)`` horizontal and vertical angle per pixel (rad) at ``pixels`` (N, 2).

    The step to the neighbouring pixel points towards the image centre (to the right and down at
    the centre itself), so corner pixels are measured inside the image.
    """
    p = np.asarray(pixels, float).reshape(-1, 2)
    c = centre_pixel(model.image_size)
    step = np.where(p <= c + 1e-9, 1.0, -1.0)
    r0 = model.unproject(p)
    rx = model.unproject(p + np.column_stack([step[:, 0], np.zeros(len(p))]))
    ry = model.unproject(p + np.column_stack([np.zeros(len(p)), step[:, 1]]))
    return np.column_stack([_angle(r0, rx), _angle(r0, ry)])


def corner_distortion(model) -> tuple[np.ndarray, np.ndarray]:
    """Distortion at the four corner pixels: ``(4,)`` signed px and ``(4,)`` percent (see module notes).

    Signed: negative when the model images the corner's ray nearer the axis than the axis pinhole
    (barrel). NaN where the ray is at or beyond 90 degrees from the axis (no pinhole image).
    """
    f, c = axis_pinhole(model)
    q = corner_pixels(model.image_size)
    rays = model.unproject(q)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(rays[:, 2] > 1e-9, rays[:, 2], np.nan)
        pin = np.column_stack([f[0] * rays[:, 0] / z + c[0], f[1] * rays[:, 1] / z + c[1]])
        r_model = np.linalg.norm(q - c, axis=1)
        r_pin = np.linalg.norm(pin - c, axis=1)
        return r_model - r_pin, 100.0 * (r_model - r_pin) / r_pin


def uncertainty_at(grid_px: np.ndarray, stdev_px: np.ndarray, pixels) -> np.ndarray:
    """``(N,)`` the stored projection uncertainty at the grid point nearest each of ``pixels``.

    Examples
    --------
    >>> g = np.array([[0.0, 0.0], [10.0, 0.0]]); s = np.array([0.1, 0.3])
    >>> uncertainty_at(g, s, [[9.0, 1.0], [1.0, 0.0]]).tolist()
    [0.3, 0.1]
    """
    g = np.asarray(grid_px, float).reshape(-1, 2)
    p = np.asarray(pixels, float).reshape(-1, 2)
    k = np.argmin(np.linalg.norm(g[None, :, :] - p[:, None, :], axis=2), axis=1)
    return np.asarray(stdev_px, float)[k]
