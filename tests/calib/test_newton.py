"""Per-point Newton iteration (camchar.calib.newton): each row converges as on its own, rows
that cannot be solved neither stop nor spoil the others, and converged rows stop iterating."""

import numpy as np

from camchar.calib.newton import newton_2x2


def _quadratic(x):
    """f(x) = (x0^2 + x1, x1^3 - x0): a coupled map with its Jacobian."""
    jac = np.empty((len(x), 2, 2))
    jac[:, 0, 0], jac[:, 0, 1] = 2 * x[:, 0], 1.0
    jac[:, 1, 0], jac[:, 1, 1] = -1.0, 3 * x[:, 1] ** 2
    return np.stack([x[:, 0] ** 2 + x[:, 1], x[:, 1] ** 3 - x[:, 0]], axis=-1), jac


def test_rows_solved_as_on_their_own():
    rng = np.random.default_rng(1)
    truth = rng.uniform(0.5, 2.0, (50, 2))
    target = _quadratic(truth)[0]
    x0 = truth + rng.normal(0, 0.2, truth.shape)
    together = newton_2x2(_quadratic, x0, target)
    for i in range(len(truth)):
        alone = newton_2x2(_quadratic, x0[i:i + 1], target[i:i + 1])
        np.testing.assert_allclose(together[i], alone[0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(together, truth, rtol=1e-12)


def test_unsolvable_rows_do_not_spoil_the_others():
    truth = np.array([[1.0, 1.5], [0.7, 1.2]])
    target = np.vstack([_quadratic(truth)[0], [[np.nan, 1.0]], [[-5.0, 0.0]]])  # NaN; x0^2 = -5 - x1: no root near
    x0 = np.vstack([truth + 0.1, [[1.0, 1.0]], [[1.0, 1.0]]])
    x = newton_2x2(_quadratic, x0, target, max_iter=30)
    np.testing.assert_allclose(x[:2], truth, rtol=1e-12)
    assert np.all(np.isnan(x[2]))


def test_converged_rows_stop_iterating():
    sizes = []

    def counted(x):
        sizes.append(len(x))
        return _quadratic(x)

    truth = np.array([[1.0, 1.5], [0.7, 1.2], [1.8, 0.9]])
    x0 = truth.copy()
    x0[2] += 0.5  # only this row starts away from its root
    newton_2x2(counted, x0, _quadratic(truth)[0])
    assert sizes[0] == 3 and sizes[-1] == 1
