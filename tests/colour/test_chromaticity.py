"""Chromaticity of sRGB primaries, the Ohno LED model's width, dominant wavelengths."""

from __future__ import annotations

import colour
import numpy as np
import pytest

from camchar.colour.chromaticity import (
    dominant_wavelength, led_colour, ohno_width_from_fwhm, rg_chromaticity, sd_led_ohno2005, spectrum_xy,
    srgb_to_linear, srgb_to_xy,
)


@pytest.mark.parametrize("rgb, xy", [((255, 0, 0), (0.64, 0.33)), ((0, 255, 0), (0.30, 0.60)),
                                     ((0, 0, 255), (0.15, 0.06)), ((255, 255, 255), (0.3127, 0.3290)),
                                     ((128, 128, 128), (0.3127, 0.3290))])
def test_srgb_primaries_and_white(rgb, xy):
    # IEC 61966-2-1 primaries and D65 white.
    assert srgb_to_xy(np.array(rgb, np.uint8)) == pytest.approx(xy, abs=5e-5)


def test_sixteen_bit_primaries():
    assert srgb_to_xy(np.array([65535, 0, 0], np.uint16)) == pytest.approx((0.64, 0.33), abs=5e-5)


def test_srgb_decoding_is_the_standard_curve():
    # Independent: the IEC formula written out.
    v = np.array([0.0, 0.02, 0.5, 1.0])
    ref = np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)
    assert srgb_to_linear(v, 1.0) == pytest.approx(ref, abs=1e-12)


def test_rg_chromaticity():
    assert rg_chromaticity(np.array([[255, 0, 0], [10, 20, 70], [0, 0, 0]])).tolist() == \
        [[1.0, 0.0], [0.1, 0.2], [1 / 3, 1 / 3]]


def test_ohno_width_gives_the_requested_fwhm():
    # The model value at peak +/- FWHM/2 must be exactly one half (colour-science's own function).
    for fwhm in (10.0, 20.0, 35.0):
        sd = colour.sd_single_led(600, shape=colour.SpectralShape(500, 700, 0.5), method="Ohno 2005",
                                  half_spectral_width=ohno_width_from_fwhm(fwhm))
        assert float(sd[600 - fwhm / 2]) == pytest.approx(0.5, abs=1e-9)
        assert float(sd[600 + fwhm / 2]) == pytest.approx(0.5, abs=1e-9)
    assert ohno_width_from_fwhm(20.0) == pytest.approx(21.696, abs=1e-3)
    # Passing the FWHM straight in would give a narrower LED: 18.44 nm wide at half height.
    sd = colour.sd_single_led(660, shape=colour.SpectralShape(600, 720, 0.01), method="Ohno 2005",
                              half_spectral_width=20.0)
    w = sd.wavelengths[sd.values >= 0.5]
    assert w.max() - w.min() == pytest.approx(18.44, abs=0.02)


def test_kingbright_model_dominant_wavelength():
    c = led_colour()
    assert c["peak_nm"] == 660 and c["fwhm_nm"] == 20
    # The Ohno model of a 660 nm / 20 nm LED has dominant wavelength 648 nm, not the datasheet's 640.
    assert c["dominant_nm_model"] == 648.0
    assert c["dominant_nm_datasheet"] == 640.0
    assert c["purity_model"] > 0.99
    assert c["xy"] == pytest.approx([0.7248, 0.2752], abs=5e-4)


def test_dominant_wavelength_of_narrow_green_led():
    xy = spectrum_xy(sd_led_ohno2005(530, 5))
    wl, purity = dominant_wavelength(xy)
    assert abs(wl - 530) <= 1 and purity > 0.95


def test_srgb_red_primary_dominant_wavelength():
    # The sRGB red primary lies on the line from D65 to about 611 nm on the spectral locus.
    wl, purity = dominant_wavelength(np.array([0.64, 0.33]))
    assert wl == 611.0 and 0.85 < purity < 0.95
