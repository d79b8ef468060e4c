"""How pixel noise and calibration error move a fitted pose: linearised, shifted and Monte-Carlo.

* :func:`pixel_sensitivity` - linearised: ``d pose / d pixels = -(J^T J)^-1 J^T dr/dpx``; with
  independent pixel noise ``sigma_px`` the pose covariance is ``sigma_px^2 G G^T``.
* :func:`shift_test` - the study's test: move every pixel by the same amount and refit.
* :func:`monte_carlo` - refit with Gaussian pixel noise, report the spread.
* :func:`scale_sensitivity` - a relative error ``eps`` of the calibration's angular scale
  (e.g. the ruler method's +/-2 %): all observed angles multiplied by ``1 + eps``.

References
----------
- Press, W. H. et al. (1992). Numerical Recipes in C, 2nd ed., section 15.6 (confidence limits,
  Monte-Carlo simulation of synthetic data sets).

Examples
--------
>>> import numpy as np
>>> from camchar.pose import load_study_experiment3
>>> s = load_study_experiment3()
>>> o = s.observations["17jul-0009"]
>>> d = shift_test(s.model, o.xyz, o.pixels, shift_px=(2.0, 0.0), start_xyz=s.truth["17jul-0009"])
>>> bool(np.all(np.abs(d[:3]) < 0.02))   # the study: under 0.02 m for a 2 px shift
True
"""

from __future__ import annotations

import numpy as np

from camchar.calib.model import CameraModel
from camchar.pose.fit import PARAM_NAMES, _jacobian, _residual_fun, fit_pose, observed_angles

__all__ = ["pixel_sensitivity", "shift_test", "monte_carlo", "scale_sensitivity", "sensitivity_report"]


def _obs_jacobian(model, px, h=1e-4):
    """d observed angles / d pixels, ``(N, 2, 2)``."""
    out = np.empty((px.shape[0], 2, 2))
    for j in range(2):
        a, b = px.copy(), px.copy()
        a[:, j] += h
        b[:, j] -= h
        out[:, :, j] = (observed_angles(model, a) - observed_angles(model, b)) / (2 * h)
    return out


def pixel_sensitivity(model: CameraModel, markers, pixels, pose, sigma_px: float = 1.0) -> dict:
    """Linearised standard deviation of each pose parameter for independent pixel noise."""
    px = np.asarray(pixels, dtype=float)
    obs = observed_angles(model, px)
    fun = _residual_fun(np.asarray(markers, float), obs, 1.0)
    _, J = _jacobian(fun, np.asarray(pose, float))
    n = px.shape[0]
    dobs = _obs_jacobian(model, px)
    B = np.zeros((2 * n, 2 * n))  # d residuals / d pixels (residual = obs - pred)
    for i in range(n):
        B[2 * i : 2 * i + 2, 2 * i : 2 * i + 2] = dobs[i]
    G = -np.linalg.pinv(J) @ B
    cov = sigma_px**2 * G @ G.T
    return {"sigma_px": sigma_px, "std": np.sqrt(np.diag(cov)), "gain": G, "covariance": cov}


def shift_test(model, markers, pixels, shift_px=(2.0, 2.0), start_xyz=None, sigma_rad=0.004) -> np.ndarray:
    """Change of the fitted pose when every pixel moves by ``shift_px``."""
    px = np.asarray(pixels, dtype=float)
    r0 = fit_pose(model, markers, px, sigma_rad=sigma_rad, start_xyz=start_xyz)
    starts = [("previous", r0.params)]
    r1 = fit_pose(model, markers, px + np.asarray(shift_px, float), sigma_rad=sigma_rad, starts=starts)
    d = r1.params - r0.params
    d[3:] = np.angle(np.exp(1j * d[3:]))
    return d


def monte_carlo(model, markers, pixels, sigma_px=1.0, n=200, seed=0, start=None, sigma_rad=0.004) -> dict:
    """Spread of refits with Gaussian pixel noise ``sigma_px`` (``n`` trials)."""
    rng = np.random.default_rng(seed)
    px = np.asarray(pixels, dtype=float)
    if start is None:
        start = fit_pose(model, markers, px, sigma_rad=sigma_rad).params
    out = []
    for _ in range(n):
        r = fit_pose(model, markers, px + rng.normal(0, sigma_px, px.shape), sigma_rad=sigma_rad,
                     starts=[("mc", start)])
        out.append(r.params)
    P = np.array(out)
    P[:, 3:] = start[3:] + np.angle(np.exp(1j * (P[:, 3:] - start[3:])))
    return {"sigma_px": sigma_px, "n": n, "std": P.std(axis=0, ddof=1), "mean": P.mean(axis=0), "samples": P}


def scale_sensitivity(model, markers, pixels, eps=0.02, start=None, sigma_rad=0.004) -> np.ndarray:
    """Pose change when the calibration's angular scale is wrong by ``eps`` (relative)."""
    from camchar.pose.fit import levenberg_marquardt
    from camchar.pose.geometry import normalise_pose

    markers = np.asarray(markers, float)
    obs = observed_angles(model, pixels)
    if start is None:
        start = fit_pose(model, markers, pixels, sigma_rad=sigma_rad).params
    p0, *_ = levenberg_marquardt(_residual_fun(markers, obs, sigma_rad), np.asarray(start, float))
    p1, *_ = levenberg_marquardt(_residual_fun(markers, obs * (1 + eps), sigma_rad), p0)
    d = normalise_pose(p1) - normalise_pose(p0)
    d[3:] = np.angle(np.exp(1j * d[3:]))
    return d


def sensitivity_report(model, markers, pixels, pose, sigma_px=1.0, shift_px=2.0, eps=0.02) -> dict:
    """All of the above for one image, keyed by parameter name (angles in degrees)."""
    lin = pixel_sensitivity(model, markers, pixels, pose, sigma_px)
    sc = scale_sensitivity(model, markers, pixels, eps=eps, start=pose)
    shx = shift_test(model, markers, pixels, (shift_px, 0.0), start_xyz=pose[:3])
    shy = shift_test(model, markers, pixels, (0.0, shift_px), start_xyz=pose[:3])

    def named(v):
        return {n: float(np.degrees(x) if k >= 3 else x) for k, (n, x) in enumerate(zip(PARAM_NAMES, v))}

    return {
        f"std_per_{sigma_px:g}px_noise": named(lin["std"]),
        f"shift_{shift_px:g}px_col": named(shx),
        f"shift_{shift_px:g}px_row": named(shy),
        f"scale_error_{eps:+.0%}": named(sc),
    }
