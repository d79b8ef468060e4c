"""Hobbs' polynomial angle model (Mfitvid's image calibration).

The azimuth and inclination of the ray seen by a pixel are 2-D polynomials of the
*direction-corrected* pixel offsets from the image origin::

    u = col_sign * (col - origin_col)      # +1: azimuth grows to the right
    v = row_sign * (row - origin_row)      # -1: inclination grows upward (rows run down)
    azimuth     = sum_k a_k m_k(u, v)
    inclination = sum_k b_k m_k(u, v)

with monomials ordered by total degree, ``u, v, u^2, uv, v^2, u^3, u^2 v, u v^2, v^3, ...``
and no constant term (Mfitvid takes a[0] = 0). Order 1 is the study's "angle per pixel".

Angles relate to a camera-frame ray ``(x right, y down, z forward)`` by::

    azimuth = atan2(x, z),   inclination = atan2(-y, hypot(x, z))

References
----------
- Hobbs, S. E. (2003). Target position and trajectory measurements by videogrammetry.
  Cranfield College of Aeronautics Report 208 (AVI1 and Mfitvid).
- 2008 Cranfield University MSc thesis (College of Aeronautics): the example imagecal file (its
  layout; the order of the higher terms is inferred here, not documented).

Examples
--------
>>> import numpy as np
>>> cam = PolyAngle.first_order((768, 576), ifov_x_rad=2.2e-3, ifov_y_rad=2.3e-3)
>>> az, el = cam.angles(np.array([[393.5, 287.5], [383.5, 277.5]])).T
>>> np.round(az, 6).tolist(), np.round(el, 6).tolist()
([0.022, 0.0], [0.0, 0.023])
>>> bool(np.allclose(cam.project(cam.unproject([[500.0, 100.0]])), [[500.0, 100.0]]))
True
"""

from __future__ import annotations

from typing import Any

import numpy as np

from camchar.calib.model import CameraModel, register_model
from camchar.calib.newton import newton_2x2
from camchar.errors import InputError

__all__ = ["PolyAngle", "monomials", "monomial_exponents", "n_monomials", "rays_from_angles", "angles_from_rays",
           "angles_jacobian_from_rays"]


def n_monomials(order: int) -> int:
    """Number of non-constant monomials of total degree <= ``order`` in two variables."""
    return (order + 1) * (order + 2) // 2 - 1


def monomial_exponents(n_terms: int) -> np.ndarray:
    """``(n_terms, 2)`` exponents ``(i, j)`` of ``u^i v^j`` in Mfitvid's (inferred) order."""
    out = []
    d = 1
    while len(out) < n_terms:
        for j in range(d + 1):
            out.append((d - j, j))
        d += 1
    return np.array(out[:n_terms], dtype=int)


def monomials(uv: np.ndarray, exps: np.ndarray, deriv: bool = False):
    """The monomials ``u^i v^j`` ``(N, M)`` of offsets ``uv`` ``(N, 2)`` for exponents ``exps``
    ``(M, 2)`` (:func:`monomial_exponents`), and with ``deriv`` their ``u`` and ``v`` derivatives.

    Powers by repeated multiplication, not by broadcasting ``**`` over N x M.

    Examples
    --------
    >>> monomials(np.array([[2.0, 3.0]]), monomial_exponents(5)).tolist()
    [[2.0, 3.0, 4.0, 6.0, 9.0]]
    """
    n = uv.shape[0]
    d = int(exps.max()) if exps.size else 0
    # powers as rows (contiguous gathers), returned transposed: (N, M) views of (M, N) arrays
    up = np.empty((d + 1, n))
    vp = np.empty((d + 1, n))
    up[0] = vp[0] = 1.0
    u, v = np.ascontiguousarray(uv[:, 0]), np.ascontiguousarray(uv[:, 1])
    for k in range(1, d + 1):
        np.multiply(up[k - 1], u, out=up[k])
        np.multiply(vp[k - 1], v, out=vp[k])
    i, j = exps[:, 0], exps[:, 1]
    m = up[i] * vp[j]
    if not deriv:
        return m.T
    du = i[:, None] * up[np.maximum(i - 1, 0)] * vp[j]
    dv = j[:, None] * up[i] * vp[np.maximum(j - 1, 0)]
    return m.T, du.T, dv.T


def rays_from_angles(az: np.ndarray, el: np.ndarray) -> np.ndarray:
    """Unit camera-frame rays from azimuth and inclination (radians)."""
    ce = np.cos(el)
    return np.stack([ce * np.sin(az), -np.sin(el), ce * np.cos(az)], axis=-1)


def angles_from_rays(rays: np.ndarray) -> np.ndarray:
    """``(..., 2)`` azimuth and inclination (radians) of camera-frame rays."""
    x, y, z = rays[..., 0], rays[..., 1], rays[..., 2]
    return np.stack([np.arctan2(x, z), np.arctan2(-y, np.hypot(x, z))], axis=-1)


def angles_jacobian_from_rays(rays: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Azimuth and inclination ``(N, 2)`` of rays ``(N, 3)`` and their derivatives with respect
    to the ray ``(N, 2, 3)`` (the ray need not be a unit vector).

    Examples
    --------
    >>> r = np.array([[0.3, -0.2, 1.0]])
    >>> ang, d = angles_jacobian_from_rays(r)
    >>> h = 1e-7
    >>> fd = (angles_from_rays(r + [[h, 0, 0]]) - angles_from_rays(r - [[h, 0, 0]])) / (2 * h)
    >>> bool(np.allclose(d[:, :, 0], fd))
    True
    """
    x, y, z = np.asarray(rays, dtype=float).reshape(-1, 3).T
    rho2 = x * x + z * z
    rho = np.sqrt(rho2)
    r2 = rho2 + y * y
    d = np.zeros((x.size, 2, 3))
    d[:, 0, 0] = z / rho2
    d[:, 0, 2] = -x / rho2
    d[:, 1, 0] = y * x / (rho * r2)
    d[:, 1, 1] = -rho / r2
    d[:, 1, 2] = y * z / (rho * r2)
    return angles_from_rays(rays), d


@register_model
class PolyAngle(CameraModel):
    """Azimuth / inclination polynomial model of any order (see module docstring).

    Parameters
    ----------
    image_size : (int, int)
        ``(width, height)``.
    az_coeffs, el_coeffs : (M,) array_like
        Coefficients (rad per px^degree) in monomial order; both of the same length.
    origin : (float, float), optional
        ``(origin_col, origin_row)``; default the image centre ``((w-1)/2, (h-1)/2)``.
    col_sign, row_sign : {+1, -1}
        Direction correction (AVI1's question); GIMP-style pixel coordinates use +1, -1.
    """

    name = "poly"
    param_names: tuple[str, ...] = ()  # set per instance (depends on the number of terms)
    residual_kind = "angle"  # fitted to ray angles, as Mfitvid fits its polynomials

    def __init__(self, image_size, az_coeffs, el_coeffs, origin=None, col_sign=1, row_sign=-1, meta=None):
        a = np.asarray(az_coeffs, dtype=float).ravel()
        b = np.asarray(el_coeffs, dtype=float).ravel()
        if a.size != b.size or a.size == 0:
            raise InputError(f"azimuth and inclination need the same, non-zero number of terms ({a.size} vs {b.size})")
        w, h = image_size
        self.origin = (float((w - 1) / 2), float((h - 1) / 2)) if origin is None else tuple(float(o) for o in origin)
        if col_sign not in (1, -1) or row_sign not in (1, -1):
            raise InputError("col_sign and row_sign must be +1 or -1")
        self.col_sign, self.row_sign = int(col_sign), int(row_sign)
        self.exponents = monomial_exponents(a.size)
        self.param_names = tuple(f"az_{i}{j}" for i, j in self.exponents) + tuple(
            f"el_{i}{j}" for i, j in self.exponents
        )
        super().__init__(image_size, np.concatenate([a, b]), meta)

    @classmethod
    def first_order(cls, image_size, ifov_x_rad: float, ifov_y_rad: float, **kw) -> "PolyAngle":
        """The study's "angle per pixel" model: azimuth = ifov_x * u, inclination = ifov_y * v."""
        return cls(image_size, [ifov_x_rad, 0.0], [0.0, ifov_y_rad], **kw)

    @property
    def n_terms(self) -> int:
        return self.exponents.shape[0]

    @property
    def order(self) -> int:
        return int(self.exponents.sum(axis=1).max())

    @property
    def az_coeffs(self) -> np.ndarray:
        return self._p[: self.n_terms]

    @property
    def el_coeffs(self) -> np.ndarray:
        return self._p[self.n_terms :]

    # --- pixel <-> offsets --------------------------------------------------------------
    def central_ifov(self) -> tuple[float, np.ndarray]:
        """The angle per pixel at the origin, the mean of the azimuth's ``u`` and the
        inclination's ``v`` coefficients (rad/px), and its gradient by the parameters ``(P,)``:
        the unit of the angle residuals that fit the model (see :mod:`camchar.calib.bundle`).

        Examples
        --------
        >>> PolyAngle.first_order((640, 480), 1e-3, 2e-3).central_ifov()[0]
        0.0015
        """
        n = self.n_terms
        a, b = self._p[0], self._p[n + 1]
        grad = np.zeros(self._p.size)
        grad[0], grad[n + 1] = 0.5 * np.sign(a), 0.5 * np.sign(b)
        return float(0.5 * (abs(a) + abs(b))), grad

    def offsets(self, pixels: np.ndarray) -> np.ndarray:
        """Direction-corrected offsets ``(u, v)`` of pixels from the origin."""
        px = np.asarray(pixels, dtype=float)
        return np.stack(
            [self.col_sign * (px[..., 0] - self.origin[0]), self.row_sign * (px[..., 1] - self.origin[1])], axis=-1
        )

    def pixels_from_offsets(self, uv: np.ndarray) -> np.ndarray:
        uv = np.asarray(uv, dtype=float)
        return np.stack([self.origin[0] + self.col_sign * uv[..., 0], self.origin[1] + self.row_sign * uv[..., 1]], -1)

    def angles(self, pixels: np.ndarray, params: np.ndarray | None = None) -> np.ndarray:
        """``(..., 2)`` azimuth and inclination (rad) of pixels."""
        p = self._p if params is None else params
        px = np.asarray(pixels, dtype=float)
        uv = self.offsets(px.reshape(-1, 2))
        m = monomials(uv, self.exponents)
        n = self.n_terms
        return np.stack([m @ p[:n], m @ p[n:]], axis=-1).reshape(px.shape[:-1] + (2,))

    def angles_jacobian(self, pixels: np.ndarray, pixel_jacobian: bool = True, row_scale: np.ndarray | None = None,
                        param_jacobian: bool = True):
        """Angles ``(N, 2)``, d angles / d pixel ``(N, 2, 2)`` (None when not ``pixel_jacobian``)
        and d angles / d params ``(N, 2, P)`` (None when not ``param_jacobian``), its rows times
        ``row_scale`` ``(N, 2)`` when given (a fit's residual weights, applied as the block is
        built)."""
        px = np.asarray(pixels, dtype=float).reshape(-1, 2)
        uv = self.offsets(px)
        n = self.n_terms
        a, b = self._p[:n], self._p[n:]
        d_px = None
        if pixel_jacobian:
            m, du, dv = monomials(uv, self.exponents, deriv=True)
            d_px = np.empty((px.shape[0], 2, 2))
            d_px[:, 0, 0] = (du @ a) * self.col_sign
            d_px[:, 0, 1] = (dv @ a) * self.row_sign
            d_px[:, 1, 0] = (du @ b) * self.col_sign
            d_px[:, 1, 1] = (dv @ b) * self.row_sign
        else:
            m = monomials(uv, self.exponents)
        ang = np.stack([m @ a, m @ b], axis=-1)
        if not param_jacobian:
            return ang, d_px, None
        d_par = np.zeros((px.shape[0], 2, 2 * n))
        if row_scale is None:
            d_par[:, 0, :n] = m
            d_par[:, 1, n:] = m
        else:
            np.multiply(m, row_scale[:, 0, None], out=d_par[:, 0, :n])
            np.multiply(m, row_scale[:, 1, None], out=d_par[:, 1, n:])
        return ang, d_px, d_par

    # --- camera interface ---------------------------------------------------------------
    def unproject(self, pixels):
        return rays_from_angles(*np.moveaxis(self.angles(pixels), -1, 0))

    def _project(self, points_cam, params):
        target = angles_from_rays(points_cam)
        model = self if params is self._p else self.with_params(params)
        # Start from the first-order inverse, then Newton on the 2x2 system.
        n = model.n_terms
        J0 = np.array([[model._p[0], model._p[1]], [model._p[n], model._p[n + 1]]])
        try:
            uv = np.linalg.solve(J0, target.T).T
        except np.linalg.LinAlgError:
            return np.full((points_cam.shape[0], 2), np.nan)
        px = newton_2x2(lambda q: model.angles_jacobian(q, param_jacobian=False)[:2], model.pixels_from_offsets(uv),
                        target, 1e-13, 40)
        ang = model.angles(px)
        bad = ~np.all(np.abs(ang - target) < 1e-9, axis=1) | ~(points_cam[:, 2] > -np.inf)
        px[bad] = np.nan
        return px

    def project_jacobian(self, points_cam):
        """Analytic via the implicit function theorem: d px = J_px^-1 (d target - J_par d p)."""
        pts = np.asarray(points_cam, dtype=float).reshape(-1, 3)
        px = self._project(pts, self._p)
        ang, d_px, d_par = self.angles_jacobian(px)
        inv = np.linalg.inv(d_px)
        _, d_t = angles_jacobian_from_rays(pts)
        d_pts = np.einsum("nij,njk->nik", inv, d_t)
        d_params = -np.einsum("nij,njk->nik", inv, d_par)
        return px, d_pts, d_params

    def _extra_dict(self) -> dict[str, Any]:
        return {
            "origin": list(self.origin),
            "col_sign": self.col_sign,
            "row_sign": self.row_sign,
            "n_terms": self.n_terms,
        }

    @classmethod
    def _from_dict(cls, d):
        params = d["params"]
        n = int(d.get("n_terms", len(params) // 2))
        ex = monomial_exponents(n)
        if isinstance(params, dict):
            try:
                a = [params[f"az_{i}{j}"] for i, j in ex]
                b = [params[f"el_{i}{j}"] for i, j in ex]
            except KeyError as e:
                raise InputError(f"poly model is missing parameter {e.args[0]!r}") from None
        else:
            a, b = params[:n], params[n:]
        return cls(
            tuple(d["image_size"]), a, b, origin=d.get("origin"),
            col_sign=d.get("col_sign", 1), row_sign=d.get("row_sign", -1), meta=d.get("meta"),
        )

    def with_params(self, params):
        new = super().with_params(params)
        return new

