"""Projection uncertainty of a fitted camera model: how far a pixel's projection may be off.

The fitted intrinsics and board poses carry the noise of the observations. Following Kogan's
"mean-frames" method (mrcal's ``projection_uncertainty(method="mean-pcam")``), a pixel ``q`` is
unprojected by the fitted model to the point ``p`` at the working distance in the camera frame
(the calibration's reference frame), ``p`` is expressed in every board frame ``i`` by the fitted
pose, ``p_i = T_i^-1 p``, and the perturbed calibration maps it back through the perturbed
poses and averages, ``p' = mean_i T_i' p_i``, then projects with the perturbed intrinsics,
``q' = project(p', theta')``. To first order

    dq/db = [ dq/dtheta ,  (1/V) dq/dp  dT_i(p_i)/d pose_i  (i = 1..V) ]

over the state ``b`` = (free intrinsics, the six pose parameters of each view), and
``Var(q) = dq/db Var(b) dq/db^T``. The state covariance comes from the fit's Jacobian
(:func:`camchar.calib.bundle.evaluate`, pixel or angle residuals alike):
``Var(b) = s^2 (J^T J)^-1`` with ``s^2 = SSR / (m - n)``; for mrcal's fits, whose cost also
holds regularisation terms, ``Var(b) = s^2 A^-1 J_obs^T J_obs A^-1`` with
``A = J_obs^T J_obs + J_reg^T J_reg`` and mrcal's own noise estimate (the variance of the
board residuals), as mrcal computes it. The poses' part matters: ``FitResult.cov`` (the
intrinsics marginalised over the poses) alone misses the correlation between the intrinsics
and the poses that the averaged frames carry. The normal matrix is solved in its arrow form,
the 6x6 pose blocks eliminated (Schur complement onto the intrinsics, as in the fit), so the
cost grows linearly with the number of views. At infinity only the rotations act (the point
is a direction). The reported figure is mrcal's ``worstdirection-stdev``: the square root of the
largest eigenvalue of the 2x2 ``Var(q)``, in pixels.

This is the *sampling* uncertainty of the calibration (what more or better views would
reduce), not the error of an unsuitable lens model.

References
----------
- Kogan, D. mrcal documentation: "Projection uncertainty"
  (https://mrcal.secretsauce.net/uncertainty.html) and "Estimating input noise"
  (https://mrcal.secretsauce.net/formulation.html).
- Hartley, R. and Zisserman, A. (2004). Multiple View Geometry, 2nd ed., section 5.2
  (forward propagation of covariance).
- Triggs, B. et al. (2000). Bundle adjustment - a modern synthesis. LNCS 1883 (covariance of
  the bundle's state).

Examples
--------
>>> import numpy as np
>>> from camchar.calib import PinholeBrown
>>> from camchar.calib.bundle import synthetic_data
>>> from camchar.calib.calibrate import calibrate
>>> from camchar.targets import Board
>>> cam = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=321.0, cy=238.0, k1=-0.2, k2=0.05)
>>> rng = np.random.default_rng(1)
>>> poses = np.array([[*rng.normal(0, 0.35, 3), -0.1, -0.07, rng.uniform(0.35, 0.6)] for _ in range(10)])
>>> data = synthetic_data(cam, Board("chessboard", 9, 6, 0.026), poses, noise_px=0.2)
>>> fit = calibrate(data, ["heikkila"], cross_validate=False).fits["heikkila"]
>>> s = uncertainty_summary(fit)
>>> bool(0.4 < s["distance_m"] < 0.6), bool(s["at_distance"]["centre_px"] < s["at_distance"]["corner_max_px"])
(True, True)
>>> sd = projection_uncertainty(fit, [[320.0, 240.0], [0.0, 0.0]], distance_m=np.inf)
>>> sd.shape, bool(np.all(sd > 0))
((2,), True)
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from camchar.calib.bundle import _residual_blocks, _view_gram
from camchar.calib.geometry import rotation_matrix, transform_jacobian, transform_points
from camchar.errors import InputError

__all__ = ["projection_uncertainty", "uncertainty_map", "uncertainty_summary", "uncertainty_record", "working_distance",
           "state_covariance", "PRIORS"]

WHAT = "worstdirection-stdev"
METHOD = "mean-frames"


# --- the state covariance ---------------------------------------------------------------
def _mrcal_inputs(fit):
    """mrcal's optimisation inputs at the fitted optimum (the problem ``fit_mrcal`` solved)."""
    from camchar.calib.mrcal_fit import _board_observations

    data, board = fit.data, fit.data.meta.get("board")
    if board is None:
        raise InputError("the mrcal fit's data lost its board (data.meta['board']): its regularisation "
                         "cannot be rebuilt")
    V = data.n_views
    idx = np.column_stack([np.arange(V), np.zeros(V), -np.ones(V)]).astype(np.int32)
    return dict(
        intrinsics=np.asarray(fit.model.params, float)[None, :].copy(), rt_cam_ref=np.zeros((0, 6)),
        rt_ref_frame=np.asarray(fit.rt_cam_board, float).copy(), points=None,
        observations_board=_board_observations(data, board), indices_frame_camintrinsics_camextrinsics=idx,
        observations_point=None, indices_point_camintrinsics_camextrinsics=None,
        lensmodel=fit.model.lensmodel, imagersizes=np.array([data.image_size], dtype=np.int32),
        calibration_object_spacing=float(board.spacing_m), calobject_warp=None,
        do_optimize_intrinsics_core=True, do_optimize_intrinsics_distortions=True,
        do_optimize_extrinsics=False, do_optimize_frames=True, do_optimize_calobject_warp=False,
        do_apply_outlier_rejection=False, do_apply_regularization=True, verbose=False,
    )


def _mrcal_prior(fit, r_obs):
    """mrcal's regularisation rows (unpacked state: intrinsics then frames) and its noise estimate."""
    from camchar.calib.mrcal_model import _mrcal

    mrcal = _mrcal()
    inputs = _mrcal_inputs(fit)
    _, _, Jp, _ = mrcal.optimizer_callback(**inputs, no_factorization=True)
    nb = mrcal.num_measurements_boards(**inputs)
    nreg = mrcal.num_measurements_regularization(**inputs)
    scale = np.ones(Jp.shape[1])
    mrcal.unpack_state(scale, **inputs)  # b = D b*: dx/db = dx/db* / D
    J_reg = Jp[nb:nb + nreg].toarray() / scale[None, :]
    return J_reg, float(np.var(r_obs))


#: Per lens-model name: ``prior(fit, residuals) -> (J_reg (k, n) or None, s^2 or None)`` for fits
#: whose cost holds more than the observations (None for ``s^2``: the fit's ``SSR / (m - n)``).
PRIORS: dict[str, Callable] = {"mrcal": _mrcal_prior}


class _State:
    """The fit's normal matrix in arrow form, factored by eliminating the 6x6 pose blocks
    (Schur complement onto the intrinsics), and the noise variance ``s^2``: enough to
    propagate any ``dF/db``. A prior's rows touch the intrinsics only (mrcal's regularisation)."""

    def __init__(self, fit):
        free = np.asarray(fit.free, bool)
        self.V = V = fit.data.n_views
        r, d_par, d_pose = _residual_blocks(fit.model, np.asarray(fit.rt_cam_board, float), fit.data, fit.kind)
        d_c = d_par[:, :, free]
        self.nf = nf = d_c.shape[2]
        self.n = n = nf + 6 * V
        N = _view_gram(fit.data.view, V, np.concatenate([d_c, d_pose], axis=2))
        C = N[:, :nf, :nf].sum(axis=0)
        self.B = N[:, :nf, nf:]  # (V, nf, 6) camera-pose blocks
        D = N[:, nf:, nf:]  # (V, 6, 6) pose blocks
        r = r.reshape(-1)
        prior = PRIORS.get(fit.model.name)
        J_reg, s2 = prior(fit, r) if prior is not None else (None, None)
        self.s2 = float(r @ r) / max(r.size - n, 1) if s2 is None else s2
        self.J_reg = None
        if J_reg is not None:
            if np.any(J_reg[:, nf:]):
                raise InputError("a prior on the board poses is not supported")
            self.J_reg = J_reg[:, :nf]
            C = C + self.J_reg.T @ self.J_reg
        self.finite = bool(np.all(np.isfinite(C)) and np.all(np.isfinite(N)))
        if not self.finite:
            return
        self.Dinv = np.linalg.pinv(D, hermitian=True)
        S = C - ((self.B @ self.Dinv) @ np.swapaxes(self.B, 1, 2)).sum(axis=0)
        self.d = d = np.sqrt(np.maximum(np.diag(S), 1e-300))
        Ss = S / np.outer(d, d)
        try:  # the inverse through the Cholesky factor (the camera block is small)
            Linv = np.linalg.inv(np.linalg.cholesky(Ss))
            self.inv = Linv.T @ Linv
        except np.linalg.LinAlgError:  # singular: some direction is not determined
            self.inv = np.linalg.pinv(Ss, hermitian=True)

    def _solve_cam(self, b):
        return (self.inv @ (b / self.d[:, None])) / self.d[:, None]

    def solve(self, R: np.ndarray):
        """``A^-1 R`` for ``R`` ``(n, k)``, as the intrinsics part ``(nf, k)`` and the pose part
        ``(V, 6, k)``."""
        nf, V = self.nf, self.V
        rc, rp = R[:nf], R[nf:].reshape(V, 6, -1)
        y = self.Dinv @ rp
        xc = self._solve_cam(rc - (self.B @ y).sum(axis=0))
        xp = self.Dinv @ (rp - np.swapaxes(self.B, 1, 2) @ xc[None])
        return xc, xp

    def propagate(self, G: np.ndarray) -> np.ndarray:
        """``G Var(b) G^T`` for ``G`` ``(k, n)``: ``s^2 G A^-1 G^T`` or, with a prior,
        ``s^2 (G A^-1 G^T - (J_reg x)^T (J_reg x))`` (``x = A^-1 G^T``), i.e.
        ``s^2 A^-1 J_obs^T J_obs A^-1`` between the ``G``."""
        if not self.finite:
            return np.full((G.shape[0], G.shape[0]), np.nan)
        xc, xp = self.solve(G.T)
        X = np.concatenate([xc, xp.reshape(6 * self.V, -1)], axis=0)
        out = G @ X
        if self.J_reg is not None:
            Y = self.J_reg @ xc
            out = out - Y.T @ Y
        return self.s2 * out

    def propagate_2x2(self, G: np.ndarray, chunk: int = 512) -> np.ndarray:
        """The ``(k, 2, 2)`` diagonal blocks of :meth:`propagate` for ``G`` ``(k, 2, n)``."""
        out = np.full((G.shape[0], 2, 2), np.nan)
        if not self.finite:
            return out
        for a in range(0, G.shape[0], chunk):
            Gc = G[a:a + chunk]
            k = Gc.shape[0]
            xc, xp = self.solve(Gc.reshape(2 * k, self.n).T)
            X = np.concatenate([xc, xp.reshape(6 * self.V, -1)], axis=0).T.reshape(k, 2, self.n)
            v = np.einsum("kin,kjn->kij", Gc, X)
            if self.J_reg is not None:
                Y = (self.J_reg @ xc).T.reshape(k, 2, -1)
                v = v - np.einsum("kir,kjr->kij", Y, Y)
            out[a:a + chunk] = self.s2 * v
        return out


def state_covariance(fit) -> np.ndarray:
    """Joint covariance of the fit's state: free intrinsics, then each view's ``(rvec, t)``.

    Parameters
    ----------
    fit : camchar.calib.result.FitResult
        (anything with ``model, poses, data, kind, free``).

    Returns
    -------
    (P_free + 6 V, P_free + 6 V) ndarray
        Its intrinsics block is ``fit.cov`` over the free parameters (for fits without
        regularisation).

    References
    ----------
    - Kogan, D. mrcal documentation, "Projection uncertainty" (propagating input noise).

    Examples
    --------
    >>> import numpy as np
    >>> from camchar.calib import PinholeBrown
    >>> from camchar.calib.bundle import synthetic_data, fit_bundle, covariance
    >>> from camchar.calib.heikkila1997 import Fitted
    >>> from camchar.targets import Board
    >>> cam = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=320.0, cy=240.0)
    >>> poses = np.array([[0.3, -0.2, 0.0, -0.1, -0.07, 0.5], [-0.3, 0.2, 0.1, -0.1, -0.07, 0.6],
    ...                   [0.1, 0.4, 0.0, -0.1, -0.07, 0.5]])
    >>> data = synthetic_data(cam, Board("chessboard", 9, 6, 0.026), poses, noise_px=0.2)
    >>> free = np.array([True] * 4 + [False] * 5)
    >>> m, ps, _ = fit_bundle(cam, poses, data, free=free)
    >>> C = state_covariance(Fitted(m, ps, data, "pixel", free))
    >>> cov, _, _ = covariance(m, ps, data, "pixel", free)
    >>> C.shape, bool(np.allclose(C[:4, :4], cov[:4, :4]))
    ((22, 22), True)
    """
    st = _State(fit)
    return st.propagate(np.eye(st.n))


# --- the propagation --------------------------------------------------------------------
def working_distance(fit) -> float:
    """Median over the views of the distance (m) from the camera to the centroid of the view's
    observed board points: the distance mrcal's uncertainty is usually quoted at.

    Examples
    --------
    >>> import numpy as np
    >>> from camchar.calib import PinholeBrown
    >>> from camchar.calib.bundle import synthetic_data
    >>> from camchar.calib.heikkila1997 import Fitted
    >>> cam = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=320.0, cy=240.0)
    >>> pts = np.array([[-0.1, -0.1, 0.0], [0.1, -0.1, 0.0], [0.1, 0.1, 0.0], [-0.1, 0.1, 0.0]])
    >>> poses = np.array([[0, 0, 0, 0, 0, d] for d in (0.4, 0.5, 0.9)], float)
    >>> working_distance(Fitted(cam, poses, synthetic_data(cam, pts, poses)))
    0.5
    """
    data = fit.data
    pc = transform_points(np.asarray(fit.rt_cam_board, float), data.view, data.object_points)
    cnt = np.bincount(data.view, minlength=data.n_views)
    cen = np.stack([np.bincount(data.view, pc[:, k], minlength=data.n_views) for k in range(3)], axis=1)
    seen = cnt > 0
    return float(np.median(np.linalg.norm(cen[seen] / cnt[seen, None], axis=1)))


def _dq_db(fit, pixels: np.ndarray, distance_m: float):
    """``(N, 2, n)`` sensitivities of the mean-frames reprojection and the valid-pixel mask."""
    model = fit.model
    poses = np.asarray(fit.rt_cam_board, float)
    V = poses.shape[0]
    free = np.asarray(fit.free, bool)
    n_state = int(free.sum()) + 6 * V
    rays = model.unproject(pixels)
    ok = np.all(np.isfinite(rays), axis=1)
    G = np.full((pixels.shape[0], 2, n_state), np.nan)
    if not ok.any():
        return G, ok
    at_inf = not np.isfinite(distance_m)
    p = rays[ok] if at_inf else rays[ok] * float(distance_m)
    q, d_pts, d_par = model.project_jacobian(p)
    good = np.all(np.isfinite(q), axis=1) & np.all(np.abs(q - pixels[ok]) < 1e-3, axis=1)
    n = p.shape[0]
    R = rotation_matrix(poses[:, :3])
    rel = p[:, None, :] if at_inf else p[:, None, :] - poses[None, :, 3:]
    p_frame = np.einsum("vji,nvj->nvi", R, rel)  # R_i^T (p - t_i): the point in each board frame
    _, dT = transform_jacobian(poses, np.tile(np.arange(V), n), p_frame.reshape(-1, 3))
    dT = dT.reshape(n, V, 3, 6)
    if at_inf:
        dT[..., 3:] = 0.0  # a direction: the translations do not move it
    dq_pose = np.einsum("nij,nvjk->nivk", d_pts, dT) / V
    Gok = np.concatenate([d_par[:, :, free], dq_pose.reshape(n, 2, 6 * V)], axis=2)
    Gok[~good] = np.nan
    G[ok] = Gok
    ok[ok] = good
    return G, ok


def _worst_direction(cov: np.ndarray) -> np.ndarray:
    a, b, c = cov[..., 0, 0], cov[..., 0, 1], cov[..., 1, 1]
    return np.sqrt((a + c) / 2 + np.sqrt((a - c) ** 2 / 4 + b * b))


def _covariances(fit, pixels, distance_m, state=None):
    st = _State(fit) if state is None else state
    G, ok = _dq_db(fit, pixels, distance_m)
    cov = np.full((pixels.shape[0], 2, 2), np.nan)
    if ok.any():
        cov[ok] = st.propagate_2x2(G[ok])
    return cov


def _distance(fit, distance_m):
    if distance_m is None:
        return working_distance(fit)
    d = float(distance_m)
    if not d > 0:
        raise InputError(f"the working distance must be positive (or inf), got {distance_m}")
    return d


def projection_uncertainty(fit, pixels, distance_m: float | None = None, return_covariance: bool = False):
    """Worst-direction 1-sigma projection uncertainty (px) of pixels of a fitted model.

    Parameters
    ----------
    fit : camchar.calib.result.FitResult
        A fit from :func:`camchar.calib.calibrate.calibrate` (``.fits[name]``).
    pixels : (..., 2) array_like
        ``(col, row)``.
    distance_m : float, optional
        Range (m) of the observed point along the pixel's ray; ``np.inf`` for a point at
        infinity; default :func:`working_distance`.
    return_covariance : bool
        Also return the ``(..., 2, 2)`` covariances (px^2).

    Returns
    -------
    stdev_px : (...) ndarray
        ``sqrt`` of the largest eigenvalue of each covariance; NaN outside the model's valid
        region (no ray, or a ray that does not reproject).
    cov : (..., 2, 2) ndarray
        Only with ``return_covariance``.

    References
    ----------
    - Kogan, D. mrcal documentation, "Projection uncertainty" (mean-frames method,
      ``worstdirection-stdev``).

    Examples
    --------
    >>> import numpy as np
    >>> from camchar.calib import PinholeBrown
    >>> from camchar.calib.bundle import synthetic_data, fit_bundle
    >>> from camchar.calib.heikkila1997 import Fitted
    >>> from camchar.targets import Board
    >>> cam = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=320.0, cy=240.0)
    >>> poses = np.array([[0.3, -0.2, 0.0, -0.1, -0.07, 0.5], [-0.3, 0.2, 0.1, -0.1, -0.07, 0.6],
    ...                   [0.1, 0.4, 0.0, -0.1, -0.07, 0.5]])
    >>> data = synthetic_data(cam, Board("chessboard", 9, 6, 0.026), poses, noise_px=0.2)
    >>> free = np.array([True] * 4 + [False] * 5)
    >>> m, ps, _ = fit_bundle(cam, poses, data, free=free)
    >>> sd, cov = projection_uncertainty(Fitted(m, ps, data, "pixel", free), [[320.0, 240.0], [0.0, 0.0]],
    ...                                  return_covariance=True)
    >>> cov.shape, bool(sd[0] < sd[1])
    ((2, 2, 2), True)
    """
    px = np.asarray(pixels, float)
    if px.shape[-1] != 2:
        raise InputError(f"pixels must have shape (..., 2), got {px.shape}")
    cov = _covariances(fit, px.reshape(-1, 2), _distance(fit, distance_m))
    sd = _worst_direction(cov).reshape(px.shape[:-1])
    cov = cov.reshape(px.shape[:-1] + (2, 2))
    return (sd, cov) if return_covariance else sd


def uncertainty_map(fit, grid: tuple[int, int] = (32, 24), distance_m: float | None = None) -> dict:
    """Projection uncertainty over a regular pixel grid, for a report figure.

    Parameters
    ----------
    fit : camchar.calib.result.FitResult
    grid : (int, int)
        ``(nx, ny)`` grid points across and down, edge to edge (pixel 0 to ``w - 1``).
    distance_m : float, optional
        As in :func:`projection_uncertainty`.

    Returns
    -------
    dict
        ``cols`` ``(nx,)``, ``rows`` ``(ny,)``, ``pixels`` ``(ny, nx, 2)``, ``stdev_px``
        ``(ny, nx)`` (NaN outside the valid region), ``distance_m``, ``what``, ``method``.

    Examples
    --------
    >>> import numpy as np
    >>> from camchar.calib import PinholeBrown
    >>> from camchar.calib.bundle import synthetic_data, fit_bundle
    >>> from camchar.calib.heikkila1997 import Fitted
    >>> from camchar.targets import Board
    >>> cam = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=320.0, cy=240.0)
    >>> poses = np.array([[0.3, -0.2, 0.0, -0.1, -0.07, 0.5], [-0.3, 0.2, 0.1, -0.1, -0.07, 0.6],
    ...                   [0.1, 0.4, 0.0, -0.1, -0.07, 0.5]])
    >>> data = synthetic_data(cam, Board("chessboard", 9, 6, 0.026), poses, noise_px=0.2)
    >>> free = np.array([True] * 4 + [False] * 5)
    >>> m, ps, _ = fit_bundle(cam, poses, data, free=free)
    >>> u = uncertainty_map(Fitted(m, ps, data, "pixel", free), grid=(5, 4))
    >>> u["stdev_px"].shape, u["pixels"][-1, -1].tolist()
    ((4, 5), [639.0, 479.0])
    """
    nx, ny = (int(g) for g in grid)
    if nx < 2 or ny < 2:
        raise InputError(f"the uncertainty grid needs at least 2 x 2 points, got {grid}")
    cols, rows, pixels = _grid(fit.model.image_size, grid)
    d = _distance(fit, distance_m)
    sd = projection_uncertainty(fit, pixels, d)
    return {"cols": cols, "rows": rows, "pixels": pixels, "stdev_px": sd, "distance_m": d,
            "what": WHAT, "method": METHOD}


_CORNERS = ("top_left", "top_right", "bottom_left", "bottom_right")


def _grid(image_size, grid):
    """``(nx, ny)`` pixels edge to edge (pixel 0 to ``w - 1``): cols ``(nx,)``, rows ``(ny,)``,
    pixels ``(ny, nx, 2)``."""
    nx, ny = (int(g) for g in grid)
    w, h = image_size
    cols, rows = np.linspace(0, w - 1, nx), np.linspace(0, h - 1, ny)
    return cols, rows, np.stack(np.meshgrid(cols, rows), axis=-1)


def _centre_and_corners(image_size) -> np.ndarray:
    """``(5, 2)`` pixels: the image centre, then the corner pixels in :data:`_CORNERS` order."""
    w, h = image_size
    return np.array([[(w - 1) / 2, (h - 1) / 2], [0, 0], [w - 1, 0], [0, h - 1], [w - 1, h - 1]], float)


def _summary(d: float, distance_m: float | None, near: np.ndarray, far: np.ndarray) -> dict:
    """The :func:`uncertainty_summary` record from the centre and corner figures."""
    return {"what": WHAT, "method": METHOD, "distance_m": float(d),
            "distance_source": "median board distance" if distance_m is None else "given",
            "at_distance": _at(near), "at_infinity": _at(far)}


def _f(x):
    x = float(x)
    return x if np.isfinite(x) else None


def _at(sd: np.ndarray) -> dict:
    corners = {k: _f(v) for k, v in zip(_CORNERS, sd[1:])}
    finite = [v for v in corners.values() if v is not None]
    return {"centre_px": _f(sd[0]), "corners_px": corners, "corner_max_px": max(finite) if finite else None}


def uncertainty_summary(fit, distance_m: float | None = None) -> dict:
    """Centre and corner projection uncertainty at the working distance and at infinity.

    Parameters
    ----------
    fit : camchar.calib.result.FitResult
    distance_m : float, optional
        Working distance (m); default :func:`working_distance` (the median board distance).

    Returns
    -------
    dict
        Plain JSON-ready values (None where a pixel is outside the model's valid region)::

            {"what": "worstdirection-stdev", "method": "mean-frames",
             "distance_m": 0.47, "distance_source": "median board distance" | "given",
             "at_distance": {"centre_px": .., "corners_px": {"top_left": .., "top_right": ..,
                             "bottom_left": .., "bottom_right": ..}, "corner_max_px": ..},
             "at_infinity": {same keys}}

        The centre is pixel ``((w-1)/2, (h-1)/2)``, the corners the corner pixels' centres.

    References
    ----------
    - Kogan, D. mrcal documentation, "Projection uncertainty".

    Examples
    --------
    See the module docstring.
    """
    pix = _centre_and_corners(fit.model.image_size)
    d = _distance(fit, distance_m)
    st = _State(fit)
    near = _worst_direction(_covariances(fit, pix, d, st))
    far = _worst_direction(_covariances(fit, pix, np.inf, st))
    return _summary(d, distance_m, near, far)


def uncertainty_record(fit, grid: tuple[int, int] = (16, 12), distance_m: float | None = None) -> dict:
    """What ``calibration.json`` keeps of a fit's projection uncertainty (JSON-ready).

    The map over a ``grid`` at the working distance (``grid_px`` ``(M, 2)`` and ``stdev_px``
    ``(M,)``, None where a pixel has no ray, with its median and largest value) and the
    :func:`uncertainty_summary` (centre and corners, at the working distance and at infinity),
    from one state covariance.

    Examples
    --------
    >>> import numpy as np
    >>> from camchar.calib import PinholeBrown
    >>> from camchar.calib.bundle import Fitted, synthetic_data, fit_bundle
    >>> from camchar.targets import Board
    >>> cam = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=320.0, cy=240.0)
    >>> poses = np.array([[0.3, -0.2, 0.0, -0.1, -0.07, 0.5], [-0.3, 0.2, 0.1, -0.1, -0.07, 0.6],
    ...                   [0.1, 0.4, 0.0, -0.1, -0.07, 0.5]])
    >>> data = synthetic_data(cam, Board("chessboard", 9, 6, 0.026), poses, noise_px=0.2)
    >>> free = np.array([True] * 4 + [False] * 5)
    >>> m, ps, _ = fit_bundle(cam, poses, data, free=free)
    >>> r = uncertainty_record(Fitted(m, ps, data, "pixel", free), grid=(5, 4))
    >>> len(r["grid_px"]), r["summary"]["at_distance"]["centre_px"] <= r["max_px"]
    (20, True)
    """
    grid_px = _grid(fit.model.image_size, grid)[2].reshape(-1, 2)
    pix = _centre_and_corners(fit.model.image_size)
    d = _distance(fit, distance_m)
    st = _State(fit)
    sd = _worst_direction(_covariances(fit, np.concatenate([grid_px, pix]), d, st))
    far = _worst_direction(_covariances(fit, pix, np.inf, st))
    grid_sd, near = sd[:-5], sd[-5:]
    fin = grid_sd[np.isfinite(grid_sd)]
    summary = _summary(d, distance_m, near, far)
    return {"what": WHAT, "method": METHOD, "distance_m": float(d), "grid_px": grid_px.tolist(),
            "stdev_px": [_f(v) for v in grid_sd], "median_px": _f(np.median(fin)) if fin.size else None,
            "max_px": _f(fin.max()) if fin.size else None, "summary": summary}
