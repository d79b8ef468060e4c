"""Exact radially symmetric lens projections outside the Brown / rational pinhole family.

The classical fisheye projections map the angle ``theta`` of a ray to the optical axis to a
radius on the image, ``r = f g(theta)``, the ray's azimuth being kept::

    perspective (rectilinear)  g = tan(theta)                 (theta < 90 deg)
    equidistant                g = theta
    stereographic              g = 2 tan(theta / 2)           (theta < 180 deg)
    equisolid angle            g = 2 sin(theta / 2)           (theta <= 180 deg)
    orthographic               g = sin(theta)                 (theta <= 90 deg)
    Kannala-Brandt             g = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8)

One function per projection (``g`` and its inverse, over arrays), the registry
:data:`PROJECTIONS` (name -> :class:`Projection`), and :class:`RadialLens`, a
:class:`camchar.calib.model.CameraModel` that images through any of them with
``pixel = (fx g cos(phi) + cx, fy g sin(phi) + cy)``. A lens may have an *image circle*: its
field stops at ``field_deg`` (full angle, e.g. 185), rays beyond it are not imaged and pixels
outside the circle see nothing (``unproject`` gives NaN), as on a circular fisheye. Rays beyond
90 degrees from the axis (``z < 0``) are imaged when the field allows.

SYNOPSIS
--------
>>> import numpy as np
>>> lens = RadialLens((1024, 768), "equidistant", fx=229.0, fy=229.0, cx=511.5, cy=383.5, field_deg=185.0)
>>> ray = np.array([np.sin(np.radians(91.0)), 0.0, np.cos(np.radians(91.0))])   # behind the image plane
>>> px = lens.project(ray)
>>> round(float(px[0] - 511.5), 3), round(229.0 * float(np.radians(91.0)), 3)
(363.709, 363.709)
>>> bool(np.allclose(lens.unproject(px), ray))
True
>>> bool(np.isnan(lens.unproject(np.array([0.0, 0.0]))).all())   # a frame corner: outside the circle
True

References
----------
- Kannala, J. and Brandt, S. S. (2006). A generic camera model and calibration method for
  conventional, wide-angle, and fish-eye lenses. IEEE TPAMI 28(8), 1335-1340 (eqs. 1-6: the
  perspective, stereographic, equidistant, equisolid and orthographic projections, and the
  polynomial ``theta (1 + k1 theta^2 + ...)`` of the generic model).
- Miyamoto, K. (1964). Fish eye lens. JOSA 54(8), 1060-1061.
- Ray, S. F. (2002). Applied Photographic Optics, 3rd ed., ch. 66 (fisheye projections).
"""

from __future__ import annotations

from dataclasses import dataclass
from collections.abc import Callable
from typing import Any

import numpy as np

from camchar.calib.model import CameraModel, register_model
from camchar.errors import InputError

__all__ = [
    "Projection", "PROJECTIONS", "RadialLens",
    "perspective", "perspective_inverse", "equidistant", "equidistant_inverse",
    "stereographic", "stereographic_inverse", "equisolid", "equisolid_inverse",
    "orthographic", "orthographic_inverse", "kannala_brandt", "kannala_brandt_inverse",
]


# --- the projections: normalised radius g(theta) and theta(g) ---------------------------------
def perspective(theta_rad, k=()):
    """Rectilinear (pinhole) projection ``g = tan(theta)``.

    References
    ----------
    - Kannala and Brandt (2006), eq. (1).

    Examples
    --------
    >>> round(float(perspective(np.radians(45.0))), 12)
    1.0
    """
    return np.tan(theta_rad)


def perspective_inverse(radius, k=()):
    """``theta = atan(g)``.

    Examples
    --------
    >>> round(float(np.degrees(perspective_inverse(1.0))), 9)
    45.0
    """
    return np.arctan(radius)


def equidistant(theta_rad, k=()):
    """Equidistant (equi-angular, "f-theta") projection ``g = theta``.

    References
    ----------
    - Kannala and Brandt (2006), eq. (3).

    Examples
    --------
    >>> float(equidistant(0.5))
    0.5
    """
    return np.asarray(theta_rad, dtype=float) * 1.0


def equidistant_inverse(radius, k=()):
    """``theta = g``.

    Examples
    --------
    >>> float(equidistant_inverse(0.5))
    0.5
    """
    return np.asarray(radius, dtype=float) * 1.0


def stereographic(theta_rad, k=()):
    """Stereographic (conformal) projection ``g = 2 tan(theta / 2)``.

    References
    ----------
    - Kannala and Brandt (2006), eq. (2).

    Examples
    --------
    >>> round(float(stereographic(np.radians(90.0))), 12)   # the horizon at twice the focal length
    2.0
    """
    return 2.0 * np.tan(np.asarray(theta_rad, dtype=float) / 2.0)


def stereographic_inverse(radius, k=()):
    """``theta = 2 atan(g / 2)``.

    Examples
    --------
    >>> round(float(np.degrees(stereographic_inverse(2.0))), 9)
    90.0
    """
    return 2.0 * np.arctan(np.asarray(radius, dtype=float) / 2.0)


def equisolid(theta_rad, k=()):
    """Equisolid-angle (equal-area) projection ``g = 2 sin(theta / 2)``.

    References
    ----------
    - Kannala and Brandt (2006), eq. (4).

    Examples
    --------
    >>> round(float(equisolid(np.radians(180.0))), 12)
    2.0
    """
    return 2.0 * np.sin(np.asarray(theta_rad, dtype=float) / 2.0)


def equisolid_inverse(radius, k=()):
    """``theta = 2 asin(g / 2)`` (NaN for ``g > 2``).

    Examples
    --------
    >>> round(float(np.degrees(equisolid_inverse(np.sqrt(2.0)))), 9)
    90.0
    """
    with np.errstate(invalid="ignore"):
        return 2.0 * np.arcsin(np.asarray(radius, dtype=float) / 2.0)


def orthographic(theta_rad, k=()):
    """Orthographic projection ``g = sin(theta)``.

    References
    ----------
    - Kannala and Brandt (2006), eq. (5).

    Examples
    --------
    >>> round(float(orthographic(np.radians(30.0))), 12)
    0.5
    """
    return np.sin(theta_rad)


def orthographic_inverse(radius, k=()):
    """``theta = asin(g)`` (NaN for ``g > 1``).

    Examples
    --------
    >>> round(float(np.degrees(orthographic_inverse(0.5))), 9)
    30.0
    """
    with np.errstate(invalid="ignore"):
        return np.arcsin(radius)


def kannala_brandt(theta_rad, k=(0.0, 0.0, 0.0, 0.0)):
    """Kannala-Brandt polynomial ``g = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8)``.

    With all ``k = 0`` it is the equidistant projection.

    References
    ----------
    - Kannala and Brandt (2006), eq. (6), with OpenCV's ``cv::fisheye`` parameterisation.

    Examples
    --------
    >>> t = np.radians(60.0)
    >>> bool(np.isclose(kannala_brandt(t, (0.1, 0.0, 0.0, 0.0)), t * (1 + 0.1 * t**2)))
    True
    """
    t = np.asarray(theta_rad, dtype=float)
    k = tuple(k) + (0.0,) * (4 - len(k))
    t2 = t * t
    return t * (1 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3]))))


def _kb_slope(t, k):
    t2 = t * t
    return 1 + t2 * (3 * k[0] + t2 * (5 * k[1] + t2 * (7 * k[2] + t2 * 9 * k[3])))


def kannala_brandt_inverse(radius, k=(0.0, 0.0, 0.0, 0.0), iters: int = 40):
    """``theta`` solving ``kannala_brandt(theta, k) = g`` by Newton's method from ``theta = g``.

    NaN where the iteration does not reach ``|residual| < 1e-12`` with ``0 <= theta <= pi``.

    Examples
    --------
    >>> k = (-0.04, 0.004, 0.0, 0.0)
    >>> round(float(kannala_brandt_inverse(kannala_brandt(1.2, k), k)), 12)
    1.2
    """
    g = np.asarray(radius, dtype=float)
    k = tuple(k) + (0.0,) * (4 - len(k))
    t = g.copy()
    for _ in range(iters):
        f = kannala_brandt(t, k) - g
        t = t - f / _kb_slope(t, k)
        if np.nanmax(np.abs(f), initial=0.0) < 1e-15:
            break
    with np.errstate(invalid="ignore"):
        bad = ~(np.abs(kannala_brandt(t, k) - g) < 1e-12) | (t < 0) | (t > np.pi)
    return np.where(bad, np.nan, t)


@dataclass(frozen=True)
class Projection:
    """One radial projection: ``forward(theta, k) -> g``, ``inverse(g, k) -> theta``,
    the number of coefficients ``k`` and the largest angle it can image (rad)."""

    forward: Callable
    inverse: Callable
    n_coeffs: int
    max_theta_rad: float
    reference: str


#: Registry of projections: name -> :class:`Projection`.
PROJECTIONS: dict[str, Projection] = {
    "perspective": Projection(perspective, perspective_inverse, 0, np.pi / 2, "Kannala and Brandt (2006), eq. 1"),
    "stereographic": Projection(stereographic, stereographic_inverse, 0, np.pi, "Kannala and Brandt (2006), eq. 2"),
    "equidistant": Projection(equidistant, equidistant_inverse, 0, np.pi, "Kannala and Brandt (2006), eq. 3"),
    "equisolid": Projection(equisolid, equisolid_inverse, 0, np.pi, "Kannala and Brandt (2006), eq. 4"),
    "orthographic": Projection(orthographic, orthographic_inverse, 0, np.pi / 2, "Kannala and Brandt (2006), eq. 5"),
    "kannala-brandt": Projection(kannala_brandt, kannala_brandt_inverse, 4, np.pi, "Kannala and Brandt (2006), eq. 6"),
}

_K_NAMES = ("k1", "k2", "k3", "k4")


@register_model
class RadialLens(CameraModel):
    """A central lens with a radially symmetric projection from :data:`PROJECTIONS`.

    Parameters
    ----------
    image_size : (int, int)
        ``(width, height)``.
    projection : str
        A key of :data:`PROJECTIONS`.
    fx, fy, cx, cy : float
        Focal lengths (px per unit of ``g``) and principal point (px).
    k : sequence of float, optional
        The projection's coefficients (``k1 .. k4`` for ``"kannala-brandt"``).
    field_deg : float, optional
        Full field angle of the lens (the image circle): rays more than ``field_deg / 2`` from
        the axis are not imaged. Default: all the projection can image (open at 180 degrees
        for the perspective and orthographic projections, at 360 for the others).

    Examples
    --------
    >>> lens = RadialLens((800, 600), "stereographic", fx=298.0, fy=298.0, cx=399.5, cy=299.5)
    >>> lens.param_names, lens.to_dict()["projection"]
    (('fx', 'fy', 'cx', 'cy'), 'stereographic')
    >>> from camchar.calib import model_from_dict
    >>> model_from_dict(lens.to_dict()) == lens
    True
    """

    name = "radial-lens"
    param_names: tuple[str, ...] = ()  # per instance: fx fy cx cy + the projection's k

    def __init__(self, image_size, projection: str, fx: float, fy: float, cx: float, cy: float, k=(),
                 field_deg: float | None = None, meta=None):
        if projection not in PROJECTIONS:
            raise InputError(f"unknown projection {projection!r}; known: {', '.join(PROJECTIONS)}")
        self.projection = str(projection)
        spec = PROJECTIONS[self.projection]
        k = [float(v) for v in k]
        if len(k) > spec.n_coeffs:
            raise InputError(f"the {projection} projection takes {spec.n_coeffs} coefficients, got {len(k)}")
        k += [0.0] * (spec.n_coeffs - len(k))
        self.param_names = ("fx", "fy", "cx", "cy") + _K_NAMES[: spec.n_coeffs]
        limit = spec.max_theta_rad
        if field_deg is not None:
            if not 0 < float(field_deg) <= 360:
                raise InputError(f"field_deg must be in (0, 360], got {field_deg}")
            limit = min(limit, np.radians(float(field_deg)) / 2)
        self.field_deg = None if field_deg is None else float(field_deg)
        self.max_theta_rad = float(limit)
        super().__init__(image_size, np.array([fx, fy, cx, cy, *k], dtype=float), meta)

    # --- geometry -----------------------------------------------------------------------
    def _g(self, theta, params):
        return PROJECTIONS[self.projection].forward(theta, tuple(params[4:]))

    def _project(self, points_cam, params):
        x, y, z = points_cam.T
        rho = np.hypot(x, y)
        theta = np.arctan2(rho, z)
        g = self._g(theta, params)
        with np.errstate(invalid="ignore", divide="ignore"):
            m = np.where(rho > 0, g / np.where(rho > 0, rho, 1.0), 0.0)
        out = np.stack([params[0] * m * x + params[2], params[1] * m * y + params[3]], axis=-1)
        out[~(theta <= self.max_theta_rad) | ~np.all(np.isfinite(points_cam), axis=1)] = np.nan
        return out

    def unproject(self, pixels):
        px = np.asarray(pixels, dtype=float)
        if px.shape[-1] != 2:
            raise InputError(f"pixels must have shape (..., 2), got {px.shape}")
        flat = px.reshape(-1, 2)
        p = self._p
        xd = (flat - p[2:4]) / p[:2]
        g = np.hypot(xd[:, 0], xd[:, 1])
        theta = PROJECTIONS[self.projection].inverse(g, tuple(p[4:]))
        with np.errstate(invalid="ignore", divide="ignore"):
            s = np.where(g > 0, np.sin(theta) / np.where(g > 0, g, 1.0), 1.0)
            rays = np.stack([xd[:, 0] * s, xd[:, 1] * s, np.cos(theta)], axis=-1)
            rays[~(theta <= self.max_theta_rad * (1 + 1e-12))] = np.nan  # the circle's own edge is imaged
        return rays.reshape(px.shape[:-1] + (3,))

    def image_circle_px(self) -> float | None:
        """Radius (px, along x) of the image circle, or None when the field has no stop.

        Examples
        --------
        >>> lens = RadialLens((1024, 768), "equidistant", fx=229.0, fy=229.0, cx=511.5, cy=383.5, field_deg=185.0)
        >>> round(lens.image_circle_px(), 3)
        369.704
        """
        if self.field_deg is None:
            return None
        return float(self._p[0] * self._g(np.array(self.max_theta_rad), self._p))

    def field_of_view_deg(self) -> dict[str, float]:
        """Horizontal, vertical and diagonal field of view (degrees), up to 360.

        For each line of :meth:`CameraModel.field_of_view_deg` (through the image centre to the
        outer edges of the edge or corner pixels) the angles of its two ends from the optical
        axis are added, each end being pulled in to the image circle when it lies outside.
        For a principal point at the image centre and a field under 180 degrees this is the
        angle between the two end rays (the base definition); unlike that angle it goes on
        growing past 180 degrees.

        Examples
        --------
        >>> lens = RadialLens((1024, 768), "equidistant", fx=229.0, fy=229.0, cx=511.5, cy=383.5, field_deg=185.0)
        >>> {k: round(v, 6) for k, v in lens.field_of_view_deg().items()}
        {'horizontal': 185.0, 'vertical': 185.0, 'diagonal': 185.0}
        """
        w, h = self.image_size
        cx, cy = (w - 1) / 2, (h - 1) / 2
        ends = {"horizontal": ([-0.5, cy], [w - 0.5, cy]), "vertical": ([cx, -0.5], [cx, h - 0.5]),
                "diagonal": ([-0.5, -0.5], [w - 0.5, h - 0.5])}
        return {k: float(np.degrees(self._end_theta(a) + self._end_theta(b))) for k, (a, b) in ends.items()}

    def _end_theta(self, pixel) -> float:
        ray = self.unproject(np.asarray(pixel, dtype=float))
        if np.all(np.isfinite(ray)):
            return float(np.arctan2(np.hypot(ray[0], ray[1]), ray[2]))
        return self.max_theta_rad  # beyond the image circle: the field ends at the circle

    # --- serialisation --------------------------------------------------------------------
    def _extra_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"projection": self.projection}
        if self.field_deg is not None:
            d["field_deg"] = self.field_deg
        return d

    @classmethod
    def _from_dict(cls, d):
        proj = d.get("projection")
        if proj not in PROJECTIONS:
            raise InputError(f"a radial-lens model needs a projection, one of {', '.join(PROJECTIONS)}; got {proj!r}")
        names = ("fx", "fy", "cx", "cy") + _K_NAMES[: PROJECTIONS[proj].n_coeffs]
        params = d.get("params", {})
        try:
            vals = [float(params[n]) for n in names] if isinstance(params, dict) else [float(v) for v in params]
        except KeyError as e:
            raise InputError(f"radial-lens model is missing parameter {e.args[0]!r}") from None
        if len(vals) != len(names):
            raise InputError(f"radial-lens {proj} takes {len(names)} parameters, got {len(vals)}")
        return cls(tuple(d["image_size"]), proj, *vals[:4], k=vals[4:], field_deg=d.get("field_deg"),
                   meta=d.get("meta"))

    def __repr__(self) -> str:
        ps = ", ".join(f"{n}={v:.6g}" for n, v in zip(self.param_names, self._p))
        field = "" if self.field_deg is None else f", field_deg={self.field_deg:g}"
        return f"RadialLens({self.image_size}, {self.projection!r}, {ps}{field})"
