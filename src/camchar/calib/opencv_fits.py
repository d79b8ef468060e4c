"""Reference fits by OpenCV on the same observations: ``calibrateCamera`` (opencv5, opencv8) and
``fisheye.calibrate`` (the independent check of camchar's own fisheye fit,
:func:`camchar.calib.fisheye.fit_fisheye`).

Every call passes ``CALIB_USE_INTRINSIC_GUESS`` with a start from Zhang / Heikkilä: OpenCV's
own initialisation plus its Schur-complement solver can land in a poor minimum. OpenCV >= 5.1
is required: in 5.0.0 ``CALIB_DISABLE_SCHUR_COMPLEMENT`` had the value of
``CALIB_TILTED_MODEL`` and silently changed the lens model.

The fitted values are OpenCV's; uncertainties, residuals and diagnostics are computed by camchar
from its own analytic Jacobian at OpenCV's optimum (:mod:`camchar.calib.bundle`).

References
----------
- Bradski, G. (2000). The OpenCV Library. Dr. Dobb's Journal of Software Tools.
- OpenCV 5 documentation, ``cv::calibrateCamera`` and ``cv::fisheye::calibrate`` (calib3d).

Examples
--------
>>> import numpy as np
>>> from camchar.calib import PinholeBrown
>>> from camchar.calib.bundle import synthetic_data
>>> from camchar.targets import Board
>>> cam = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=320.0, cy=240.0, k1=-0.1)
>>> rng = np.random.default_rng(3)
>>> poses = np.array([[*rng.normal(0, 0.3, 3), -0.1, -0.07, 0.5] for _ in range(6)])
>>> data = synthetic_data(cam, Board("chessboard", 9, 6, 0.026), poses)
>>> fit = fit_opencv(data, "opencv5", start=(cam.with_params([480, 480, 320, 240, 0, 0, 0, 0, 0]), poses))
>>> np.round(fit.model.params[:5], 4).tolist()
[500.0, 500.0, 320.0, 240.0, -0.1]
"""

from __future__ import annotations

import cv2
import numpy as np

from camchar.calib.bundle import CalibData
from camchar.calib.fisheye import OpenCVFisheye
from camchar.calib.bundle import Fitted
from camchar.calib.pinhole import OpenCVRational, PinholeBrown
from camchar.errors import CamcharError, InputError

__all__ = ["fit_opencv", "OPENCV_METHODS", "require_opencv"]


def require_opencv(version: str = cv2.__version__) -> None:
    """Refuse OpenCV < 5.1 (5.0.0's flag clash changes the lens model without a word)."""
    parts = [int("".join(c for c in p if c.isdigit()) or 0) for p in version.split(".")[:2]]
    if tuple(parts) < (5, 1):
        raise CamcharError(
            f"camchar needs OpenCV >= 5.1, found {version}: in 5.0.0 CALIB_DISABLE_SCHUR_COMPLEMENT "
            "equals CALIB_TILTED_MODEL and silently changes the calibration model; "
            "upgrade opencv-contrib-python-headless")


require_opencv()

_TERM = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 200, 1e-12)


def _per_view(data: CalibData):
    obj, img = [], []
    for _, m in data.views():
        obj.append(data.object_points[m].astype(np.float64).reshape(-1, 1, 3))
        img.append(data.pixels[m].astype(np.float64).reshape(-1, 1, 2))
    return obj, img


def _start_K_dist(model):
    p = model.params
    K = np.array([[p[0], 0, p[2]], [0, p[1], p[3]], [0, 0, 1.0]])
    d = np.zeros(8)
    if isinstance(model, (PinholeBrown, OpenCVRational)):
        d[: p.size - 4] = p[4:]
    return K, d


def _calibrate_camera(data, start, n_dist, flags):
    obj, img = _per_view(data)
    K, d = _start_K_dist(start[0])
    rms, K, D, rv, tv = cv2.calibrateCamera(
        obj, img, tuple(data.image_size), K, d[:n_dist].copy(),
        flags=cv2.CALIB_USE_INTRINSIC_GUESS | flags, criteria=_TERM)
    D = np.asarray(D, float).ravel()
    poses = np.array([np.r_[np.ravel(r), np.ravel(t)] for r, t in zip(rv, tv)])
    return rms, K, D, poses


def _fit_opencv5(data, start):
    rms, K, D, poses = _calibrate_camera(data, start, 5, 0)
    m = PinholeBrown(data.image_size, K[0, 0], K[1, 1], K[0, 2], K[1, 2],
                     k1=D[0], k2=D[1], p1=D[2], p2=D[3], k3=D[4])
    return m, poses, rms


def _fit_opencv8(data, start):
    rms, K, D, poses = _calibrate_camera(data, start, 8, cv2.CALIB_RATIONAL_MODEL)
    names = OpenCVRational.param_names[4:]
    m = OpenCVRational(data.image_size, K[0, 0], K[1, 1], K[0, 2], K[1, 2], **dict(zip(names, D[:8])))
    return m, poses, rms


def _fit_fisheye(data, start):
    obj, img = _per_view(data)
    K, _ = _start_K_dist(start[0])
    D = np.zeros((4, 1))
    flags = (cv2.fisheye.CALIB_USE_INTRINSIC_GUESS | cv2.fisheye.CALIB_RECOMPUTE_EXTRINSIC
             | cv2.fisheye.CALIB_FIX_SKEW)
    try:
        rms, K, D, rv, tv = cv2.fisheye.calibrate(
            obj, img, tuple(data.image_size), K, D, flags=flags,
            criteria=(cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 200, 1e-12))
    except cv2.error as e:
        raise InputError(f"cv2.fisheye.calibrate failed: {str(e).strip().splitlines()[-1]}") from None
    D = np.asarray(D, float).ravel()
    poses = np.array([np.r_[np.ravel(r), np.ravel(t)] for r, t in zip(rv, tv)])
    m = OpenCVFisheye(data.image_size, K[0, 0], K[1, 1], K[0, 2], K[1, 2], *D[:4])
    return m, poses, rms


#: Method registry: camchar fit name -> OpenCV fitting function.
OPENCV_METHODS = {"opencv5": _fit_opencv5, "opencv8": _fit_opencv8, "fisheye": _fit_fisheye}


def fit_opencv(data: CalibData, method: str, start) -> Fitted:
    """Fit with OpenCV (``method`` in :data:`OPENCV_METHODS`) from ``start = (model, poses)``.

    References
    ----------
    - OpenCV 5 documentation, ``cv::calibrateCamera``, ``cv::fisheye::calibrate``.

    Examples
    --------
    See the module docstring.
    """
    if method not in OPENCV_METHODS:
        raise InputError(f"unknown OpenCV method {method!r}; use {', '.join(OPENCV_METHODS)}")
    model, poses, rms = OPENCV_METHODS[method](data, start)
    return Fitted(model, poses, data, free=np.ones(model.params.size, bool),
                  extra={"opencv_rms": float(rms), "opencv_version": cv2.__version__})
