"""Newton's method on many independent 2 x 2 systems: the inverse maps of the camera models.

Undistorting a pixel (:meth:`camchar.calib.PinholeBrown.unproject`) or projecting a ray through
an angle polynomial (:class:`camchar.calib.PolyAngle`) solves ``f(x) = target`` for one 2-vector
``x`` per point. The points converge at different rates: most in a few steps, a few far out in
the image (beyond where a fitted distortion can be inverted) never. Only the points not yet
converged are iterated, so those few do not keep the whole grid iterating to the step limit.

References
----------
- Press, W. H. et al. (2007). Numerical Recipes, 3rd ed., section 9.6 (Newton-Raphson for
  nonlinear systems).

Examples
--------
>>> import numpy as np
>>> def cube(x):  # f(x) = (x0^3, x1^3) and its Jacobian
...     jac = np.zeros((len(x), 2, 2))
...     jac[:, 0, 0], jac[:, 1, 1] = 3 * x[:, 0] ** 2, 3 * x[:, 1] ** 2
...     return x**3, jac
>>> newton_2x2(cube, np.ones((2, 2)), np.array([[8.0, 27.0], [1.0, 0.125]])).round(12).tolist()
[[2.0, 3.0], [1.0, 0.5]]
"""

from __future__ import annotations

from typing import Callable

import numpy as np

__all__ = ["newton_2x2"]


def newton_2x2(fun: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]], x0: np.ndarray,
               target: np.ndarray, tol: float = 1e-14, max_iter: int = 50) -> np.ndarray:
    """Solve ``fun(x)[0] = target`` row by row by Newton's method.

    Parameters
    ----------
    fun : callable
        ``fun(x) -> (f, jac)`` for rows ``x`` ``(M, 2)``: values ``(M, 2)`` and Jacobians
        ``(M, 2, 2)``; called on the rows still iterating only.
    x0 : (N, 2) ndarray
        Starting points.
    target : (N, 2) ndarray
    tol : float
        A row stops after the step taken from a point whose residual is below ``tol`` in both
        components (or NaN: it cannot be solved there).
    max_iter : int
        Steps at most.

    Returns
    -------
    x : (N, 2) ndarray
        The last iterate of each row; the caller checks the residual where it matters (rows
        that did not converge keep their last iterate).
    """
    x = np.array(x0, dtype=float, copy=True)
    rows, xa, ta = np.arange(x.shape[0]), x.copy(), np.asarray(target, dtype=float)
    for _ in range(max_iter):
        if rows.size == 0:
            break
        f, jac = fun(xa)
        r = f - ta
        det = jac[:, 0, 0] * jac[:, 1, 1] - jac[:, 0, 1] * jac[:, 1, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            xa[:, 0] -= (jac[:, 1, 1] * r[:, 0] - jac[:, 0, 1] * r[:, 1]) / det
            xa[:, 1] -= (-jac[:, 1, 0] * r[:, 0] + jac[:, 0, 0] * r[:, 1]) / det
        going = np.abs(r).max(axis=1) >= tol  # NaN compares False: it stops
        if not going.all():
            x[rows[~going]] = xa[~going]
            rows, xa, ta = rows[going], xa[going], ta[going]
    x[rows] = xa
    return x
