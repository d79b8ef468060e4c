"""Camera observer, the study case, detection range, required intensity, LED choice."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from camchar.atmosphere.led import WAVELENGTHS_NM, get_led
from camchar.atmosphere.observer import (
    Background, camera_detection, get_background, get_camera, threshold_illuminance_lux,
)
from camchar.atmosphere.visibility import (
    choose_led, detect, human_max_range, max_detection_range, required_intensity,
)
from camchar.errors import InputError

RED = get_led("L-53SRC-DW")
EYECAM = get_camera("eyecam")
MV = get_camera("machine-vision")


def test_signal_electrons_by_hand():
    """A flat-QE camera and a narrow 600 nm line: S = t f A tau I T QE lambda/(hc) / d^2."""
    cam = replace(MV, qe=((300.0, 0.5), (1100.0, 0.5)), exposure_s=(1e-3, 1e-3), full_well_e=1e12)
    spec = np.zeros_like(WAVELENGTHS_NM)
    k = int(np.flatnonzero(WAVELENGTHS_NM == 600.0)[0])
    spec[k] = 1e-3  # W/sr/nm over a 1 nm bin (trapezoid weight 1 nm)
    T = np.ones_like(WAVELENGTHS_NM)
    d = camera_detection(spec, 10.0, T, cam, Background("dark", 0.0, 0.0))
    area = np.pi * (12e-3 / 2.0 / 2) ** 2
    expect = 1e-3 * 1e-3 * cam.spot_fraction * area * 0.9 * 0.5 * 600e-9 / (6.62607015e-34 * 2.99792458e8) / 100.0
    assert d.signal_e == pytest.approx(expect, rel=1e-9)
    assert d.background_e == 0.0
    assert d.snr == pytest.approx(expect / np.sqrt(expect + d.dark_e + cam.read_noise_e**2))


def test_background_electrons_by_hand():
    """Pixel background: L_e A Omega tau t QE/(photon energy), D65 luminance 1000 cd/m^2."""
    from camchar.atmosphere.observer import background_spectral_radiance

    cam = replace(MV, exposure_s=(1e-3, 1e-3))
    L = background_spectral_radiance(1000.0)
    ph = WAVELENGTHS_NM * 1e-9 / (6.62607015e-34 * 2.99792458e8)
    expect = (1e-3 * cam.aperture_area_m2 * cam.pixel_solid_angle_sr * 0.9
              * np.trapezoid(L * cam.qe_curve() * ph, WAVELENGTHS_NM))
    d = camera_detection(np.zeros_like(L), 5.0, np.ones_like(L), cam, get_background(luminance_cd_m2=1000.0))
    assert d.background_e == pytest.approx(expect, rel=1e-9)


@pytest.mark.parametrize("range_m", [4.7, 6.2])
def test_study_case_indoors_seen_clearly(range_m):
    d = detect(RED, range_m, 0.0, EYECAM, get_background("indoor"))
    assert d.detected
    assert d.signal_clipped  # the study recorded the LED as near-white, near saturation
    assert d.snr > 6 * 5 and d.contrast > 1.0


@pytest.mark.parametrize("range_m", [4.7, 6.2])
@pytest.mark.parametrize("bg", ["day", "sunlit-cloud"])
def test_study_case_outdoors_not_seen_against_light_daylight(range_m, bg):
    d = detect(RED, range_m, 0.0, EYECAM, get_background(bg))
    assert not d.detected
    assert d.limiting == "saturation"  # even 1/15000 s at f/1.2 fills the well: the sky clips
    # and it is not the clutter term that decides: shot noise alone agrees
    assert not detect(RED, range_m, 0.0, EYECAM, get_background(bg), clutter_contrast=0.0).detected


def test_clutter_term_decides_for_a_faint_point_on_a_bright_unsaturated_sky():
    """With one pixel at SNR 6 the shot noise of a background B already forces a contrast
    6 / sqrt(B): the 5 % clutter term binds only when B > (6 / 0.05)^2 = 14400 e-, e.g. a
    large-well sensor. There shot noise says visible and the clutter term says not."""
    big = replace(MV, full_well_e=1.0e5)
    bg = get_background("day")
    assert max_detection_range(RED, 0.0, MV, bg, clutter_contrast=0.0) == pytest.approx(
        max_detection_range(RED, 0.0, MV, bg), rel=1e-6)  # 10.5 ke- well: shot noise binds first
    r_shot = max_detection_range(RED, 0.0, big, bg, clutter_contrast=0.0)
    r_clut = max_detection_range(RED, 0.0, big, bg)
    d = detect(RED, 0.5 * (r_shot + r_clut), 0.0, big, bg)
    assert r_clut < r_shot
    assert not d.detected and d.snr >= 6 and d.contrast < 0.05 and d.limiting == "clutter"


def test_required_intensity_round_trip():
    bg = get_background("overcast")
    req = required_intensity(RED, 120.0, 1.0, MV, bg, with_range=False)
    assert req.achievable
    scale = req.required_radiant_W_sr / RED.radiant_intensity_W_sr
    d = detect(RED, 120.0, 1.0, MV, bg, intensity_scale=scale)
    assert d.margin == pytest.approx(1.0, rel=1e-6)
    assert not detect(RED, 120.0, 1.0, MV, bg, intensity_scale=0.98 * scale).detected


def test_choose_led_ranks_by_power_and_recommends():
    table, rec = choose_led(5.0, 300.0, MV, get_background("day"))
    powers = [r["required_electrical_W"] for r in table if r["achievable"]]
    assert powers == sorted(powers) and len(powers) >= 5
    assert rec.startswith("Use " + table[0]["led"])
    # the Eyecam has no response at 850 nm: near-IR cannot be chosen for it
    table, _ = choose_led(1.0, 50.0, EYECAM, get_background("overcast"))
    nir = [r for r in table if r["led"] == "hp-nir-850"][0]
    assert nir["rank"] >= len(table) - 1


def test_no_led_against_a_saturating_background():
    table, rec = choose_led(0.0, 10.0, EYECAM, get_background("sunlit-cloud"))
    assert not any(r["achievable"] or r["feasible"] for r in table)
    assert rec.startswith("No LED")


def test_human_observer_allard():
    bg = get_background("night")
    r = human_max_range(RED, 0.0, bg)
    # Allard with T ~ exp(-beta d): E(r) = E_t
    from camchar.atmosphere.elterman import extinction

    beta = extinction(650.0, 0.0).total_km
    e = RED.luminous_intensity_cd * np.exp(-beta * r / 1000) / r**2
    assert e == pytest.approx(float(threshold_illuminance_lux(0.001)), rel=0.05)


def test_unknown_presets():
    with pytest.raises(InputError, match="unknown camera"):
        get_camera("hubble")
    with pytest.raises(InputError, match="unknown background"):
        get_background("mars")
    with pytest.raises(InputError):
        get_background(luminance_cd_m2=-5.0)
    with pytest.raises(InputError, match="range"):
        detect(RED, -1.0, 0.0, MV, get_background("day"))


@settings(max_examples=20, deadline=None)
@given(r1=st.floats(1.0, 3000.0), r2=st.floats(1.0, 3000.0))
def test_snr_monotonic_in_range(r1, r2):
    a, b = sorted((r1, r2))
    bg = get_background("overcast")
    assert detect(RED, b, 2.0, MV, bg).snr <= detect(RED, a, 2.0, MV, bg).snr + 1e-9


@settings(max_examples=20, deadline=None)
@given(b1=st.floats(1e-3, 3e4), b2=st.floats(1e-3, 3e4))
def test_snr_monotonic_in_background(b1, b2):
    lo, hi = sorted((b1, b2))
    s_lo = detect(RED, 200.0, 1.0, MV, get_background(luminance_cd_m2=lo)).snr
    s_hi = detect(RED, 200.0, 1.0, MV, get_background(luminance_cd_m2=hi)).snr
    assert s_hi <= s_lo + 1e-9


@settings(max_examples=15, deadline=None)
@given(h1=st.floats(0.0, 15.0), h2=st.floats(0.0, 15.0))
def test_snr_monotonic_in_altitude(h1, h2):
    lo, hi = sorted((h1, h2))
    bg = get_background("twilight")
    assert detect(RED, 2000.0, hi, MV, bg).snr >= detect(RED, 2000.0, lo, MV, bg).snr - 1e-9
