"""Calibration by ``mrcal.optimize``: LENSMODEL_OPENCV8 and LENSMODEL_SPLINED_STEREOGRAPHIC.

The board observations go to mrcal as its ``(Nframes, rows, cols, 3)`` array (weight -1 for a
missing corner), seeded with camchar's Heikkilä poses and intrinsics; the splined model is
seeded core-first (distortions fixed, then all free), as mrcal's own tools do. mrcal's outlier
rejection is off (camchar's screening already ran, so every model sees the same points) and
its regularisation on (the spline needs it). The result keeps mrcal's projection uncertainty
(``worstdirection-stdev``, rays at infinity) over an image grid in ``extra["uncertainty"]``.
Nothing is plotted (mrcal's plots need gnuplot).

References
----------
- Kogan, D. mrcal documentation: "Optimization problem formulation", "Projection
  uncertainty", "Splined-stereographic lens model" (https://mrcal.secretsauce.net).

Examples
--------
>>> import numpy as np
>>> from camchar.calib import PinholeBrown
>>> from camchar.calib.bundle import synthetic_data
>>> from camchar.targets import Board
>>> cam = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=320.0, cy=240.0, k1=-0.1)
>>> rng = np.random.default_rng(3)
>>> b = Board("chessboard", 9, 6, 0.026)
>>> poses = np.array([[*rng.normal(0, 0.3, 3), -0.1, -0.07, 0.5] for _ in range(6)])
>>> data = synthetic_data(cam, b, poses, noise_px=0.1)
>>> data.meta["board"] = b
>>> fit = fit_mrcal(data, "opencv8", (cam, poses))
>>> fit.model.lensmodel, bool(abs(fit.model.params[0] - 500) < 3)
('LENSMODEL_OPENCV8', True)
>>> fit.extra["uncertainty"]["what"]
'worstdirection-stdev'
"""

from __future__ import annotations

import numpy as np

from camchar.calib.bundle import CalibData
from camchar.calib.bundle import Fitted
from camchar.calib.mrcal_model import MrcalModel, _mrcal
from camchar.errors import InputError

__all__ = ["fit_mrcal", "splined_lensmodel"]


def splined_lensmodel(fov_x_deg: float, image_size, nx: int = 16) -> str:
    """mrcal's splined-stereographic model string for a horizontal field of view."""
    w, h = image_size
    ny = max(4, int(round(nx * h / w)))
    fov = int(np.clip(np.ceil(fov_x_deg * 1.05), 10, 200))
    return f"LENSMODEL_SPLINED_STEREOGRAPHIC_order=3_Nx={nx}_Ny={ny}_fov_x_deg={fov}"


def _board_observations(data: CalibData, board):
    cols, rows = int(board.cols), int(board.rows)
    obs = np.zeros((data.n_views, rows, cols, 3))
    obs[..., 2] = -1.0
    r, c = np.divmod(data.point, cols)
    if np.any(r >= rows):
        raise InputError("point ids do not fit the board's grid; mrcal needs board observations")
    obs[data.view, r, c, :2] = data.pixels
    obs[data.view, r, c, 2] = 1.0
    return obs


def fit_mrcal(data: CalibData, kind: str, start, nx: int = 16, uncertainty_step_px: int = 32) -> Fitted:
    """Fit with ``mrcal.optimize`` (``kind`` "opencv8" or "splined") from ``start = (model, poses)``.

    References
    ----------
    - Kogan, D. mrcal documentation, https://mrcal.secretsauce.net/formulation.html

    Examples
    --------
    See the module docstring.
    """
    mrcal = _mrcal()
    board = data.meta.get("board")
    if board is None or board.pattern == "acircles":
        raise InputError("mrcal fits need a regular board grid (chessboard, ChArUco or symmetric dots)")
    model0, poses0 = start
    p0 = np.asarray(model0.params, float)
    if kind == "opencv8":
        lensmodel = "LENSMODEL_OPENCV8"
        if isinstance(model0, MrcalModel) and model0.lensmodel == lensmodel:
            intr = p0.copy()
        else:
            intr = np.zeros(12)
            intr[:4] = p0[:4]
            if model0.name in ("pinhole-brown", "opencv-rational"):
                intr[4:4 + min(8, p0.size - 4)] = p0[4:12]
    elif kind == "splined":
        if isinstance(model0, MrcalModel) and model0.lensmodel.startswith("LENSMODEL_SPLINED"):
            lensmodel, intr = model0.lensmodel, p0.copy()
        else:
            fov = model0.field_of_view_deg()["horizontal"]
            if not np.isfinite(fov):
                fov = float(np.degrees(2 * np.arctan(data.image_size[0] / 2 / p0[0])))
            lensmodel = splined_lensmodel(fov, data.image_size, nx)
            intr = np.zeros(mrcal.lensmodel_num_params(lensmodel))
            intr[:4] = p0[:4]
    else:
        raise InputError(f"unknown mrcal fit {kind!r}; use opencv8 or splined")
    obs = _board_observations(data, board)
    idx = np.column_stack([np.arange(data.n_views), np.zeros(data.n_views), -np.ones(data.n_views)]).astype(np.int32)
    inputs = dict(
        intrinsics=intr[None, :].copy(), rt_cam_ref=np.zeros((0, 6)), rt_ref_frame=np.array(poses0, float).copy(),
        points=None, observations_board=obs, indices_frame_camintrinsics_camextrinsics=idx,
        observations_point=None, indices_point_camintrinsics_camextrinsics=None,
        lensmodel=lensmodel, imagersizes=np.array([data.image_size], dtype=np.int32),
        calibration_object_spacing=float(board.spacing_m), calobject_warp=None,
        do_optimize_intrinsics_core=True, do_optimize_intrinsics_distortions=True,
        do_optimize_extrinsics=False, do_optimize_frames=True, do_optimize_calobject_warp=False,
        do_apply_outlier_rejection=False, do_apply_regularization=True, verbose=False,
    )
    try:
        if kind == "splined" and not (isinstance(model0, MrcalModel)):
            mrcal.optimize(**{**inputs, "do_optimize_intrinsics_distortions": False})
        stats = mrcal.optimize(**inputs)
    except Exception as e:  # noqa: BLE001 - mrcal reports failures as plain exceptions
        raise InputError(f"mrcal.optimize failed: {e}") from None
    model = MrcalModel(data.image_size, lensmodel, inputs["intrinsics"][0])
    extra = {"lensmodel": lensmodel, "mrcal_rms_px": float(stats.get("rms_reproj_error__pixels", np.nan))}
    try:
        cm = mrcal.cameramodel(optimization_inputs=inputs, icam_intrinsics=0)
        grid = model.pixel_grid(uncertainty_step_px)
        rays = model.unproject(grid)
        ok = np.all(np.isfinite(rays), axis=1)
        sd = np.full(len(grid), np.nan)
        sd[ok] = mrcal.projection_uncertainty(rays[ok], model=cm, atinfinity=True, what="worstdirection-stdev")
        extra["uncertainty"] = {"what": "worstdirection-stdev", "atinfinity": True, "grid_px": grid.tolist(),
                                "stdev_px": [None if not np.isfinite(v) else float(v) for v in sd],
                                "median_px": float(np.nanmedian(sd)), "max_px": float(np.nanmax(sd))}
    except Exception as e:  # noqa: BLE001 - the fit stands without its uncertainty map
        extra["uncertainty"] = {"what": "worstdirection-stdev", "error": str(e)}
    poses = np.asarray(inputs["rt_ref_frame"], float)
    return Fitted(model, poses, data, free=np.ones(model.params.size, bool), extra=extra)
