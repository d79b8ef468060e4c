"""OpenCV's fisheye lens model (Kannala-Brandt, equidistant base) as a camchar camera model.

A ray at angle ``theta`` from the optical axis lands at distorted radius
``theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8)`` on the normalised
plane, in the ray's azimuthal direction; pixels are ``f * (x', y') + c``. ``theta`` is computed
as ``atan2(hypot(x, y), z)`` so rays beyond 90 degrees project too (OpenCV's ``atan(r)`` is the
same for ``z > 0``). No skew (OpenCV's ``alpha = 0``).

References
----------
- Kannala, J. and Brandt, S. S. (2006). A generic camera model and calibration method for
  conventional, wide-angle, and fish-eye lenses. IEEE TPAMI 28(8), 1335-1340.
- OpenCV, ``cv::fisheye`` module documentation (calib3d), projection model.

Examples
--------
>>> import numpy as np
>>> cam = OpenCVFisheye((1000, 750), fx=300.0, fy=300.0, cx=500.0, cy=375.0, k1=0.02)
>>> theta = np.radians(30.0)
>>> px = cam.project(np.array([np.sin(theta), 0.0, np.cos(theta)]))
>>> bool(abs(float(px[0] - 500.0) - 300.0 * theta * (1 + 0.02 * theta**2)) < 1e-9)
True
>>> bool(np.allclose(cam.unproject(px), [np.sin(theta), 0.0, np.cos(theta)]))
True
"""

from __future__ import annotations

import numpy as np

from camchar.calib.model import CameraModel, register_model
from camchar.calib.pinhole import OpenCVIntrinsics

__all__ = ["OpenCVFisheye", "fit_fisheye"]


@register_model
class OpenCVFisheye(OpenCVIntrinsics, CameraModel):
    """OpenCV fisheye / Kannala-Brandt equidistant model: ``fx fy cx cy k1 k2 k3 k4``."""

    name = "opencv-fisheye"
    param_names = ("fx", "fy", "cx", "cy", "k1", "k2", "k3", "k4")

    def __init__(self, image_size, fx, fy, cx, cy, k1=0.0, k2=0.0, k3=0.0, k4=0.0, meta=None):
        super().__init__(image_size, np.array([fx, fy, cx, cy, k1, k2, k3, k4], dtype=float), meta)

    @staticmethod
    def _parts(pts, p):
        x, y, z = pts.T
        rho = np.maximum(np.hypot(x, y), 1e-12)
        th = np.arctan2(rho, z)
        k = p[4:8]
        t2 = th * th
        poly = 1 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3])))
        thd = th * poly
        return x, y, z, rho, th, thd

    def _project(self, points_cam, params):
        x, y, z, rho, th, thd = self._parts(points_cam, params)
        m = thd / rho
        out = np.stack([params[0] * m * x + params[2], params[1] * m * y + params[3]], axis=-1)
        out[~np.all(np.isfinite(points_cam), axis=1)] = np.nan
        return out

    def project_jacobian(self, points_cam):
        pts = np.asarray(points_cam, dtype=float).reshape(-1, 3)
        p = self._p
        x, y, z, rho, th, thd = self._parts(pts, p)
        k = p[4:8]
        t2 = th * th
        dthd = 1 + t2 * (3 * k[0] + t2 * (5 * k[1] + t2 * (7 * k[2] + t2 * 9 * k[3])))
        R2 = rho * rho + z * z
        dth = np.stack([z * x / (rho * R2), z * y / (rho * R2), -rho / R2], axis=-1)  # (N, 3)
        m = thd / rho
        # d m / d(x, y, z) = dthd dth / rho - thd / rho^2 d rho
        drho = np.stack([x / rho, y / rho, np.zeros_like(x)], axis=-1)
        dm = (dthd / rho)[:, None] * dth - (thd / rho**2)[:, None] * drho
        n = pts.shape[0]
        d_pts = np.empty((n, 2, 3))
        d_pts[:, 0, :] = p[0] * (x[:, None] * dm)
        d_pts[:, 1, :] = p[1] * (y[:, None] * dm)
        d_pts[:, 0, 0] += p[0] * m
        d_pts[:, 1, 1] += p[1] * m
        d_par = np.zeros((n, 2, 8))
        d_par[:, 0, 0] = m * x
        d_par[:, 1, 1] = m * y
        d_par[:, 0, 2] = 1.0
        d_par[:, 1, 3] = 1.0
        for i in range(4):
            g = th ** (2 * i + 3) / rho
            d_par[:, 0, 4 + i] = p[0] * g * x
            d_par[:, 1, 4 + i] = p[1] * g * y
        px = np.stack([p[0] * m * x + p[2], p[1] * m * y + p[3]], axis=-1)
        return px, d_pts, d_par

    def unproject(self, pixels):
        px = np.asarray(pixels, dtype=float)
        flat = px.reshape(-1, 2)
        p = self._p
        xd = (flat - p[2:4]) / p[:2]
        thd = np.hypot(xd[:, 0], xd[:, 1])
        k = p[4:8]
        th = thd.copy()
        for _ in range(30):  # Newton on theta_d(theta) = measured
            t2 = th * th
            f = th * (1 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3])))) - thd
            df = 1 + t2 * (3 * k[0] + t2 * (5 * k[1] + t2 * (7 * k[2] + t2 * 9 * k[3])))
            th = th - f / df
            if np.nanmax(np.abs(f), initial=0.0) < 1e-15:
                break
        t2 = th * th
        bad = np.abs(th * (1 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3])))) - thd) > 1e-9
        bad |= (th < 0) | (th > np.pi)
        with np.errstate(invalid="ignore", divide="ignore"):
            s = np.where(thd > 1e-15, np.sin(th) / np.where(thd > 1e-15, thd, 1.0), 1.0)
        rays = np.stack([xd[:, 0] * s, xd[:, 1] * s, np.cos(th)], axis=-1)
        rays /= np.linalg.norm(rays, axis=1, keepdims=True)
        rays[bad] = np.nan
        return rays.reshape(px.shape[:-1] + (3,))


def fit_fisheye(data, start):
    """Fit :class:`OpenCVFisheye` by camchar's bundle adjustment from ``start = (model, poses)``.

    The start's ``fx fy cx cy`` with ``k1..k4 = 0`` (the equidistant lens), or the start's own
    parameters when it is a fisheye model already; all eight parameters free, as
    ``cv2.fisheye.calibrate`` with ``CALIB_FIX_SKEW``, whose optimum this is (the tests compare
    both) for a tenth of its time.

    Parameters
    ----------
    data : CalibData
    start : (CameraModel, (V, 6) ndarray)
        A fitted model (Heikkilä's, usually) and its board poses ``rt_cam_board``.

    Returns
    -------
    Fitted

    References
    ----------
    - Kannala, J. and Brandt, S. S. (2006). A generic camera model and calibration method for
      conventional, wide-angle, and fish-eye lenses. IEEE TPAMI 28(8), 1335-1340.

    Examples
    --------
    >>> from camchar.calib.bundle import synthetic_data
    >>> from camchar.calib import PinholeBrown
    >>> from camchar.targets import Board
    >>> lens = OpenCVFisheye((1000, 750), fx=420.0, fy=421.0, cx=503.0, cy=371.0, k1=0.03, k2=-0.01)
    >>> poses = np.array([[0.2, -0.3, 0.1, -0.1, -0.07, 0.3], [-0.3, 0.2, 0.0, -0.1, -0.05, 0.35],
    ...                   [0.1, 0.4, -0.1, -0.12, -0.06, 0.4]])
    >>> data = synthetic_data(lens, Board("chessboard", 9, 6, 0.026), poses)
    >>> start = PinholeBrown((1000, 750), fx=400.0, fy=400.0, cx=500.0, cy=375.0)
    >>> fit = fit_fisheye(data, (start, poses + 0.01))
    >>> np.round(fit.model.params[:4], 3).tolist()
    [420.0, 421.0, 503.0, 371.0]
    """
    from camchar.calib.bundle import Fitted, fit_bundle

    model0, poses0 = start
    if isinstance(model0, OpenCVFisheye):
        seed = model0.with_params(model0.params)
    else:
        fx, fy, cx, cy = np.asarray(model0.params, float)[:4]
        seed = OpenCVFisheye(data.image_size, fx, fy, cx, cy)
    model, poses, info = fit_bundle(seed, np.asarray(poses0, float), data, "pixel")
    return Fitted(model, poses, data, free=np.ones(model.params.size, bool), extra={"solver": info})
