"""Human-observer threshold illuminance (ICAO Doc 9328 form) against independent numbers."""

import numpy as np
import pytest

from camchar.atmosphere.observer import (
    THRESHOLD_METHODS, threshold_illuminance_dark, threshold_illuminance_ICAO, threshold_illuminance_lux,
)
from camchar.errors import InputError


def test_icao_form_at_one_cd_m2_matches_dark_threshold():
    # log10 E_t = -6.667 at B = 1 cd/m^2: 2.15e-7 lux, the 2e-7 lux point-vision night value
    e = float(threshold_illuminance_ICAO(1.0))
    assert e == pytest.approx(10 ** -6.667, rel=1e-12)
    assert e == pytest.approx(2.15e-7, rel=0.005)
    assert e == pytest.approx(float(threshold_illuminance_dark(1.0)), rel=0.08)


def test_icao_form_by_hand_and_monotonic():
    b = np.array([0.1, 10.0, 1e3, 1e4])
    lb = np.log10(b)
    assert np.allclose(np.log10(threshold_illuminance_ICAO(b)), 0.05 * lb**2 + 0.573 * lb - 6.667)
    grid = np.geomspace(1e-2, 1e5, 50)
    assert np.all(np.diff(threshold_illuminance_ICAO(grid)) > 0)  # brighter background, higher threshold


def test_method_registry_names():
    assert set(THRESHOLD_METHODS) == {"ICAO Doc 9328", "Dark background"}
    assert threshold_illuminance_lux(1.0, "icao-doc-9328") == threshold_illuminance_lux(1.0)
    assert threshold_illuminance_lux(1.0, "Dark background") == 2e-7
    with pytest.raises(InputError, match="unknown threshold method 'ICAO Doc 9328 \\(unverified\\)'; known: ICAO"):
        threshold_illuminance_lux(1.0, "ICAO Doc 9328 (unverified)")
