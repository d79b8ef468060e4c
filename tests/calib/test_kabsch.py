"""camchar.calib.geometry.kabsch_rotation against a known rotation (Kabsch 1976)."""

import numpy as np

from camchar.calib.geometry import kabsch_rotation


def test_kabsch_rotation_recovers_a_known_rotation():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(50, 3))
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    th = 0.3
    R = np.array([[np.cos(th), 0, np.sin(th)], [0, 1, 0], [-np.sin(th), 0, np.cos(th)]])
    assert np.allclose(kabsch_rotation(a, a @ R.T), R, atol=1e-12)
