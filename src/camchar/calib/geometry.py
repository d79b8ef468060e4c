"""Rigid-body and projective geometry for calibration: rotations, homographies, closed-form starts.

Poses follow OpenCV: a view's pose ``(rvec, t)`` maps board points into the camera frame,
``X_cam = R(rvec) X_board + t``, with ``rvec`` a Rodrigues vector (axis times angle, rad).

References
----------
- Zhang, Z. (2000). A flexible new technique for camera calibration. IEEE TPAMI 22(11),
  1330-1334 (homographies of planar boards, closed-form intrinsics).
- Hartley, R. and Zisserman, A. (2004). Multiple View Geometry, 2nd ed., sections 4.4 (normalised
  DLT) and 7.1 (DLT camera resection) and A4.1.1 (RQ decomposition).
- Gallego, G. and Yezzi, A. (2015). A compact formula for the derivative of a 3-D rotation in
  exponential coordinates. J. Math. Imaging Vis. 51, 378-384.
- Kabsch, W. (1976). A solution for the best rotation to relate two sets of vectors.
  Acta Cryst. A32, 922-923.

Examples
--------
>>> import numpy as np
>>> R = rotation_matrix(np.array([0.0, 0.0, np.pi / 2]))
>>> np.round(R @ [1.0, 0.0, 0.0], 12).tolist()
[0.0, 1.0, 0.0]
>>> bool(np.allclose(rotation_vector(R), [0.0, 0.0, np.pi / 2]))
True
"""

from __future__ import annotations

import numpy as np

from camchar.errors import InputError

__all__ = [
    "skew", "rotation_matrix", "rotation_vector", "transform_points", "transform_jacobian",
    "homography_dlt", "zhang_intrinsics", "pose_from_homography", "dlt_camera", "kabsch_rotation",
]


def skew(v: np.ndarray) -> np.ndarray:
    """``(..., 3, 3)`` cross-product matrices ``[v]x`` of ``(..., 3)`` vectors."""
    v = np.asarray(v, dtype=float)
    z = np.zeros(v.shape[:-1])
    return np.stack(
        [np.stack([z, -v[..., 2], v[..., 1]], -1), np.stack([v[..., 2], z, -v[..., 0]], -1),
         np.stack([-v[..., 1], v[..., 0], z], -1)], -2)


def rotation_matrix(rvec: np.ndarray) -> np.ndarray:
    """Rodrigues: ``(..., 3)`` rotation vectors to ``(..., 3, 3)`` matrices."""
    r = np.asarray(rvec, dtype=float)
    th = np.linalg.norm(r, axis=-1)[..., None, None]
    K = skew(r)
    small = th < 1e-8
    ths = np.where(small, 1.0, th)
    a = np.where(small, 1.0 - th**2 / 6, np.sin(ths) / ths)
    b = np.where(small, 0.5 - th**2 / 24, (1 - np.cos(ths)) / ths**2)
    return np.eye(3) + a * K + b * (K @ K)


def rotation_vector(R: np.ndarray) -> np.ndarray:
    """Inverse Rodrigues of one ``(3, 3)`` rotation matrix (robust near 0 and pi)."""
    R = np.asarray(R, dtype=float)
    c = np.clip((np.trace(R) - 1) / 2, -1.0, 1.0)
    th = np.arccos(c)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if th < 1e-8:
        return w / 2
    if np.pi - th < 1e-4:
        # axis from the symmetric part: R = 2 a a^T - I at pi
        M = (R + np.eye(3)) / 2
        a = M[np.argmax(np.diag(M))]
        a = a / np.linalg.norm(a)
        if np.dot(a, w) < 0:
            a = -a
        return a * th
    return w * th / (2 * np.sin(th))


def _right_jacobian(r: np.ndarray) -> np.ndarray:
    """``(V, 3, 3)`` right Jacobians of SO(3) at rotation vectors ``r`` (Gallego and Yezzi 2015)."""
    th = np.linalg.norm(r, axis=-1)[:, None, None]
    K = skew(r)
    small = th < 1e-6
    ths = np.where(small, 1.0, th)
    a = np.where(small, 0.5 - th**2 / 24, (1 - np.cos(ths)) / ths**2)
    b = np.where(small, 1.0 / 6 - th**2 / 120, (ths - np.sin(ths)) / ths**3)
    return np.eye(3) - a * K + b * (K @ K)


def transform_points(poses: np.ndarray, view: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Camera-frame points ``R_v X + t_v`` for each point's view.

    Parameters
    ----------
    poses : (V, 6) ndarray
        ``rvec, t`` per view.
    view : (N,) int ndarray
        View index of each point.
    points : (N, 3) ndarray
        Board-frame points.
    """
    R = rotation_matrix(poses[:, :3])
    return (R[view] @ points[:, :, None])[:, :, 0] + poses[view, 3:]


def transform_jacobian(poses: np.ndarray, view: np.ndarray, points: np.ndarray):
    """Camera-frame points and their ``(N, 3, 6)`` Jacobian with respect to ``(rvec, t)``.

    ``d(R X)/d r = -R [X]x J_r(r)`` (Gallego and Yezzi 2015).
    """
    R = rotation_matrix(poses[:, :3])
    G = (R @ _right_jacobian(poses[:, :3]))[view]  # R [X]x Jr = [R X]x R Jr
    rx = (R[view] @ points[:, :, None])[:, :, 0]
    pc = rx + poses[view, 3:]
    d = np.empty((points.shape[0], 3, 6))
    # -[rx]x G row by row (cross products written out: no per-point 3x3 matrices)
    x, y, z = rx[:, 0, None], rx[:, 1, None], rx[:, 2, None]
    d[:, 0, :3] = z * G[:, 1] - y * G[:, 2]
    d[:, 1, :3] = x * G[:, 2] - z * G[:, 0]
    d[:, 2, :3] = y * G[:, 0] - x * G[:, 1]
    d[:, :, 3:] = np.eye(3)
    return pc, d


def _null_vector(A: np.ndarray) -> np.ndarray:
    """Unit vector minimising ``|A x|`` (smallest eigenvector of ``A^T A``; small dense problem,
    kept off the threaded SVD path that is slow on a loaded machine)."""
    w, v = np.linalg.eigh(A.T @ A)
    return v[:, 0]


def _normalising_transform(p: np.ndarray) -> np.ndarray:
    c = p.mean(axis=0)
    s = np.sqrt(2) / max(np.mean(np.linalg.norm(p - c, axis=1)), 1e-12)
    T = np.diag([s] * p.shape[1] + [1.0])
    T[:-1, -1] = -s * c
    return T


def homography_dlt(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """Normalised DLT homography ``H`` with ``dst ~ H src`` (Hartley and Zisserman 4.4).

    Parameters
    ----------
    src, dst : (N, 2) ndarray, N >= 4

    Examples
    --------
    >>> src = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.2]], float)
    >>> H = np.array([[2.0, 0.1, 3.0], [0.0, 1.5, -1.0], [0.001, 0.0, 1.0]])
    >>> d = (H @ np.c_[src, np.ones(5)].T).T
    >>> bool(np.allclose(homography_dlt(src, d[:, :2] / d[:, 2:]), H))
    True
    """
    Ts, Td = _normalising_transform(src), _normalising_transform(dst)
    s = (Ts @ np.c_[src, np.ones(len(src))].T).T
    d = (Td @ np.c_[dst, np.ones(len(dst))].T).T
    n = len(src)
    A = np.zeros((2 * n, 9))
    A[0::2, 0:3] = s
    A[0::2, 6:9] = -d[:, 0:1] * s
    A[1::2, 3:6] = s
    A[1::2, 6:9] = -d[:, 1:2] * s
    Hn = _null_vector(A).reshape(3, 3)
    H = np.linalg.inv(Td) @ Hn @ Ts
    return H / H[2, 2]


def _v(H, i, j):
    h = H.T
    return np.array([h[i, 0] * h[j, 0], h[i, 0] * h[j, 1] + h[i, 1] * h[j, 0], h[i, 1] * h[j, 1],
                     h[i, 2] * h[j, 0] + h[i, 0] * h[j, 2], h[i, 2] * h[j, 1] + h[i, 1] * h[j, 2],
                     h[i, 2] * h[j, 2]])


def zhang_intrinsics(homographies: list[np.ndarray], image_size: tuple[int, int]) -> np.ndarray:
    """Closed-form zero-skew camera matrix ``K`` from board homographies (Zhang 2000, section 3.1).

    With fewer than three well-conditioned homographies, or when the full solution is not a valid
    camera, the principal point is fixed at the image centre and only the focal lengths are solved
    (as OpenCV's ``initCameraMatrix2D`` does).
    """
    w, h = image_size
    c = np.array([(w - 1) / 2, (h - 1) / 2])
    # Work in pixel coordinates shifted and scaled to O(1) for conditioning.
    s = float(max(w, h))
    N = np.array([[1 / s, 0, -c[0] / s], [0, 1 / s, -c[1] / s], [0, 0, 1]])
    Hs = [N @ H for H in homographies]
    K = None
    if len(Hs) >= 3:
        V = []
        for H in Hs:
            V.append(_v(H, 0, 1))
            V.append(_v(H, 0, 0) - _v(H, 1, 1))
        V.append([0, 1, 0, 0, 0, 0])  # zero skew, weighted like one equation
        V = np.array(V)
        V /= np.linalg.norm(V, axis=1, keepdims=True)
        B11, B12, B22, B13, B23, B33 = _null_vector(V)
        den = B11 * B22 - B12**2
        if abs(den) > 1e-15 and abs(B11) > 1e-15:
            v0 = (B12 * B13 - B11 * B23) / den
            lam = B33 - (B13**2 + v0 * (B12 * B13 - B11 * B23)) / B11
            with np.errstate(invalid="ignore"):
                a = np.sqrt(lam / B11)
                b = np.sqrt(lam * B11 / den)
            u0 = -B13 * a**2 / lam
            Kn = np.array([[a, 0, u0], [0, b, v0], [0, 0, 1.0]])
            cand = np.linalg.inv(N) @ Kn
            if (np.all(np.isfinite(cand)) and cand[0, 0] > 0 and cand[1, 1] > 0
                    and 0.5 < cand[0, 0] / cand[1, 1] < 2 and 0 <= cand[0, 2] < w and 0 <= cand[1, 2] < h):
                K = cand
    if K is None:
        # Principal point at the centre: h1 . h2 = 0 and |h1| = |h2| give linear equations in 1/f^2.
        A, bb = [], []
        for H in Hs:
            h1, h2 = H[:, 0], H[:, 1]
            A.append([h1[0] * h2[0], h1[1] * h2[1]])
            bb.append(-h1[2] * h2[2])
            A.append([h1[0] ** 2 - h2[0] ** 2, h1[1] ** 2 - h2[1] ** 2])
            bb.append(-(h1[2] ** 2 - h2[2] ** 2))
        sol, *_ = np.linalg.lstsq(np.array(A), np.array(bb), rcond=None)
        if np.all(sol > 0):
            fx, fy = 1 / np.sqrt(sol)
        elif np.any(sol > 0):
            fx = fy = 1 / np.sqrt(sol[sol > 0].mean())
        else:
            fx = fy = 0.5  # no information: about a 90 degree field of view
        K = np.linalg.inv(N) @ np.array([[fx, 0, 0], [0, fy, 0], [0, 0, 1.0]])
    return K


def pose_from_homography(K: np.ndarray, H: np.ndarray) -> np.ndarray:
    """Board pose ``(rvec, t)`` from a homography and ``K`` (Zhang 2000, section 3.1), board in front."""
    M = np.linalg.inv(K) @ H
    lam = 2.0 / (np.linalg.norm(M[:, 0]) + np.linalg.norm(M[:, 1]))
    if M[2, 2] * lam < 0:
        lam = -lam
    r1, r2, t = lam * M[:, 0], lam * M[:, 1], lam * M[:, 2]
    Q = np.column_stack([r1, r2, np.cross(r1, r2)])
    U, _, Vt = np.linalg.svd(Q)
    R = U @ Vt
    if np.linalg.det(R) < 0:
        R = U @ np.diag([1, 1, -1]) @ Vt
    return np.concatenate([rotation_vector(R), t])


def dlt_camera(points: np.ndarray, pixels: np.ndarray):
    """Camera resection by the normalised DLT for non-coplanar points (Hartley and Zisserman 7.1).

    Parameters
    ----------
    points : (N, 3) ndarray, N >= 6, not coplanar
    pixels : (N, 2) ndarray

    Returns
    -------
    K : (3, 3) ndarray
        Upper-triangular camera matrix (skew kept as estimated).
    pose : (6,) ndarray
        ``rvec, t`` mapping target points into the camera frame.
    """
    if points.shape[0] < 6:
        raise InputError(f"the DLT needs at least 6 non-coplanar points, got {points.shape[0]}")
    Tp, Tx = _normalising_transform(points), _normalising_transform(pixels)
    X = (Tp @ np.c_[points, np.ones(len(points))].T).T
    x = (Tx @ np.c_[pixels, np.ones(len(pixels))].T).T
    n = len(points)
    A = np.zeros((2 * n, 12))
    A[0::2, 0:4] = X
    A[0::2, 8:12] = -x[:, 0:1] * X
    A[1::2, 4:8] = X
    A[1::2, 8:12] = -x[:, 1:2] * X
    sv = np.linalg.svd(A, compute_uv=False)
    if sv[-2] < 1e-9 * sv[0]:
        raise InputError("the control points are degenerate for the DLT (coplanar or collinear)")
    P = np.linalg.inv(Tx) @ _null_vector(A).reshape(3, 4) @ Tp
    M = P[:, :3]
    if np.linalg.det(M) < 0:
        P, M = -P, -M
    # RQ decomposition of M = K R
    Qf, Rf = np.linalg.qr(np.flipud(M).T)
    K = np.flipud(np.fliplr(Rf.T))
    R = np.flipud(Qf.T)
    D = np.diag(np.sign(np.diag(K)))
    K, R = K @ D, D @ R
    t = np.linalg.solve(K, P[:, 3])  # P = K [R | t] with K unnormalised
    K = K / K[2, 2]
    if np.linalg.det(R) < 0:
        R, t = -R, -t
    return K, np.concatenate([rotation_vector(R), t])


def kabsch_rotation(a: np.ndarray, b: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
    """Rotation ``R`` minimising ``sum w |R a_i - b_i|^2`` for ``(N, 3)`` vectors (Kabsch 1976)."""
    w = np.ones(len(a)) if weights is None else weights
    H = (a * w[:, None]).T @ b
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(Vt.T @ U.T))
    return Vt.T @ np.diag([1, 1, d]) @ U.T
