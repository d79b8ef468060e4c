"""LED spectra (Ohno 2005 width vs FWHM), photometric conversions, beam model, LED files."""

from __future__ import annotations

import numpy as np
import pytest

from camchar.atmosphere.led import (
    K_M, WAVELENGTHS_NM, beam_solid_angle_sr, get_led, led_spectrum, load_leds, luminous_efficacy_lm_W,
    ohno_width_for_fwhm, photons_per_joule, relative_intensity,
)
from camchar.errors import InputError


def _fwhm(w, s):
    """FWHM by linear interpolation of the half-maximum crossings (independent of camchar)."""
    half = s.max() / 2
    i = np.flatnonzero(s >= half)
    a, b = i[0], i[-1]
    left = w[a - 1] + (half - s[a - 1]) * (w[a] - w[a - 1]) / (s[a] - s[a - 1])
    right = w[b] + (s[b] - half) * (w[b + 1] - w[b]) / (s[b] - s[b + 1])
    return right - left


def test_colour_ohno_width_argument_is_not_the_fwhm():
    import colour

    shape = colour.SpectralShape(500, 700, 0.1)
    sd = colour.sd_single_led(600, shape=shape, method="Ohno 2005", half_spectral_width=20.0)
    fwhm = _fwhm(sd.wavelengths, sd.values)
    assert fwhm == pytest.approx(0.92182 * 20.0, rel=1e-3)
    assert ohno_width_for_fwhm(fwhm) == pytest.approx(20.0, rel=1e-3)


@pytest.mark.parametrize("fwhm", [10.0, 20.0, 35.0])
def test_led_spectrum_has_the_requested_fwhm(fwhm):
    w = np.linspace(500.0, 700.0, 4001)
    assert _fwhm(w, led_spectrum(600.0, fwhm, w)) == pytest.approx(fwhm, rel=2e-3)


def test_luminous_radiant_photon_conversions():
    # a 1 nm wide 555 nm source: 683 lm/W; photons per joule = lambda / (h c)
    assert luminous_efficacy_lm_W(led_spectrum(555.0, 1.0)) == pytest.approx(K_M, rel=2e-3)
    hc = 6.62607015e-34 * 2.99792458e8
    assert photons_per_joule(led_spectrum(555.0, 1.0)) == pytest.approx(555e-9 / hc, rel=1e-4)
    led = get_led("L-53SRC-DW")
    assert led.luminous_intensity_cd == pytest.approx(1.8)
    assert led.radiant_intensity_W_sr * led.efficacy_lm_W == pytest.approx(1.8)
    # 660 nm, 20 nm FWHM: efficacy between the line value 683 V(660) = 41.6 and V(640) x 683 = 119
    assert 41.6 < led.efficacy_lm_W < 119.0
    spec = led.spectrum()
    assert np.trapezoid(spec, WAVELENGTHS_NM) == pytest.approx(led.radiant_intensity_W_sr, rel=1e-9)


def test_beam_model():
    assert relative_intensity(15.0, 15.0) == pytest.approx(0.5)
    assert relative_intensity(0.0, 15.0) == 1.0
    assert beam_solid_angle_sr(60.0) == pytest.approx(np.pi)  # Lambertian
    # numerical integral of cos^m over the hemisphere
    th = np.linspace(0, np.pi / 2, 20001)
    num = np.trapezoid(2 * np.pi * relative_intensity(np.degrees(th), 15.0) * np.sin(th), th)
    assert beam_solid_angle_sr(15.0) == pytest.approx(num, rel=1e-4)
    with pytest.raises(InputError):
        relative_intensity(0.0, 95.0)


def test_bundled_leds_and_bins():
    leds = load_leds()
    bins = {n: leds[n].luminous_intensity_bin_cd for n in leds if n.startswith("L-53SRC")}
    assert bins["L-53SRC-DW"] == (1.6, 2.0) and bins["L-53SRC-F"] == (3.5, 4.5) and len(bins) == 8
    assert leds["L-53SGC"].luminous_intensity_bin_cd == (0.1, 0.3)
    hp = leds["hp-red-630"]
    assert hp.radiant_intensity_W_sr * hp.beam_sr == pytest.approx(0.30 * 2.2 * 0.35)
    assert hp.power_for_radiant_intensity_W(hp.radiant_intensity_W_sr) == pytest.approx(hp.electrical_power_W)


def test_malformed_led_files(tmp_path):
    p = tmp_path / "leds.yaml"
    p.write_text("leds:\n  x: {peak_nm: 600\n")
    with pytest.raises(InputError) as e:
        load_leds(p)
    assert str(p) in str(e.value) and e.value.line is not None
    p.write_text("leds:\n  x: {peak_nm: 600, fwhm_nm: 20}\n")
    with pytest.raises(InputError, match="missing field"):
        load_leds(p)
    p.write_text("leds:\n  x: {peak_nm: 600, fwhm_nm: 20, half_angle_deg: 15, vf_V: 2, if_A: 0.02, colr: red, "
                 "wall_plug_efficiency: 0.2}\n")
    with pytest.raises(InputError, match="unknown field"):
        load_leds(p)
    p.write_text("nothing: here\n")
    with pytest.raises(InputError, match="leds"):
        load_leds(p)
    with pytest.raises(InputError, match="cannot read"):
        load_leds(tmp_path / "missing.yaml")
    with pytest.raises(InputError, match="unknown LED"):
        get_led("L-99")
