"""Elterman tables, rebuilt components, Rayleigh, US Standard Atmosphere 1976, extinction."""

from __future__ import annotations

import numpy as np
import pytest

from camchar.atmosphere import extinction
from camchar.atmosphere.elterman import (
    ELTERMAN_VISIBILITY_KM, aerosol_visibility_factor, elterman_components, elterman_total, rebuild_components,
)
from camchar.atmosphere.rayleigh import rayleigh_coefficient_km, rayleigh_cross_section_Bodhaine1999
from camchar.atmosphere.standard1976 import standard_atmosphere_1976
from camchar.errors import InputError


def test_rayleigh_550_sea_level_within_2_percent_of_elterman():
    # Elterman (1968), AFCRL-68-0153: 1.162e-2 km^-1 at 550 nm, sea level
    assert rayleigh_coefficient_km(550.0, 0.0) == pytest.approx(1.16e-2, rel=0.02)


def test_rayleigh_cross_section_matches_colour_science():
    import colour

    ours = rayleigh_cross_section_Bodhaine1999(np.array([400.0, 550.0, 700.0]))
    ref = [colour.phenomena.scattering_cross_section(w * 1e-7, CO2_concentration=360) for w in (400, 550, 700)]
    np.testing.assert_allclose(ours, ref, rtol=2e-3)


def test_rayleigh_sea_level_from_independent_density():
    import colour

    n_cm3 = 101325.0 / (1.380649e-23 * 288.15) * 1e-6  # ideal gas, standard sea level
    beta_km = colour.phenomena.scattering_cross_section(550e-7, CO2_concentration=360) * n_cm3 * 1e5
    assert rayleigh_coefficient_km(550.0, 0.0) == pytest.approx(beta_km, rel=1e-3)


def test_rayleigh_lambda_minus_four_trend():
    w = np.linspace(400.0, 1000.0, 25)
    slope = np.polyfit(np.log(w), np.log(rayleigh_coefficient_km(w, 0.0)), 1)[0]
    assert 4.0 <= -slope <= 4.1


@pytest.mark.parametrize("z_km, t_K, p_Pa", [(5.0, 255.68, 54048.0), (10.0, 223.25, 26500.0), (20.0, 216.65, 5529.0),
                                              (32.0, 228.49, 889.06)])
def test_standard_atmosphere_1976_published_values(z_km, t_K, p_Pa):
    # U.S. Standard Atmosphere 1976, Table I (geometric altitude)
    t, p, _ = standard_atmosphere_1976(z_km)
    assert float(t) == pytest.approx(t_K, abs=0.05)
    assert float(p) == pytest.approx(p_Pa, rel=2e-3)


def test_elterman_totals_match_the_study_after_relabelling():
    w, h, t = elterman_total()
    k = {lam: list(w).index(lam) for lam in (450, 550, 650)}
    # the study's extinction column (km^-1), rows relabelled, 5 km green slip corrected
    assert t[0, k[650]] == 0.148 and t[5, k[650]] == 8.19e-3 and t[11, k[650]] == 4.71e-3
    assert t[0, k[450]] == 0.206 and t[5, k[450]] == 2.16e-2 and t[11, k[450]] == 1.13e-2
    assert t[0, k[550]] == 0.170 and t[5, k[550]] == 1.22e-2 and t[11, k[550]] == 6.85e-3


def test_rebuilt_aerosol_matches_eltermans_printed_ground_values():
    # Elterman's own aerosol coefficients at 0 km as printed in the study (relabelled): independent of the fit
    c = elterman_components()
    w = list(c["wavelength_nm"])
    for lam, printed in ((450, 0.180), (550, 0.158), (650, 0.142)):
        assert c["aerosol"][0, w.index(lam)] == pytest.approx(printed, rel=0.06)
    for lam, printed in ((450, 2.64e-2), (550, 1.16e-2), (650, 5.89e-3)):
        assert c["rayleigh"][0, w.index(lam)] == pytest.approx(printed, rel=0.015)


def test_shipped_component_tables_equal_the_rebuild():
    c, r = elterman_components(), rebuild_components()
    for part in ("rayleigh", "aerosol", "ozone"):
        np.testing.assert_allclose(c[part], r[part], rtol=6e-3, atol=1e-12)


def test_components_sum_to_eltermans_totals():
    """Closure of the rebuilt parts against Elterman's totals.

    Tolerance 7 % at 360-4000 nm at every level up to 35 km where ozone is < 5 % of the sum
    (Rayleigh + aerosol dominated), 15 % at 800 nm (a systematic +12 % near the ground: Elterman's 800 nm
    aerosol is off the smooth trend of his other wavelengths). Where it fails, ozone matters:
    the Hartley/Huggins UV (270-340 nm) and the Chappuis band (500-800 nm) above ~20 km, where
    the AFGL 1986 standard ozone profile differs from Elterman's (340 nm is also 9 % high at the
    ground: the relative fit over 51 levels sets its aerosol 13 % above TUV's own 340 nm profile);
    and 2170/3500 nm above 35 km,
    where the totals are < 2e-4 km^-1 and printed to 3 digits.
    """
    c = rebuild_components()
    w, h = c["wavelength_nm"], c["altitude_km"]
    s = c["rayleigh"] + c["aerosol"] + c["ozone"]
    rel = s / c["total"] - 1.0
    ozone_frac = c["ozone"] / s
    W, H = np.meshgrid(w, h)
    clean = (ozone_frac < 0.05) & (H <= 35) & (W >= 360)
    tol = np.where(W == 800, 0.15, 0.07)
    worst = np.max(np.abs(rel[clean]) / tol[clean])
    assert worst <= 1.0, f"closure worse than tolerance: {worst:.2f} x tol"
    # rms over the whole 'clean' region is much tighter than the worst case
    assert np.sqrt(np.mean(rel[clean & (W != 800)] ** 2)) < 0.03
    # where it fails (> 10 %), ozone matters, or it is 800 nm, or tiny IR totals above 35 km
    fail = np.abs(rel) > 0.10
    explained = (ozone_frac > 0.10) | (W == 800) | ((W >= 2000) & (H > 35)) | ((W <= 340) & (H >= 20))
    assert np.all(explained[fail]), list(zip(W[fail & ~explained], H[fail & ~explained]))
    assert fail.sum() > 0  # the failures exist and are documented above


def test_interpolation_hits_the_table_and_is_log_log_between():
    w, h, t = elterman_total()
    assert extinction(550.0, 5.0).total_km == pytest.approx(t[5, list(w).index(550)])
    # log-log midpoint between 500 and 550 nm at 0 km
    j = list(w).index(500)
    mid = np.sqrt(500.0 * 550.0)
    expect = np.exp(0.5 * (np.log(t[0, j]) + np.log(t[0, j + 1])))
    assert extinction(mid, 0.0).total_km == pytest.approx(expect, rel=1e-9)
    # linear in altitude
    assert extinction(550.0, 4.5).total_km == pytest.approx(0.5 * (t[4, j + 1] + t[5, j + 1]), rel=1e-9)


def test_outside_tables_raise_unless_extrapolate():
    with pytest.raises(InputError, match="outside the tables"):
        extinction(5000.0, 1.0)
    with pytest.raises(InputError, match="outside the tables"):
        extinction(550.0, 60.0)
    e = extinction(550.0, 55.0, extrapolate=True)
    assert 0 < e.total_km < extinction(550.0, 50.0).total_km
    with pytest.raises(InputError, match="unknown extinction method 'nope'; known: Elterman 1968, First principles"):
        extinction(550.0, 1.0, method="nope")


def test_method_names_as_the_cli_spells_them():
    # the CLI's --method elterman1968 / first-principles name the registry's "Elterman 1968" / "First principles"
    for cli, key in (("elterman1968", "Elterman 1968"), ("first-principles", "First principles")):
        e = extinction(550.0, 1.0, method=cli)
        assert e.method == key and e.total_km == extinction(550.0, 1.0, method=key).total_km
    assert extinction(550.0, 1.0).total_km != extinction(550.0, 1.0, method="First principles").total_km


def test_visibility_scaling_koschmieder():
    assert extinction(550.0, 0.0, visibility_km=10.0).total_km == pytest.approx(3.912 / 10.0, rel=1e-9)
    assert extinction(550.0, 0.0, visibility_km=2.0).total_km == pytest.approx(3.912 / 2.0, rel=1e-9)
    assert 22.0 < ELTERMAN_VISIBILITY_KM < 25.0
    assert aerosol_visibility_factor(ELTERMAN_VISIBILITY_KM, 0.0) == pytest.approx(1.0, abs=1e-9)
    # above 6 km the clear-standard aerosol is untouched
    assert extinction(550.0, 8.0, visibility_km=5.0).total_km == pytest.approx(extinction(550.0, 8.0).total_km)
    with pytest.raises(InputError):
        aerosol_visibility_factor(-1.0, 0.0)
    with pytest.raises(InputError, match="longer than"):
        aerosol_visibility_factor(1000.0, 0.0)


def test_first_principles_rayleigh_any_altitude():
    e = extinction(550.0, 70.0, method="first-principles")
    _, _, n = standard_atmosphere_1976(70.0)
    assert e.rayleigh_km == pytest.approx(float(rayleigh_cross_section_Bodhaine1999(550.0)) * n * 1e-6 * 1e5)
    assert e.total_km == pytest.approx(e.rayleigh_km + e.aerosol_km + e.ozone_km)


def test_colour_ranking_changes_where_ozone_matters():
    """Equal radiant power: 660 nm least attenuated below ~18 km, 568 nm worst at 20-25 km (Chappuis)."""
    def order(h):
        return [lam for _, lam in sorted((extinction(lam, h).total_km, lam) for lam in (470.0, 568.0, 660.0))]

    for h in (0.0, 5.0, 11.0, 15.0):
        assert order(h) == [660.0, 568.0, 470.0]
    for h in (21.0, 25.0):
        assert order(h) == [660.0, 470.0, 568.0]
    assert order(35.0)[0] == 470.0
