"""Transmittance along paths, band integration, and the study's printed optical thicknesses."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from camchar.atmosphere import band_transmittance, optical_depth, transmittance
from camchar.atmosphere.elterman import elterman_total
from camchar.errors import InputError


def test_horizontal_path_is_beer_lambert_on_the_table():
    w, h, t = elterman_total()
    beta = t[0, list(w).index(550)]
    assert transmittance(550.0, 1000.0, 0.0).transmittance == pytest.approx(np.exp(-beta), rel=1e-12)


def test_transmittance_tends_to_one_at_zero_range():
    for r in (1e-3, 1e-1, 1.0):
        t = transmittance(470.0, r, 0.0).transmittance
        assert 1.0 - t < 2e-4 * r + 1e-12
    assert transmittance(470.0, 0.0, 0.0).transmittance == 1.0


def test_vertical_slant_path_matches_table_integral_and_the_studys_optical_thickness():
    w, h, t = elterman_total()
    j = list(w).index(550)
    tau = optical_depth(550.0, 5000.0, 0.0, slant_to_km=5.0)
    # trapezoid on the 1 km table (independent of camchar's 24-point Gauss quadrature)
    assert tau == pytest.approx(np.trapezoid(t[:6, j], h[:6]), rel=1e-3)
    # Elterman's optical thickness 0-5 km at 550 nm as printed in the study ('red' row): 0.247
    assert tau == pytest.approx(0.247, rel=0.03)
    assert optical_depth(550.0, 11000.0, 0.0, slant_to_km=11.0) == pytest.approx(0.300, rel=0.03)
    j = list(w).index(450)
    assert optical_depth(450.0, 5000.0, 0.0, slant_to_km=5.0) == pytest.approx(0.332, rel=0.03)


def test_inclined_path_scales_with_secant():
    tau_v = optical_depth(650.0, 2000.0, 1.0, slant_to_km=3.0)
    tau_s = optical_depth(650.0, 4000.0, 1.0, slant_to_km=3.0)  # 30 degree elevation
    assert tau_s == pytest.approx(2.0 * tau_v, rel=1e-9)


def test_bad_paths():
    with pytest.raises(InputError, match="non-negative"):
        transmittance(550.0, -1.0, 0.0)
    with pytest.raises(InputError, match="cannot climb"):
        transmittance(550.0, 100.0, 0.0, slant_to_km=1.0)


def test_band_transmittance_of_a_narrow_source_equals_the_monochromatic_one():
    w = np.arange(640.0, 681.0, 0.5)
    s = np.exp(-(((w - 660.0) / 0.6) ** 2))
    tb = band_transmittance(w, s, np.ones_like(w), 2000.0, 0.0)
    assert tb == pytest.approx(transmittance(660.0, 2000.0, 0.0).transmittance, abs=1e-5)
    with pytest.raises(InputError):
        band_transmittance(w, s, np.zeros_like(w), 10.0, 0.0)


@settings(max_examples=30, deadline=None)
@given(r1=st.floats(0.0, 5e4), r2=st.floats(0.0, 5e4), h=st.floats(0.0, 40.0), lam=st.floats(300.0, 3000.0))
def test_transmittance_monotonic_in_range(r1, r2, h, lam):
    a, b = sorted((r1, r2))
    assert transmittance(lam, b, h).transmittance <= transmittance(lam, a, h).transmittance + 1e-15


# Below the tropopause (11 km, USSA 1976) and short of the near-infrared water bands. Above it the
# stratospheric aerosol layer makes Elterman's red and near-infrared extinction rise again
# (760-920 nm from 11 km), and at 960-1000 nm it already does from 7 km.
@settings(max_examples=30, deadline=None)
@given(h1=st.floats(0.0, 11.0), h2=st.floats(0.0, 11.0), lam=st.floats(360.0, 920.0))
def test_extinction_decreases_with_altitude_in_the_troposphere(h1, h2, lam):
    lo, hi = sorted((h1, h2))
    assert transmittance(lam, 1000.0, hi).transmittance >= transmittance(lam, 1000.0, lo).transmittance - 1e-12
