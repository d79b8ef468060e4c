"""Polynomial angle models on a 92-degree lens: their systematic error is estimated honestly and a
too-low order is flagged (camchar's requirement: poly3 >= 10x better than poly1; offer --order 5
when a cubic cannot hold the field)."""

import numpy as np
import pytest
from synthcal import BOARD, random_poses

from camchar.calib.bundle import synthetic_data
from camchar.calib.calibrate import POLY_SYSTEMATIC_WARN_PX, _residuals, calibrate
from camchar.calib.diagnostics import projection_diff
from camchar.synth import preset_camera

EYECAM = preset_camera("eyecam")


@pytest.mark.slow
def test_poly_orders_on_the_eyecam_and_the_systematic_warning():
    poses = random_poses(16, seed=4, dist=(0.15, 0.3), spread=(0.2, 0.15))
    clean = synthetic_data(EYECAM, BOARD, poses, noise_px=0.0)
    res0 = calibrate(clean, ["heikkila", "poly1", "poly3", "poly7"], cross_validate=False)
    board = {n: res0.fits[n].rms_per_point_px for n in ("poly1", "poly3", "poly7")}
    assert board["poly1"] > 10 * board["poly3"] > 10 * board["poly7"] / 2  # systematic only: no noise
    # with noise, the estimate (RMS beyond Heikkilä's) recovers the noise-free systematic error
    noisy = synthetic_data(EYECAM, BOARD, poses, noise_px=0.2, seed=3)
    res = calibrate(noisy, ["heikkila", "poly1", "poly3", "poly7"], cross_validate=False)
    est = res.fits["poly3"].extra["systematic_px"]
    assert est["reference"] == "heikkila"
    assert abs(est["excess_rms_per_point_px"] - board["poly3"]) < 0.35 * board["poly3"]
    # ... and its projection difference from Heikkilä tracks the truth's
    truth_diff = projection_diff(res.fits["poly3"].model, EYECAM, observed=noisy.pixels)["rms_observed_px"]
    assert abs(est["rms_diff_observed_px"] - truth_diff) < 0.3 * truth_diff
    w3 = res.fits["poly3"].warnings
    assert truth_diff > POLY_SYSTEMATIC_WARN_PX and any("--order 5" in w for w in w3), w3
    assert not any("--order" in w for w in res.fits["poly7"].warnings)
    r7, _ = _residuals(res.fits["poly7"])
    assert np.sqrt(np.mean(np.sum(r7**2, 1))) < 1.05 * res.fits["heikkila"].rms_per_point_px
