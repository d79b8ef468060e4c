"""Heikkilä and Silvén's four-step camera calibration with implicit image correction.

1. Closed-form start: DLT resection for non-coplanar targets, Zhang's homography method for
   planar boards (no distortion), then Zhang's linear estimate of ``k1, k2`` given that
   start (:func:`radial_start`, kept where it lowers the start's reprojection error).
2. Non-linear refinement of focal length, aspect ratio, principal point, radial ``k1, k2`` and
   tangential ``p1, p2`` jointly with the view poses (Levenberg-Marquardt; here
   :class:`~camchar.calib.pinhole.PinholeBrown` with ``k3 = 0`` fixed, ``fy = aspect * fx``).
3. For circular control points (dot grids): the centroid of the imaged ellipse is not the
   image of the circle's centre. The bias of each dot is computed from the current model and
   pose (the projected circle boundary's area centroid minus the projected centre), subtracted
   from the observations, and step 2 is repeated.
4. The implicit inverse model: eight parameters ``a1..a8`` mapping distorted to corrected
   normalised coordinates, fitted by linear least squares on a dense image grid; its residual
   is reported in pixels.

References
----------
- Heikkilä, J. and Silvén, O. (1997). A four-step camera calibration procedure with implicit
  image correction. Proc. IEEE CVPR 1997, 1106-1112.
- Zhang, Z. (2000). A flexible new technique for camera calibration. IEEE TPAMI 22(11).

Examples
--------
>>> import numpy as np
>>> from camchar.calib import PinholeBrown
>>> from camchar.calib.bundle import synthetic_data
>>> from camchar.targets import Board
>>> cam = PinholeBrown((640, 480), fx=500.0, fy=505.0, cx=322.0, cy=238.0, k1=-0.2, k2=0.05)
>>> rng = np.random.default_rng(0)
>>> poses = np.array([[*rng.normal(0, 0.3, 3), -0.1, -0.07, rng.uniform(0.4, 0.6)] for _ in range(8)])
>>> fit = calibrate_heikkila1997(synthetic_data(cam, Board("chessboard", 9, 6, 0.026), poses))
>>> np.round(fit.model.params[:4], 3).tolist()
[500.0, 505.0, 322.0, 238.0]
>>> fit.extra["inverse_model"]["rms_px"] < 0.05
True
"""

from __future__ import annotations


import numpy as np

from camchar.calib.bundle import CalibData, Fitted, fit_bundle
from camchar.calib.geometry import (dlt_camera, homography_dlt, pose_from_homography, rotation_matrix,
                                    transform_points, zhang_intrinsics)
from camchar.calib.pinhole import PinholeBrown
from camchar.errors import InputError

__all__ = ["Fitted", "closed_form_start", "radial_start", "calibrate_heikkila1997", "circle_centre_bias",
           "fit_inverse_model", "apply_inverse_model", "HEIKKILA_FREE"]

#: Step 2 <-> 3 stop once no dot's bias moved by more than this (px) in an iteration.
BIAS_SETTLED_PX = 1e-4

#: f, aspect (as fx, fy), principal point, k1, k2, p1, p2 free; k3 fixed at 0.
HEIKKILA_FREE = np.array([True] * 8 + [False])


def closed_form_start(data: CalibData):
    """Step 1: camera matrix ``K`` and per-view poses without distortion.

    Returns
    -------
    K : (3, 3) ndarray
    poses : (V, 6) ndarray
    method : str
        ``"zhang"`` (planar) or ``"dlt"`` (non-coplanar target).
    """
    poses = np.zeros((data.n_views, 6))
    if data.planar:
        Hs = []
        for v, m in data.views():
            if m.sum() < 4:
                raise InputError(f"view {data.view_names[v]!r} has fewer than 4 points")
            Hs.append(homography_dlt(data.object_points[m, :2], data.pixels[m]))
        K = zhang_intrinsics(Hs, data.image_size)
        for v, H in enumerate(Hs):
            poses[v] = pose_from_homography(K, H)
        return K, poses, "zhang"
    Ks = []
    for v, m in data.views():
        K, pose = dlt_camera(data.object_points[m], data.pixels[m])
        Ks.append(K)
        poses[v] = pose
    K = np.median(np.array(Ks), axis=0)
    K[0, 1] = 0.0
    return K, poses, "dlt"


def radial_start(K: np.ndarray, poses: np.ndarray, data: CalibData) -> tuple[float, float]:
    """Linear least-squares ``k1, k2`` given the closed-form ``K`` and poses (Zhang 2000, 3.3).

    Each observation ``u_obs = u + (u - u0) (k1 r^2 + k2 r^4)`` (and the same for ``v``), with
    ``u`` the distortion-free projection and ``r`` its normalised radius, is one linear
    equation in ``k1, k2``. A start only: ``K`` itself is biased by the distortion it ignores.

    Examples
    --------
    >>> import numpy as np
    >>> from camchar.calib.bundle import synthetic_data
    >>> from camchar.targets import Board
    >>> cam = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=320.0, cy=240.0, k1=-0.2)
    >>> poses = np.array([[0.2, -0.1, 0.0, -0.1, -0.07, 0.5], [-0.2, 0.2, 0.1, -0.1, -0.07, 0.6]])
    >>> k1, k2 = radial_start(cam.camera_matrix, poses, synthetic_data(cam, Board("chessboard", 9, 6, 0.026), poses))
    >>> round(k1, 3), abs(k2) < 1e-6
    (-0.2, True)
    """
    pc = transform_points(poses, data.view, data.object_points)
    with np.errstate(divide="ignore", invalid="ignore"):
        xy = pc[:, :2] / pc[:, 2:3]
    ok = np.all(np.isfinite(xy), axis=1) & (pc[:, 2] > 0)
    xy = xy[ok]
    r2 = np.sum(xy**2, axis=1)
    c = K[:2, 2]
    d = xy * [K[0, 0], K[1, 1]]  # u - u0, v - v0
    A = np.concatenate([np.stack([d[:, 0] * r2, d[:, 0] * r2**2], 1), np.stack([d[:, 1] * r2, d[:, 1] * r2**2], 1)])
    b = np.concatenate([data.pixels[ok, 0] - c[0] - d[:, 0], data.pixels[ok, 1] - c[1] - d[:, 1]])
    if len(b) < 4:
        return 0.0, 0.0
    k, *_ = np.linalg.lstsq(A, b, rcond=None)
    return float(k[0]), float(k[1])


def _circle_boundary(n: int = 64):
    phi = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.stack([np.cos(phi), np.sin(phi)], axis=-1)


def circle_centre_bias(model, poses: np.ndarray, data: CalibData, diameter_m: float, n: int = 32) -> np.ndarray:
    """Step 3: ``(N, 2)`` image-plane bias (ellipse area centroid minus projected centre) per dot.

    Each dot is a circle of ``diameter_m`` in the board plane (z = 0) around its object point,
    its image the polygon of ``n`` projected boundary points (the centroid of the 32-gon is
    within 2e-4 px of the 256-gon's on the real circle grid, whose largest bias is 0.03 px).
    """
    ring = _circle_boundary(n) * (diameter_m / 2)
    N = data.n_points
    # boundary point j of dot i in the camera frame: its centre's plus the ring offset turned by
    # the view's rotation (the board's x and y axes), without a rotation matrix per point
    R = rotation_matrix(poses[:, :3])[data.view]  # (N, 3, 3)
    centres = transform_points(poses, data.view, data.object_points)
    rim = (R[:, :, :2] @ ring.T).transpose(0, 2, 1) + centres[:, None, :]  # (N, n, 3)
    q = model.project(np.concatenate([rim.reshape(-1, 3), centres]))
    centre = q[N * n:]
    q = q[: N * n].reshape(N, n, 2)
    x, y = q[..., 0], q[..., 1]
    x1, y1 = np.roll(x, -1, axis=1), np.roll(y, -1, axis=1)
    cr = x * y1 - x1 * y
    area = cr.sum(axis=1) / 2
    cx = ((x + x1) * cr).sum(axis=1) / (6 * area)
    cy = ((y + y1) * cr).sum(axis=1) / (6 * area)
    return np.stack([cx, cy], axis=-1) - centre


def _inverse_rows(ud, u):
    """Linear equations in ``a1..a8`` for distorted ``ud`` and corrected ``u`` (normalised)."""
    x, y = ud[:, 0], ud[:, 1]
    r2 = x * x + y * y
    r4 = r2 * r2
    U, V = u[:, 0], u[:, 1]
    Ax = np.stack([-x * r2, -x * r4, -2 * x * y, -(r2 + 2 * x * x), U * r4, U * x * r2, U * y * r2, U * r2], -1)
    Ay = np.stack([-y * r2, -y * r4, -(r2 + 2 * y * y), -2 * x * y, V * r4, V * x * r2, V * y * r2, V * r2], -1)
    return np.concatenate([Ax, Ay]), np.concatenate([x - U, y - V])


def apply_inverse_model(a: np.ndarray, ud: np.ndarray) -> np.ndarray:
    """Corrected normalised coordinates from distorted ones with Heikkilä's eight-parameter inverse."""
    a1, a2, a3, a4, a5, a6, a7, a8 = a
    x, y = ud[:, 0], ud[:, 1]
    r2 = x * x + y * y
    G = (a5 * r2 + a6 * x + a7 * y + a8) * r2 + 1
    u = x + x * (a1 * r2 + a2 * r2 * r2) + 2 * a3 * x * y + a4 * (r2 + 2 * x * x)
    v = y + y * (a1 * r2 + a2 * r2 * r2) + a3 * (r2 + 2 * y * y) + 2 * a4 * x * y
    return np.stack([u / G, v / G], axis=-1)


def fit_inverse_model(model: PinholeBrown, step_px: int = 12) -> dict:
    """Step 4: the eight inverse-model parameters on a dense pixel grid, and their residual.

    Returns
    -------
    dict
        ``a`` (8 values), ``rms_px``, ``max_px`` (residual of the corrected pixel positions against
        the exact inverse of the forward model), ``grid_points``.
    """
    grid = model.pixel_grid(step_px)
    fx, fy, cx, cy = model.params[:4]
    ud = (grid - [cx, cy]) / [fx, fy]
    rays = model.unproject(grid)
    ok = np.all(np.isfinite(rays), axis=1) & (rays[:, 2] > 0)
    u = rays[ok, :2] / rays[ok, 2:3]
    A, b = _inverse_rows(ud[ok], u)
    a = np.linalg.solve(A.T @ A, A.T @ b)  # 8 x 8 normal equations (well conditioned here)
    err = (apply_inverse_model(a, ud[ok]) - u) * [fx, fy]
    e = np.linalg.norm(err, axis=1)
    return {"a": a.tolist(), "rms_px": float(np.sqrt(np.mean(e**2))), "max_px": float(e.max()),
            "grid_points": int(ok.sum())}


def _start_cost(model, points_cam, pixels) -> float:
    r = model.project(points_cam) - pixels
    return float(np.sum(r * r)) if np.all(np.isfinite(r)) else np.inf


def calibrate_heikkila1997(data: CalibData, diameter_m: float | None = None, circular: bool = False,
                           start=None, iterations: int = 3, initial: PinholeBrown | None = None,
                           inverse: bool = True) -> Fitted:
    """Heikkilä and Silvén's (1997) four-step calibration of a pinhole + ``k1 k2 p1 p2`` camera.

    Parameters
    ----------
    data : CalibData
        Observations (``data.meta["board"]`` may hold the :class:`~camchar.targets.Board`).
    diameter_m : float, optional
        Dot diameter for step 3; default the board's ``dot_diameter``.
    circular : bool
        Apply step 3 (on by default for ``dots`` and ``acircles`` boards).
    start : (K, poses, method), optional
        A step-1 result to reuse.
    iterations : int
        Step 2 <-> 3 iterations at most for circular targets (fewer once the bias has settled:
        :data:`BIAS_SETTLED_PX`).
    initial : PinholeBrown, optional
        A fitted model to start step 2 from instead of ``start``'s ``K`` with no distortion
        (a refit after outliers were dropped starts at the previous optimum). For dots it is
        taken to be a bias-corrected optimum: step 3's bias is computed from it at once, and
        not again after the last iteration (the bias then reported is the one fitted with).
    inverse : bool
        Fit step 4's inverse model (``extra["inverse_model"]``; ``None`` without: a screening
        round's fit, whose model is refitted, has no use for it).

    Returns
    -------
    Fitted
        ``model`` (:class:`PinholeBrown`, ``k3 = 0``), ``poses``, the observations used (bias
        corrected for dots) and ``extra`` with the start, the Heikkilä parameters and step 4.

    References
    ----------
    - Heikkilä, J. and Silvén, O. (1997). A four-step camera calibration procedure with implicit
      image correction. Proc. IEEE CVPR 1997, 1106-1112.

    Examples
    --------
    See the module docstring.
    """
    board = data.meta.get("board")
    if board is not None and board.pattern in ("dots", "acircles"):
        circular = True
        diameter_m = diameter_m or board.dot_diameter
    K, poses, method = start if start is not None else closed_form_start(data)
    w, h = data.image_size
    if initial is None:
        model = PinholeBrown((w, h), fx=K[0, 0], fy=K[1, 1], cx=K[0, 2], cy=K[1, 2])
        # Zhang's linear radial estimate, where it brings the start closer (fewer LM steps)
        k1, k2 = radial_start(K, poses, data)
        trial = PinholeBrown((w, h), fx=K[0, 0], fy=K[1, 1], cx=K[0, 2], cy=K[1, 2], k1=k1, k2=k2)
        pc = transform_points(poses, data.view, data.object_points)
        if _start_cost(trial, pc, data.pixels) < _start_cost(model, pc, data.pixels):
            model = trial
    else:
        model = initial
    circular = bool(circular and diameter_m)
    warm = circular and initial is not None
    if not warm:  # (a warm start is a bias-corrected optimum already: step 3 goes first)
        model, poses, info = fit_bundle(model, poses, data, "pixel", HEIKKILA_FREE)
    used = data
    bias_stats = None
    if circular:
        bias = circle_centre_bias(model, poses, data, diameter_m)
        for it in range(iterations):
            used = CalibData(data.image_size, data.view, data.point, data.object_points, data.pixels - bias,
                             list(data.view_names), data.planar, dict(data.meta))
            model, poses, info = fit_bundle(model, poses, used, "pixel", HEIKKILA_FREE)
            if warm and it == iterations - 1:
                break  # the bias of a warm start's neighbourhood has settled already
            moved = circle_centre_bias(model, poses, data, diameter_m)
            settled = np.abs(moved - bias).max() < BIAS_SETTLED_PX
            bias = moved
            if settled:  # another refit would move no observation by more than this
                break
        bn = np.linalg.norm(bias, axis=1)
        bias_stats = {"mean_px": float(bn.mean()), "max_px": float(bn.max()), "diameter_m": float(diameter_m)}
    fx, fy, cx, cy, k1, k2, p1, p2, _ = model.params
    extra = {
        "start": {"method": method, "K": np.asarray(K).tolist()},
        "heikkila_parameters": {"f_px": fx, "aspect": fy / fx, "u0": cx, "v0": cy, "k1": k1, "k2": k2,
                                "p1": p1, "p2": p2},
        "circle_bias": bias_stats,
        "inverse_model": fit_inverse_model(model) if inverse else None,
        "solver": info,
    }
    return Fitted(model, poses, used, free=HEIKKILA_FREE.copy(), extra=extra)
