"""Joint fit of a camera model and per-view board poses (bundle adjustment of one camera).

The residual of a point is either its *pixel* error (projected minus observed) or, for the
polynomial angle models, its *angle* error: the observed ray (the model applied to the observed
pixel) against the predicted ray (the pose applied to the board point), as two tangent-plane
components ``((az_o - az_p) cos el_p, el_o - el_p)`` whose norm is the angle between the rays,
divided by the model's central angle per pixel (``PolyAngle.central_ifov``): in raw angles the
cost falls with the model's scale, and a fit slides towards zero angle per pixel with the
boards sent to infinity (a linear model fits the affine limit of perspective).

The Jacobian is analytic (each model's ``project_jacobian`` chained with the pose derivative of
Gallego and Yezzi 2015) and block-sparse: a point's two rows touch the free model parameters
and the six parameters of its own view only. :func:`fit_bundle` exploits the blocks: its
Levenberg-Marquardt steps in the camera parameters and all poses at once, each step solved
through the reduced camera system (the poses eliminated by their Schur complement), with
variable projection under ``scipy.optimize.least_squares`` as the fallback; the normal matrix
built from the same blocks (:func:`normal_matrix`) gives the covariance, and the full sparse
Jacobian (CSR, :func:`evaluate`) is there for ``method="sparse"``.

Uncertainties follow from the Jacobian at the optimum: ``cov = s^2 (J^T J)^-1`` with
``s^2 = SSR / (m - n)`` (residual variance), marginalised over the poses.

References
----------
- Triggs, B., McLauchlan, P., Hartley, R. and Fitzgibbon, A. (2000). Bundle adjustment - a
  modern synthesis. Vision Algorithms: Theory and Practice, LNCS 1883, 298-372.
- Gallego, G. and Yezzi, A. (2015). A compact formula for the derivative of a 3-D rotation in
  exponential coordinates. J. Math. Imaging Vis. 51, 378-384.
- Golub, G. and Pereyra, V. (2003). Separable nonlinear least squares: the variable projection
  method and its applications. Inverse Problems 19, R1-R26 (Kaufman's Jacobian).

Examples
--------
>>> import numpy as np
>>> from camchar.calib import PinholeBrown
>>> from camchar.targets import Board
>>> cam = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=320.0, cy=240.0)
>>> poses = np.array([[0.1, -0.2, 0.0, -0.1, -0.07, 0.6], [-0.2, 0.1, 0.1, -0.1, -0.07, 0.7]])
>>> data = synthetic_data(cam, Board("chessboard", 9, 6, 0.026), poses)
>>> r, J, _ = evaluate(cam, poses, data)
>>> float(np.abs(r).max()) < 1e-9, J.shape
(True, (216, 21))
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from camchar.calib.geometry import transform_jacobian, transform_points
from camchar.calib.model import CameraModel
from camchar.errors import InputError

__all__ = ["CalibData", "Fitted", "evaluate", "residuals", "normal_matrix", "fit_bundle", "covariance",
           "synthetic_data", "fit_poses", "refit_subsets", "Refit"]


@dataclass
class CalibData:
    """Observations of a target by one camera, flattened over views.

    Attributes
    ----------
    image_size : (int, int)
    view : (N,) int ndarray
        Index into ``view_names`` of each observation.
    point : (N,) int ndarray
        Feature id on the target (``row * cols + col`` for boards).
    object_points : (N, 3) ndarray
        Target-frame positions (metres).
    pixels : (N, 2) ndarray
        Observed ``(col, row)``.
    view_names : list of str
    planar : bool
        All target points have z = 0.
    """

    image_size: tuple[int, int]
    view: np.ndarray
    point: np.ndarray
    object_points: np.ndarray
    pixels: np.ndarray
    view_names: list[str]
    planar: bool = True
    meta: dict = field(default_factory=dict)

    @property
    def n_views(self) -> int:
        return len(self.view_names)

    @property
    def n_points(self) -> int:
        return int(self.view.size)

    def views(self):
        """Yield ``(index, mask)`` per view."""
        for v in range(self.n_views):
            yield v, self.view == v

    def select(self, mask: np.ndarray) -> "CalibData":
        """Keep the observations where ``mask`` is true (views keep their indices)."""
        return CalibData(self.image_size, self.view[mask], self.point[mask], self.object_points[mask],
                         self.pixels[mask], list(self.view_names), self.planar, dict(self.meta))

    def subset_views(self, keep: np.ndarray) -> "CalibData":
        """Only the views ``keep`` (indices), renumbered 0..len(keep)-1."""
        keep = np.asarray(keep, dtype=int)
        remap = -np.ones(self.n_views, dtype=int)
        remap[keep] = np.arange(keep.size)
        m = remap[self.view] >= 0
        return CalibData(self.image_size, remap[self.view[m]], self.point[m], self.object_points[m],
                         self.pixels[m], [self.view_names[i] for i in keep], self.planar, dict(self.meta))


@dataclass
class Fitted:
    """What a fitting method returns before the common diagnostics: the fitted model, the pose
    of every view, the data it was fitted to and the free parameters.

    ``rt_cam_board`` is ``(V, 6)``, mrcal's naming: per view a rotation vector (Rodrigues)
    ``r`` and a translation ``t`` in metres taking board coordinates to camera coordinates,
    ``x_cam = R(r) x_board + t`` (:func:`~camchar.calib.geometry.transform_points`).

    ``kind`` is the residual the fit minimised: the model's own
    (:attr:`~camchar.calib.model.CameraModel.residual_kind`) unless given.
    """

    model: CameraModel
    rt_cam_board: np.ndarray
    data: CalibData
    kind: str | None = None
    free: np.ndarray | None = None
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.kind is None:
            self.kind = self.model.residual_kind


def synthetic_data(model: CameraModel, board, poses: np.ndarray, noise_px: float = 0.0, seed: int = 0,
                   names: list[str] | None = None) -> CalibData:
    """Project a board through ``model`` at ``poses`` (+ Gaussian pixel noise): test data with truth.

    Points that fall outside the image are dropped, as a detector would miss them.
    """
    obj = board.object_points() if hasattr(board, "object_points") else np.asarray(board, float)
    rng = np.random.default_rng(seed)
    V = poses.shape[0]
    view = np.repeat(np.arange(V), obj.shape[0])
    pts = np.tile(obj, (V, 1))
    px = model.project(transform_points(poses, view, pts))
    px = px + rng.normal(0.0, noise_px, px.shape)
    w, h = model.image_size
    ok = np.all(np.isfinite(px), axis=1) & (px[:, 0] >= 0) & (px[:, 0] <= w - 1) & (px[:, 1] >= 0) & (px[:, 1] <= h - 1)
    pid = np.tile(np.arange(obj.shape[0]), V)
    return CalibData(model.image_size, view[ok], pid[ok], pts[ok], px[ok],
                     names or [f"view{v:03d}" for v in range(V)], planar=bool(np.all(obj[:, 2] == 0)))


# --- residuals and Jacobians --------------------------------------------------------------
def _angle_parts(pc):
    from camchar.calib.polyangle import angles_jacobian_from_rays

    return angles_jacobian_from_rays(pc)


def _angle_residual(ang_o, ang_p):
    """The angle residual ``(N, 2)`` of observed and predicted (azimuth, inclination), with the
    wrapped azimuth difference and ``cos`` of the predicted inclination it used."""
    daz = np.angle(np.exp(1j * (ang_o[:, 0] - ang_p[:, 0])))  # wrapped to (-pi, pi]
    c = np.cos(ang_p[:, 1])
    return np.stack([daz * c, ang_o[:, 1] - ang_p[:, 1]], axis=-1), daz, c


def _residual_blocks(model, poses, data, kind):
    """Residuals ``(N, 2)``, d r / d model params ``(N, 2, P)``, d r / d pose ``(N, 2, 6)``."""
    pc, dpc = transform_jacobian(poses, data.view, data.object_points)
    if kind == "pixel":
        px, d_pts, d_par = model.project_jacobian(pc)
        r = px - data.pixels
        d_pose = d_pts @ dpc
        return r, d_par, d_pose
    if kind == "angle":
        ang_p, dang_p = _angle_parts(pc)
        # in units of the central angle per pixel: raw angles would fall with the model's
        # scale, and the boards sent to infinity would win (a linear model fits the affine limit)
        ifov, grad = model.central_ifov()
        ifov = max(ifov, 1e-300)
        c = np.cos(ang_p[:, 1])  # (as _angle_residual's)
        scale = np.stack([c / ifov, np.full(c.shape, 1.0 / ifov)], axis=1)
        ang_o, _, d_par = model.angles_jacobian(data.pixels, pixel_jacobian=False, row_scale=scale)
        r, daz, c = _angle_residual(ang_o, ang_p)
        s = np.sin(ang_p[:, 1])
        d_pc = np.empty((pc.shape[0], 2, 3))
        d_pc[:, 0, :] = -c[:, None] * dang_p[:, 0, :] - (daz * s)[:, None] * dang_p[:, 1, :]
        d_pc[:, 1, :] = -dang_p[:, 1, :]
        d_pose = d_pc @ dpc
        for k in np.flatnonzero(grad):  # the scale's own derivative: a few parameters only
            d_par[:, :, k] -= r * (grad[k] / ifov**2)
        return r / ifov, d_par, d_pose / ifov
    raise InputError(f"unknown residual kind {kind!r}")


def _sparse_jacobian(d_par, d_pose, view, n_views):
    import scipy.sparse as sp  # only the sparse solver and evaluate() need it

    n, _, P = d_par.shape
    nnz_row = P + 6
    rows = 2 * n
    idx = np.empty((n, 2, nnz_row), dtype=np.int64)
    idx[:, :, :P] = np.arange(P)
    idx[:, :, P:] = (P + 6 * view)[:, None, None] + np.arange(6)
    data = np.concatenate([d_par, d_pose], axis=2)
    indptr = np.arange(rows + 1, dtype=np.int64) * nnz_row
    return sp.csr_matrix((data.reshape(-1), idx.reshape(-1), indptr), shape=(rows, P + 6 * n_views))


def evaluate(model: CameraModel, poses: np.ndarray, data: CalibData, kind: str = "pixel",
             free: np.ndarray | None = None):
    """Residual vector ``(2N,)``, sparse Jacobian ``(2N, P_free + 6 V)`` and ``(N, 2)`` residuals.

    Residuals are model minus observation in pixels (``kind="pixel"``) or the angle components
    of the module docstring in radians (``kind="angle"``).
    """
    free = np.ones(model.params.size, bool) if free is None else np.asarray(free, bool)
    r, d_par, d_pose = _residual_blocks(model, poses, data, kind)
    J = _sparse_jacobian(d_par[:, :, free], d_pose, data.view, data.n_views)
    return r.reshape(-1), J, r


def residuals(model: CameraModel, poses: np.ndarray, data: CalibData, kind: str = "pixel") -> np.ndarray:
    """The ``(N, 2)`` residuals of :func:`evaluate` without their Jacobian: pixels, or for
    ``kind="angle"`` the angle components in radians (which the fits divide by the model's
    central angle per pixel).

    Examples
    --------
    >>> from camchar.calib import PinholeBrown
    >>> from camchar.targets import Board
    >>> cam, rt = PinholeBrown((640, 480), 500.0, 500.0, 320.0, 240.0), np.array([[0.1, -0.2, 0, -0.1, -0.07, 0.6]])
    >>> data = synthetic_data(cam, Board("chessboard", 9, 6, 0.026), rt)
    >>> float(residuals(cam.with_params(cam.params + [0, 0, 1, 0, 0, 0, 0, 0, 0]), rt, data)[0, 0])
    1.0
    """
    pc = transform_points(poses, data.view, data.object_points)
    if kind == "pixel":
        return model.project(pc) - data.pixels
    if kind == "angle":
        from camchar.calib.polyangle import angles_from_rays

        return _angle_residual(model.angles(data.pixels), angles_from_rays(pc))[0]
    raise InputError(f"unknown residual kind {kind!r}")


def normal_matrix(model: CameraModel, poses: np.ndarray, data: CalibData, kind: str = "pixel",
                  free: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The ``(N, 2)`` residuals and the dense normal matrix ``J^T J`` ``(F + 6 V, F + 6 V)`` of
    :func:`evaluate`'s Jacobian (free model parameters first, then each view's pose), built
    from its blocks without forming ``J``."""
    free = np.ones(model.params.size, bool) if free is None else np.asarray(free, bool)
    r, d_par, d_pose = _residual_blocks(model, poses, data, kind)
    nf, V = int(free.sum()), data.n_views
    N = _view_gram(data.view, V, np.concatenate([d_par[:, :, free], d_pose], axis=2))
    M = np.zeros((nf + 6 * V, nf + 6 * V))
    M[:nf, :nf] = N[:, :nf, :nf].sum(axis=0)
    for v in range(V):
        sl = slice(nf + 6 * v, nf + 6 * v + 6)
        M[sl, sl] = N[v, nf:, nf:]
        M[:nf, sl] = N[v, :nf, nf:]
        M[sl, :nf] = N[v, nf:, :nf]
    return r, M


def _view_sums(view, n_views, x):
    """Sum ``x`` (N, ...) over the points of each view."""
    if view.size and np.all(np.diff(view) >= 0):
        starts = np.searchsorted(view, np.arange(n_views))
        out = np.add.reduceat(x, np.minimum(starts, view.size - 1), axis=0)
        out[np.bincount(view, minlength=n_views) == 0] = 0.0
        return out
    out = np.zeros((n_views,) + x.shape[1:])
    np.add.at(out, view, x)
    return out


def _view_gram(view, n_views, M):
    """Per view, ``sum M_n^T M_n`` over its points: ``(V, k, k)`` from ``M`` ``(N, 2, k)``.

    With ``M = [d_pose | d_camera | r]`` one call gives every block the normal equations need
    (pose-pose, pose-camera, camera-camera, both gradients and the cost). Views whose points
    are contiguous (the usual order) take one small matrix product each instead of a batched
    per-point product and a segmented sum."""
    k = M.shape[2]
    M2 = M.reshape(-1, k)
    out = np.zeros((n_views, k, k))
    if view.size and np.all(np.diff(view) >= 0):
        edges = 2 * np.searchsorted(view, np.arange(n_views + 1))
        for v in range(n_views):
            blk = M2[edges[v]:edges[v + 1]]
            if blk.size:
                out[v] = blk.T @ blk
        return out
    np.add.at(out, view, np.swapaxes(M, 1, 2) @ M)
    return out


def _solve6(A, b):
    """Batched solve of the 6x6 pose blocks, regularised so a view without information (all its
    points behind the camera in a trial step) gives a zero step instead of an error."""
    tr = np.trace(A, axis1=-2, axis2=-1)[..., None, None] / 6
    ok = np.isfinite(tr) & (tr > 0)
    A = np.where(ok, A, np.eye(6))
    b = np.where(np.isfinite(b), b, 0.0)
    x = np.linalg.solve(A + 1e-12 * np.where(ok, tr, 1.0) * np.eye(6), b)
    return np.where(ok, x, 0.0)


#: Most pose Gauss-Newton steps per evaluation of the variable-projection residual.
POSE_MAX_ITERS = 12


def _refine_poses(model, poses, data, kind, iters=4, min_iters=None, rtol=1e-9):
    """Damped Gauss-Newton on every view's pose at once (the poses' 6x6 blocks are independent).

    At least ``min_iters`` (default ``iters``) steps; then up to ``iters`` while some view's cost
    still falls by more than ``rtol`` relative (variable projection needs converged poses: a
    pose left short of its optimum makes the outer solver stop in a false minimum)."""
    min_iters = iters if min_iters is None else min_iters
    V = data.n_views
    lam = np.full(V, 1e-6)
    r, d_par, d_pose = _residual_blocks(model, poses, data, kind)
    cost = _view_sums(data.view, V, np.sum(r * r, axis=1))
    improved = np.full(V, np.inf)
    for it in range(iters):
        if it >= min_iters and not np.any(improved > rtol * np.maximum(cost, 1e-300)):
            break
        N = _view_gram(data.view, V, np.concatenate([d_pose, r[:, :, None]], axis=2))
        A, g = N[:, :6, :6], N[:, :6, 6]
        Ad = A + lam[:, None, None] * np.eye(6) * np.maximum(np.diagonal(A, axis1=1, axis2=2), 1e-30)[:, :, None]
        step = _solve6(Ad, g[..., None])[..., 0]
        trial = poses - step
        r2, dp2, dq2 = _residual_blocks(model, trial, data, kind)
        c2 = _view_sums(data.view, V, np.sum(np.where(np.isfinite(r2), r2, 1e3) ** 2, axis=1))
        better = c2 <= cost
        improved = np.where(better, cost - c2, 0.0)
        lam = np.where(better, lam * 0.1, lam * 10)
        if better.all():  # the usual case: no per-point selection (three array copies) needed
            poses, r, d_par, d_pose = trial, r2, dp2, dq2
        else:
            poses = np.where(better[:, None], trial, poses)
            pm = better[data.view]
            r = np.where(pm[:, None], r2, r)
            d_par = np.where(pm[:, None, None], dp2, d_par)
            d_pose = np.where(pm[:, None, None], dq2, d_pose)
        cost = np.where(better, c2, cost)
    return poses, r, d_par, d_pose


#: Joint Levenberg-Marquardt (:func:`_fit_joint`): most trial steps before it hands over to
#: variable projection (``max_nfev`` of :func:`fit_bundle` bounds that one).
LM_MAX_ITERS = 100
#: The damping to start from (times the normal matrix's diagonal) and its greatest cut after a
#: good step. Nielsen's 1e-3 and 1/3 creep on the polynomial angle models, whose monomials are
#: strongly correlated (a direction whose eigenvalue is far below its diagonal stays damped
#: for many steps); a failed step doubles the damping (and the doubling), so a bold start
#: costs little where the start is poor.
LM_LAMBDA0, LM_MIN_SHRINK = 1e-6, 0.01


def _normal_equations(model, poses, data, kind, free):
    """The blocks of the normal equations ``J^T J``, ``J^T r`` of the joint problem (per view
    the pose block ``A`` (V, 6, 6) and ``B`` (V, 6, F) and the pose gradient ``a`` (V, 6);
    summed over views the camera block ``C`` (F, F) and gradient ``c`` (F,)), and the cost
    ``0.5 r^T r``. Non-finite residuals (a point behind the camera)
    count as 1000 with zero derivatives, as in :func:`fit_bundle`'s other methods."""
    r, d_par, d_pose = _residual_blocks(model, poses, data, kind)
    d_c = d_par if free.all() else d_par[:, :, free]
    N = _view_gram(data.view, data.n_views, np.concatenate([d_pose, d_c, r[:, :, None]], axis=2))
    if not np.isfinite(N).all():  # checked on the small sums: a non-finite entry reaches them
        bad = ~(np.isfinite(r).all(axis=1) & np.isfinite(d_c).all(axis=(1, 2)) & np.isfinite(d_pose).all(axis=(1, 2)))
        r = np.where(bad[:, None], 1e3, r)
        d_c = np.where(bad[:, None, None], 0.0, d_c)
        d_pose = np.where(bad[:, None, None], 0.0, d_pose)
        N = _view_gram(data.view, data.n_views, np.concatenate([d_pose, d_c, r[:, :, None]], axis=2))
    nf = d_c.shape[2]
    blocks = {"A": N[:, :6, :6], "B": N[:, :6, 6:6 + nf], "a": N[:, :6, -1],
              "C": N[:, 6:6 + nf, 6:6 + nf].sum(axis=0), "c": N[:, 6:6 + nf, -1].sum(axis=0)}
    return blocks, 0.5 * float(np.sum(r * r))


def _damped_step(nb, lam, dp, dc):
    """The Levenberg-Marquardt step ``(d_pose (V, 6), d_camera (F,))`` of the normal equations
    ``nb`` damped by ``lam`` times the scales ``dp`` (V, 6) and ``dc`` (F,), with the poses
    eliminated (Schur complement: the reduced camera system, Triggs et al. 2000, sec. 6.1)."""
    A = nb["A"] + lam * dp[:, :, None] * np.eye(6)
    X = _solve6(A, np.concatenate([nb["B"], nb["a"][:, :, None]], axis=2))  # A^-1 [B a]
    Bt = np.swapaxes(nb["B"], 1, 2)
    S = nb["C"] + lam * np.diag(dc) - np.einsum("vfi,vig->fg", Bt, X[:, :, :-1])
    s = nb["c"] - np.einsum("vfi,vi->f", Bt, X[:, :, -1])
    d = np.sqrt(np.maximum(np.diag(S), 1e-300))
    try:
        step_c = -np.linalg.solve(S / np.outer(d, d), s / d) / d
    except np.linalg.LinAlgError:
        step_c = -np.linalg.lstsq(S / np.outer(d, d), s / d, rcond=None)[0] / d
    step_p = -(X[:, :, -1] + X[:, :, :-1] @ step_c)
    return step_p, step_c


def _gauss_newton_gain(nb, dp, dc) -> float:
    """The decrease of the cost that the (barely damped) Gauss-Newton step predicts: the
    convergence test (a heavily damped step is short and predicts little anywhere)."""
    step_p, step_c = _damped_step(nb, 1e-10, dp, dc)
    gain = -0.5 * float(np.sum(nb["a"] * step_p) + nb["c"] @ step_c)
    return gain if np.isfinite(gain) else np.inf


def _fit_joint(model, poses, data, kind, free, max_iters, ftol, xtol=1e-12, gtol=1e-12):
    """Levenberg-Marquardt on the camera parameters and every pose at once, each step solved
    through the reduced camera system (:func:`_damped_step`); Marquardt's scaling by the
    normal matrix's diagonal (its largest value so far, as MINPACK does) and Nielsen's damping
    update from the gain ratio (Madsen, Nielsen and Tingleff 2004, sec. 3.2).

    Converged (``status`` 1) when a step is short (it lowers the cost by less than ``ftol``
    relative, or its scaled length is below ``xtol`` of the scaled parameters) or refused, and
    the Gauss-Newton step predicts a decrease below ``ftol`` relative (:func:`_gauss_newton_gain`:
    a step that is short only because it is damped does not count); 3 when the scaled gradient
    is below ``gtol``; 0 when ``max_iters`` trial steps ran out, -1 when the damping ran away."""
    p_all = model.params.copy()
    x = p_all[free].copy()
    poses = np.asarray(poses, float).copy()

    def model_of(xc):
        p = p_all.copy()
        p[free] = xc
        return model.with_params(p)

    m = model_of(x)
    nb, cost = _normal_equations(m, poses, data, kind, free)
    dp = np.maximum(np.diagonal(nb["A"], axis1=1, axis2=2), 0.0)
    dc = np.maximum(np.diag(nb["C"]), 0.0)
    lam, nu, nfev, status, message = LM_LAMBDA0, 2.0, 1, 0, "the most iterations were reached"
    for _ in range(max_iters):
        g_scaled = max(float(np.max(np.abs(nb["a"]) / np.sqrt(np.maximum(dp, 1e-300)), initial=0.0)),
                       float(np.max(np.abs(nb["c"]) / np.sqrt(np.maximum(dc, 1e-300)), initial=0.0)))
        if g_scaled <= gtol * max(np.sqrt(2 * cost), 1e-300):
            status, message = 3, "the gradient is below gtol"
            break
        fl = 1e-12 * max(float(dp.max(initial=0.0)), float(dc.max(initial=0.0)), 1e-300)
        sp_, sc_ = np.maximum(dp, fl), np.maximum(dc, fl)
        step_p, step_c = _damped_step(nb, lam, sp_, sc_)
        if not (np.all(np.isfinite(step_p)) and np.all(np.isfinite(step_c))):
            lam, nu = lam * nu, nu * 2
            continue
        # predicted decrease of the undamped quadratic model: -g.d/2 + lam d.D.d/2
        g_d = float(np.sum(nb["a"] * step_p) + nb["c"] @ step_c)
        dDd = float(np.sum(sp_ * step_p**2) + sc_ @ step_c**2)
        predicted = -0.5 * g_d + 0.5 * lam * dDd
        x_new, poses_new = x + step_c, poses + step_p
        m_new = model_of(x_new)
        nb_new, cost_new = _normal_equations(m_new, poses_new, data, kind, free)
        nfev += 1
        rho = (cost - cost_new) / predicted if predicted > 0 else -1.0
        scaled_step = np.sqrt(dDd)
        scaled_x = np.sqrt(float(np.sum(sp_ * poses**2) + sc_ @ x**2))
        if rho > 0 and np.isfinite(cost_new):
            actual = cost - cost_new
            x, poses, m, nb, cost = x_new, poses_new, m_new, nb_new, cost_new
            dp = np.maximum(dp, np.diagonal(nb["A"], axis1=1, axis2=2))
            dc = np.maximum(dc, np.diag(nb["C"]))
            lam *= max(LM_MIN_SHRINK, 1 - (2 * rho - 1) ** 3)
            nu = 2.0
            small = (actual <= ftol * cost and predicted <= ftol * cost) or scaled_step <= xtol * (scaled_x + xtol)
            if small and _gauss_newton_gain(nb, sp_, sc_) <= ftol * max(cost, 1e-300):
                status, message = 1, "the Gauss-Newton step would lower the cost by less than ftol"
                break
        else:
            # A step refused at the optimum (rounding) or under heavy damping: the undamped
            # model tells which.
            if _gauss_newton_gain(nb, sp_, sc_) <= ftol * max(cost, 1e-300):
                status, message = 1, "the Gauss-Newton step would lower the cost by less than ftol"
                break
            if lam > 1e30:
                status, message = -1, "no step lowers the cost"
                break
            lam, nu = lam * nu, nu * 2
    return m, poses, {"nfev": nfev, "cost": cost, "status": status, "message": message, "method": "joint"}


def fit_bundle(model: CameraModel, poses: np.ndarray, data: CalibData, kind: str = "pixel",
               free: np.ndarray | None = None, max_nfev: int = 100, ftol: float = 1e-10,
               method: str = "joint"):
    """Levenberg-Marquardt fit of the free model parameters jointly with all view poses.

    ``method="joint"`` (default) steps in the camera parameters and every pose at once and
    solves each step through the reduced camera system (the poses' 6x6 blocks eliminated, as
    a sparse bundle adjuster does; :func:`_fit_joint`): one evaluation of the residuals and
    their Jacobian per trial step. It stops with ``status`` 0 when it is still descending after
    :data:`LM_MAX_ITERS` steps (a model that cannot hold the lens, sliding down a degenerate
    valley). Should its steps keep failing (``status`` -1) the fit goes on with
    ``method="schur"`` from where it stopped: there every view's
    pose is refined by a batched 6x6 Gauss-Newton at each evaluation, and ``least_squares``
    (MINPACK LM) sees the residual as a function of the camera parameters with the projected
    Jacobian ``(I - J_p J_p^+) J_c`` (variable projection, Kaufman's form), slower per step
    but sure-footed far from the optimum. ``method="sparse"`` hands the whole block-sparse
    Jacobian (CSR) to the trust-region solver with an LSMR inner solver (slowest, same result).

    Returns
    -------
    model : CameraModel
        With the fitted parameters.
    poses : (V, 6) ndarray
    info : dict
        ``nfev``, ``cost`` (half the sum of squared residuals), ``status``, ``message``,
        ``method``.

    References
    ----------
    - Madsen, K., Nielsen, H. B. and Tingleff, O. (2004). Methods for non-linear least squares
      problems, 2nd ed., IMM, DTU (Levenberg-Marquardt, Nielsen's damping update).
    - Triggs, B. et al. (2000). Bundle adjustment - a modern synthesis (reduced camera system).
    """
    free = np.ones(model.params.size, bool) if free is None else np.asarray(free, bool)
    if method == "joint" and int(free.sum()) > 0:
        m, ps, info = _fit_joint(model, poses, data, kind, free, LM_MAX_ITERS, ftol)
        if info["status"] >= 0 and np.all(np.isfinite(m.params)):
            return m, ps, info  # converged, or still descending after LM_MAX_ITERS steps (status 0)
        model, poses, method = m, ps, "schur"  # its steps kept failing: go on from where it stopped
    p_all = model.params.copy()
    nf = int(free.sum())
    V = data.n_views
    poses = np.asarray(poses, float).copy()
    if method == "sparse" or nf == 0:
        return _fit_sparse(model, poses, data, kind, free, max_nfev, ftol)

    # Each evaluation starts its pose refinement from the poses of the best camera seen so far:
    # the solver's rejected trial steps must not drag the poses into another basin.
    state = {"poses": poses, "cost": np.inf}
    cache = {}

    def model_of(x):
        p = p_all.copy()
        p[free] = x
        return model.with_params(p)

    def compute(x):
        if "x" in cache and np.array_equal(cache["x"], x):
            return cache["r"], cache["J"]
        m = model_of(x)
        ps, r, d_par, d_pose = _refine_poses(m, state["poses"], data, kind, iters=POSE_MAX_ITERS,
                                             min_iters=state.get("iters", 4))
        state["iters"] = 2  # warm-started poses need fewer steps (more while still improving)
        c = float(np.sum(r * r)) if np.all(np.isfinite(r)) else np.inf
        if c < state["cost"]:
            state["poses"], state["cost"] = ps, c
        d_c = d_par[:, :, free]
        N = _view_gram(data.view, V, np.concatenate([d_pose, d_c], axis=2))
        X = _solve6(N[:, :6, :6], N[:, :6, 6:])
        J = (d_c - d_pose @ X[data.view]).reshape(-1, nf)
        rr = np.where(np.isfinite(r), r, 1e3).reshape(-1)
        J = np.where(np.isfinite(J), J, 0.0)
        cache.update(x=x.copy(), r=rr, J=J)
        return rr, J

    from scipy.optimize import least_squares  # the fallback only: SciPy's optimize is slow to import

    sol = least_squares(lambda x: compute(x)[0], p_all[free], jac=lambda x: compute(x)[1], method="lm",
                        x_scale="jac", ftol=ftol, xtol=1e-12, gtol=1e-12, max_nfev=max_nfev)
    m = model_of(sol.x)
    ps, _, _, _ = _refine_poses(m, state["poses"], data, kind, iters=2)
    return m, ps, {"nfev": int(sol.nfev), "cost": float(sol.cost), "status": int(sol.status),
                   "message": str(sol.message), "method": "schur"}


def _fit_sparse(model, poses, data, kind, free, max_nfev, ftol):
    p_all = model.params.copy()
    nf = int(free.sum())
    V = data.n_views
    cache = {}

    def unpack(x):
        p = p_all.copy()
        p[free] = x[:nf]
        return model.with_params(p), x[nf:].reshape(V, 6)

    def fun(x):
        m, ps = unpack(x)
        r, J, _ = evaluate(m, ps, data, kind, free)
        if not np.all(np.isfinite(r)):
            r = np.where(np.isfinite(r), r, 1e3)
        cache["x"], cache["J"] = x.copy(), J
        return r

    def jac(x):
        if "x" in cache and np.array_equal(cache["x"], x):
            return cache["J"]
        m, ps = unpack(x)
        return evaluate(m, ps, data, kind, free)[1]

    from scipy.optimize import least_squares

    x0 = np.concatenate([p_all[free], np.asarray(poses, float).reshape(-1)])
    sol = least_squares(fun, x0, jac=jac, method="trf", tr_solver="lsmr", x_scale="jac",
                        ftol=max(ftol, 1e-8), xtol=1e-10, gtol=1e-10, max_nfev=max_nfev,
                        tr_options={"atol": 1e-12, "btol": 1e-12})  # exact-enough inner solves
    m, ps = unpack(sol.x)
    return m, ps.copy(), {"nfev": int(sol.nfev), "cost": float(sol.cost), "status": int(sol.status),
                          "message": str(sol.message), "method": "sparse"}


class Refit(NamedTuple):
    """One subset's refit (:func:`refit_subsets`): the model (None when its fit failed), how it
    was found (``"one-step"``, ``"refit"``, ``"failed"``) and the poses of the views held out,
    fitted with that model (None when none were given)."""

    model: CameraModel | None
    how: str
    held_out_poses: np.ndarray | None = None


def _fit_residuals(model, poses, data, kind):
    """The residuals the fits minimise (:func:`_residual_blocks`'), without their Jacobians:
    pixels, or angles in units of the model's central angle per pixel."""
    r = residuals(model, poses, data, kind)
    return r / max(model.central_ifov()[0], 1e-300) if kind == "angle" else r


def _cost(model, poses, data, kind) -> float:
    r = _fit_residuals(model, poses, data, kind)
    return float(np.sum(r * r)) if np.all(np.isfinite(r)) else np.inf


def refit_subsets(model: CameraModel, poses: np.ndarray, data: CalibData, kind: str, free: np.ndarray,
                  subsets, held_out=None) -> list[Refit]:
    """The model refitted to each subset of views, starting from the optimum of all views.

    Leaving some views out moves the optimum little, so one Gauss-Newton step from the full
    optimum usually lands on the subset's optimum; the step needs one Jacobian for all
    subsets: per view, the Schur complement ``S_v = C_v - B_v^T A_v^-1 B_v`` of its pose block
    and the reduced gradient ``s_v``, then ``dp = -(sum S_v)^-1 sum s_v`` over the subset.
    The step is kept when the subset's cost falls by what the quadratic model predicts (within
    20 %, a trust-region gain ratio; the cost at the poses' first-order response first, then
    with the poses refined); otherwise (nearly degenerate parameters, as in OpenCV's
    rational model) the subset is refitted by :func:`fit_bundle` from the full optimum.

    Parameters
    ----------
    subsets : sequence of (K,) int arrays
        View indices of each subset.
    held_out : sequence of int arrays, optional
        Per subset, views whose poses are to be fitted with its model (cross-validation's test
        views): from their first-order response to the model's change (``-A_v^-1 B_v dp``),
        then refined as :func:`fit_poses` does.

    Returns
    -------
    list of Refit
        Per subset: the refitted model and ``"one-step"`` or ``"refit"`` (``None, "failed"``
        where the subset's own fit fails too), and the held-out views' poses.

    References
    ----------
    - Triggs, B. et al. (2000). Bundle adjustment - a modern synthesis. Vision Algorithms:
      Theory and Practice, LNCS 1883 (reduced camera system).
    - Nocedal, J. and Wright, S. (2006). Numerical Optimization, 2nd ed., ch. 4 (gain ratio).
    """
    free = np.asarray(free, bool)
    poses = np.asarray(poses, float)
    V = data.n_views
    r, d_par, d_pose = _residual_blocks(model, poses, data, kind)
    d_c = d_par[:, :, free]
    nf = d_c.shape[2]
    N = _view_gram(data.view, V, np.concatenate([d_pose, d_c, r[:, :, None]], axis=2))
    A, B, C = N[:, :6, :6], N[:, :6, 6:6 + nf], N[:, 6:6 + nf, 6:6 + nf]
    a, c = N[:, :6, -1], N[:, 6:6 + nf, -1]
    cost_v = N[:, -1, -1] / 2
    X = _solve6(A, np.concatenate([B, a[:, :, None]], axis=2))  # A^-1 [B a]
    S = C - np.swapaxes(B, 1, 2) @ X[:, :, :-1]
    g = c - (np.swapaxes(B, 1, 2) @ X[:, :, -1:])[:, :, 0]
    out = []
    for i, sub in enumerate(subsets):
        fitted, how = _refit_one(model, poses, data, kind, free, np.asarray(sub), S, g, X, cost_v)
        test_poses = None
        if held_out is not None and fitted is not None:
            test = np.asarray(held_out[i])
            dtest = data.subset_views(test)
            step = fitted.params[free] - model.params[free]
            start = poses[test] - X[test, :, :-1] @ step
            # the response is first-order: where the model moved far (an overfitted order), the
            # poses of the full fit may be the better start
            test_poses = fit_poses(fitted, min((start, poses[test]), key=lambda ps: _cost(fitted, ps, dtest, kind)),
                                   dtest, kind)
        out.append(Refit(fitted, how, test_poses))
    return out


def _refit_one(model, poses, data, kind, free, sub, S, g, X, cost_v):
    """:func:`refit_subsets` for one subset: ``(model or None, how)``."""
    dsub = data.subset_views(sub)
    St, gt = S[sub].sum(axis=0), g[sub].sum(axis=0)
    d = np.sqrt(np.maximum(np.diag(St), 1e-300))
    try:
        step = -np.linalg.lstsq(St / np.outer(d, d), gt / d, rcond=None)[0] / d
    except np.linalg.LinAlgError:  # non-finite blocks (a view with points behind the camera)
        step = np.full(int(free.sum()), np.nan)
    if np.all(np.isfinite(step)):
        predicted = -0.5 * float(gt @ step)
        p = model.params.copy()
        p[free] += step
        m1 = model.with_params(p)
        # The poses at their first-order response to the step (-A^-1 B dp): where the cost
        # there already falls as predicted the step holds (re-optimised poses could only
        # lower it further); otherwise the poses are refined and the step checked again.
        start = poses[sub] - X[sub, :, :-1] @ step
        c0 = float(cost_v[sub].sum())
        for iters in (0, POSE_MAX_ITERS):
            r1 = (_fit_residuals(m1, start, dsub, kind) if iters == 0 else
                  _refine_poses(m1, start, dsub, kind, iters=iters, min_iters=1)[1])
            actual = c0 - 0.5 * float(np.sum(r1 * r1)) if np.all(np.isfinite(r1)) else -np.inf
            if predicted <= 1e-12 * max(c0, 1e-300) or 0.8 <= actual / predicted <= 1.2:
                return m1, "one-step"
    try:
        return fit_bundle(model, poses[sub], dsub, kind, free)[0], "refit"
    except (np.linalg.LinAlgError, ValueError):  # the subset determines nothing: left out
        return None, "failed"


def fit_poses(model: CameraModel, poses: np.ndarray, data: CalibData, kind: str = "pixel") -> np.ndarray:
    """Refit only the view poses with the model fixed (used for held-out views): up to 15
    Gauss-Newton steps, fewer once no view's cost falls by 1e-7 of itself (the residuals are
    then within 1e-7 relative of their optimum; held-out poses start close to it)."""
    ps, _, _, _ = _refine_poses(model, np.asarray(poses, float), data, kind, iters=15, min_iters=1, rtol=1e-7)
    return ps


def covariance(model: CameraModel, poses: np.ndarray, data: CalibData, kind: str = "pixel",
               free: np.ndarray | None = None):
    """Covariance of the model parameters at the optimum, scaled by the residual variance.

    Returns
    -------
    cov : (P, P) ndarray
        Over *all* model parameters; rows and columns of fixed ones are NaN.
    sigma2 : float
        Residual variance per coordinate, ``SSR / (m - n)``.
    cond : float
        Condition number of the normal matrix (scaled), a warning sign when huge.
    """
    free = np.ones(model.params.size, bool) if free is None else np.asarray(free, bool)
    r, JTJ = normal_matrix(model, poses, data, kind, free)
    m, n = r.size, JTJ.shape[0]
    dof = max(m - n, 1)
    sigma2 = float(np.sum(r * r)) / dof
    d = np.sqrt(np.maximum(np.diag(JTJ), 1e-300))
    Ns = JTJ / np.outer(d, d)
    P = model.params.size
    cov = np.full((P, P), np.nan)
    if not np.all(np.isfinite(Ns)):
        # a degenerate fit (e.g. points projecting outside the model's domain): no honest
        # covariance exists; NaN standard deviations and an infinite condition number say so
        return cov, sigma2, float("inf")
    try:
        ev = np.linalg.eigvalsh(Ns)
        cond = float(ev[-1] / ev[0]) if ev[0] > 0 else float("inf")
        try:
            inv = np.linalg.inv(Ns)
        except np.linalg.LinAlgError:
            inv = np.linalg.pinv(Ns)
    except np.linalg.LinAlgError:
        return cov, sigma2, float("inf")
    C = inv / np.outer(d, d) * sigma2
    fi = np.flatnonzero(free)
    nf = fi.size
    cov[np.ix_(fi, fi)] = C[:nf, :nf]
    return cov, sigma2, cond
