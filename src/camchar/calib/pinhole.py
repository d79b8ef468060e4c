"""Pinhole camera with Brown-Conrady radial and tangential distortion.

This is the lens model of Heikkilä and Silvén (1997) (``k1, k2, p1, p2``), of OpenCV's
``calibrateCamera`` with 5 coefficients (``k3`` added) and, with the rational denominator
``k4, k5, k6``, OpenCV's 8-coefficient ``CALIB_RATIONAL_MODEL``.

References
----------
- Heikkilä, J. and Silvén, O. (1997). A four-step camera calibration procedure with implicit
  image correction. CVPR 1997, 1106-1112.
- Brown, D. C. (1971). Close-range camera calibration. Photogrammetric Engineering 37(8).
- OpenCV, "Camera Calibration and 3D Reconstruction" (calib3d), distortion model.

Examples
--------
>>> import numpy as np
>>> cam = PinholeBrown((768, 576), fx=400.0, fy=400.0, cx=383.5, cy=287.5, k1=-0.3, k2=0.1)
>>> cam.project(np.array([0.0, 0.0, 1.0])).round(3).tolist()
[383.5, 287.5]
>>> np.round(cam.project(np.array([0.2, 0.0, 1.0])), 3).tolist()
[462.553, 287.5]
"""

from __future__ import annotations

import numpy as np

from camchar.calib.model import CameraModel, register_model
from camchar.calib.newton import newton_2x2

__all__ = ["PinholeBrown", "OpenCVRational", "OpenCVIntrinsics", "distort_normalised"]

_INTR = ("fx", "fy", "cx", "cy")


def distort_normalised(xy: np.ndarray, k: np.ndarray, rational: bool = True, jacobians: bool = True
                       ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """Apply Brown / OpenCV-rational distortion to normalised coordinates.

    Parameters
    ----------
    xy : (N, 2) ndarray
        Undistorted normalised coordinates ``(X/Z, Y/Z)``.
    k : (8,) ndarray
        ``k1, k2, p1, p2, k3, k4, k5, k6`` (OpenCV order; zeros for an unused term).
    rational : bool
        ``False`` for a model without the denominator (``k4 = k5 = k6 = 0``): the derivatives
        by ``k4, k5, k6`` are not computed and their ``d_k`` columns are zero (with any of them
        non-zero they are computed all the same).
    jacobians : bool
        ``False``: only ``xyd`` (``d_xy`` and ``d_k`` are None), for projecting alone (half
        the time).

    Returns
    -------
    xyd : (N, 2) ndarray
        Distorted normalised coordinates.
    d_xy : (N, 2, 2) ndarray
        Jacobian of ``xyd`` with respect to ``xy``.
    d_k : (N, 2, 8) ndarray
        Jacobian of ``xyd`` with respect to ``k``.
    """
    k1, k2, p1, p2, k3, k4, k5, k6 = k
    rational = rational or bool(k4 or k5 or k6)
    x, y = xy[:, 0], xy[:, 1]
    r2 = x * x + y * y
    r4 = r2 * r2
    r6 = r4 * r2
    num = 1 + k1 * r2 + k2 * r4 + k3 * r6
    den = 1 + k4 * r2 + k5 * r4 + k6 * r6 if rational else None
    rad = num / den if rational else num
    xy2 = 2 * x * y
    xd = x * rad + p1 * xy2 + p2 * (r2 + 2 * x * x)
    yd = y * rad + p1 * (r2 + 2 * y * y) + p2 * xy2
    if not jacobians:
        return np.stack([xd, yd], axis=-1), None, None
    dnum = k1 + 2 * k2 * r2 + 3 * k3 * r4
    drad = (dnum * den - num * (k4 + 2 * k5 * r2 + 3 * k6 * r4)) / den**2 if rational else dnum
    n = x.shape[0]
    d_xy = np.empty((n, 2, 2))
    d_xy[:, 0, 0] = rad + 2 * x * x * drad + 2 * p1 * y + 6 * p2 * x
    d_xy[:, 0, 1] = xy2 * drad + 2 * p1 * x + 2 * p2 * y
    d_xy[:, 1, 0] = d_xy[:, 0, 1]
    d_xy[:, 1, 1] = rad + 2 * y * y * drad + 6 * p1 * y + 2 * p2 * x
    d_k = np.zeros((n, 2, 8))
    xo, yo = (x / den, y / den) if rational else (x, y)
    for col, rp in ((0, r2), (1, r4), (4, r6)):
        d_k[:, 0, col] = xo * rp
        d_k[:, 1, col] = yo * rp
    if rational:
        q = num / den**2
        for col, rp in ((5, r2), (6, r4), (7, r6)):
            d_k[:, 0, col] = -x * q * rp
            d_k[:, 1, col] = -y * q * rp
    d_k[:, 0, 2] = xy2
    d_k[:, 1, 2] = r2 + 2 * y * y
    d_k[:, 0, 3] = r2 + 2 * x * x
    d_k[:, 1, 3] = xy2
    return np.stack([xd, yd], axis=-1), d_xy, d_k


class OpenCVIntrinsics:
    """``K`` and distortion coefficients of models whose parameters are OpenCV's
    ``fx, fy, cx, cy`` followed by the distortion coefficients in OpenCV order."""

    @property
    def camera_matrix(self) -> np.ndarray:
        """3x3 intrinsic matrix ``K``."""
        fx, fy, cx, cy = self._p[:4]
        return np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1.0]])

    @property
    def dist_coeffs(self) -> np.ndarray:
        """Distortion coefficients in OpenCV order, as many as the model has."""
        return np.array(self._p[4:], dtype=float)


class _BrownFamily(OpenCVIntrinsics, CameraModel):
    """Shared code of the Brown-distortion pinhole models; ``_dist_index`` maps to k[8]."""

    _dist_index: tuple[int, ...] = ()
    _rational = False  # has the k4..k6 denominator (their derivatives are needed)

    def __init__(self, image_size, fx, fy, cx, cy, meta=None, **dist):
        names = self.param_names[4:]
        unknown = set(dist) - set(names)
        if unknown:
            raise TypeError(f"{self.name} has no parameters {sorted(unknown)}")
        p = [fx, fy, cx, cy] + [float(dist.get(n, 0.0)) for n in names]
        super().__init__(image_size, np.array(p, dtype=float), meta)

    def _k8(self, params):
        k = np.zeros(8)
        k[list(self._dist_index)] = params[4:]
        return k

    def _project(self, points_cam, params):
        z = points_cam[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            xy = points_cam[:, :2] / z[:, None]
        xyd, _, _ = distort_normalised(xy, self._k8(params), self._rational, jacobians=False)
        out = xyd * params[None, :2] + params[None, 2:4]
        out[~(z > 0)] = np.nan
        return out

    def project_jacobian(self, points_cam):
        pts = np.asarray(points_cam, dtype=float).reshape(-1, 3)
        p = self._p
        X, Y, Z = pts.T
        with np.errstate(divide="ignore", invalid="ignore"):
            iz = 1 / Z
            xy = pts[:, :2] * iz[:, None]
            xyd, dxy, dk = distort_normalised(xy, self._k8(p), rational=self._rational)
            f = p[:2]
            px = xyd * f + p[2:4]
            n = pts.shape[0]
            # d xy / d P = [[1/Z, 0, -x/Z], [0, 1/Z, -y/Z]], chained with d xyd / d xy and f
            fd = f[None, :, None] * dxy * iz[:, None, None]
            d_pts = np.empty((n, 2, 3))
            d_pts[:, :, :2] = fd
            d_pts[:, :, 2] = -(fd[:, :, 0] * xy[:, 0, None] + fd[:, :, 1] * xy[:, 1, None])
        d_par = np.zeros((n, 2, p.size))
        d_par[:, 0, 0] = xyd[:, 0]
        d_par[:, 1, 1] = xyd[:, 1]
        d_par[:, 0, 2] = 1.0
        d_par[:, 1, 3] = 1.0
        d_par[:, :, 4:] = f[None, :, None] * dk[:, :, list(self._dist_index)]
        bad = ~(Z > 0)
        px[bad] = np.nan
        return px, d_pts, d_par

    def unproject(self, pixels):
        px = np.asarray(pixels, dtype=float)
        flat = px.reshape(-1, 2)
        p = self._p
        target = (flat - p[2:4]) / p[:2]
        k = self._k8(p)
        xy = newton_2x2(lambda q: distort_normalised(q, k, self._rational)[:2], target, target, 1e-14, 50)
        xyd, _, _ = distort_normalised(xy, k, self._rational, jacobians=False)
        bad = ~np.all(np.abs(xyd - target) < 1e-9, axis=1)
        rays = np.concatenate([xy, np.ones((xy.shape[0], 1))], axis=1)
        rays /= np.linalg.norm(rays, axis=1, keepdims=True)
        rays[bad] = np.nan
        return rays.reshape(px.shape[:-1] + (3,))


@register_model
class PinholeBrown(_BrownFamily):
    """Pinhole + Brown distortion ``k1, k2, p1, p2, k3`` (OpenCV's 5-coefficient model).

    With ``k3 = 0`` it is the model of Heikkilä and Silvén (1997).
    """

    name = "pinhole-brown"
    param_names = _INTR + ("k1", "k2", "p1", "p2", "k3")
    _dist_index = (0, 1, 2, 3, 4)


@register_model
class OpenCVRational(_BrownFamily):
    """OpenCV's rational model: ``k1, k2, p1, p2, k3, k4, k5, k6`` (``CALIB_RATIONAL_MODEL``)."""

    name = "opencv-rational"
    param_names = _INTR + ("k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6")
    _dist_index = (0, 1, 2, 3, 4, 5, 6, 7)
    _rational = True
