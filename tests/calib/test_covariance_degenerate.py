"""A degenerate fit gets NaN standard deviations and a 'singular' condition, not a crash.

Seen on a real set (jevois-fisheye120 with the splined model): the normal matrix had
non-finite entries and numpy's SVD did not converge, which stopped the whole calibration.
"""

import numpy as np

from camchar.calib import PinholeBrown, bundle


def test_non_finite_jacobian_gives_nan_covariance(monkeypatch):
    cam = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=320.0, cy=240.0)
    n_free = cam.params.size + 6

    def normal_matrix(model, poses, data, kind, free):
        J = np.ones((40, n_free))
        J[3, 2] = np.nan
        return np.full((20, 2), 0.1), J.T @ J

    monkeypatch.setattr(bundle, "normal_matrix", normal_matrix)
    cov, sigma2, cond = bundle.covariance(cam, np.zeros((1, 6)), None, "pixel")
    assert cov.shape == (cam.params.size, cam.params.size) and np.all(np.isnan(cov))
    assert cond == float("inf") and np.isfinite(sigma2)
