"""LED sources: spectrum (Ohno 2005), luminous/radiant/photon intensity, beam and power.

An LED is described by its datasheet numbers (:class:`LedSpec`): peak wavelength, spectral
half-width (FWHM), beam half-angle, forward voltage/current and either a luminous-intensity bin
(mcd) or a wall-plug efficiency. Intensities are converted through the CIE 1924 photopic
V(lambda) and the Ohno (2005) single-LED spectrum.

Ohno's shape is ``S(x) = (g + 2 g^5) / 3`` with ``g = exp(-x^2)`` and ``x = (lambda - peak) / w``:
``w`` (colour-science's ``half_spectral_width``) is **not** the FWHM. Half maximum is where
``g + 2 g^5 = 3/2``, i.e. ``g0 = 0.808609...``, so FWHM = 2 sqrt(-ln g0) w = 0.921823 w.

The beam is a generalised Lambertian ``I(theta) = I0 cos^m(theta)`` with
``m = ln(1/2) / ln(cos(theta_half))``; its solid angle is ``2 pi / (m + 1)``.

References
----------
- Ohno, Y. (2005). Spectral design considerations for white LED color rendering. Optical
  Engineering 44(11), 111302.
- CIE 018:2019 / ISO 23539 (photometry: K_m = 683 lm/W, V(lambda) CIE 1924).
- Moreno, I. and Sun, C.-C. (2008). Modeling the radiation pattern of LEDs. Optics Express
  16(3), 1808-1819 (cos^m model, m from the half-angle).
- Kingbright L-53SRC and L-53SGC datasheets, as quoted in the Cranfield University MSc thesis
  (2008, College of Aeronautics).

Examples
--------
>>> led = get_led("L-53SRC-DW")
>>> round(led.luminous_intensity_cd, 2)
1.8
>>> round(ohno_width_for_fwhm(20.0), 3)
21.696
>>> round(led.radiant_intensity_W_sr * 1000, 2)
35.87
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from functools import lru_cache

import numpy as np

from camchar.atmosphere._data import read_text
from camchar.errors import InputError
from camchar.io.yamlfile import parse_yaml

__all__ = [
    "LedSpec", "load_leds", "get_led", "ohno_width_for_fwhm", "led_spectrum", "photopic_V",
    "luminous_efficacy_lm_W", "photons_per_joule", "beam_exponent", "relative_intensity",
    "beam_solid_angle_sr", "K_M", "WAVELENGTHS_NM",
]

K_M = 683.0  # lm/W
H_PLANCK, C_LIGHT = 6.62607015e-34, 2.99792458e8
#: Common spectral grid for LED and camera calculations (nm).
WAVELENGTHS_NM = np.arange(300.0, 1101.0, 1.0)


def ohno_width_for_fwhm(fwhm_nm: float) -> float:
    """The Ohno (2005) width parameter ``w`` giving a spectrum of the given FWHM.

    ``FWHM = 2 sqrt(-ln g0) w`` with ``g0`` the root of ``g + 2 g^5 = 3/2``.

    References
    ----------
    Ohno (2005), eq. for the single-LED model; derivation in the module docstring.

    Examples
    --------
    >>> round(ohno_width_for_fwhm(1.0), 5)
    1.08481
    """
    if not np.isfinite(fwhm_nm) or fwhm_nm <= 0:
        raise InputError(f"spectral half-width (FWHM) must be positive, got {fwhm_nm}")
    from scipy.optimize import brentq

    g0 = brentq(lambda g: g + 2 * g**5 - 1.5, 0.5, 1.0, xtol=1e-15)
    return float(fwhm_nm / (2.0 * np.sqrt(-np.log(g0))))


def led_spectrum(peak_nm: float, fwhm_nm: float, wavelengths_nm=WAVELENGTHS_NM) -> np.ndarray:
    """Relative spectral distribution (peak 1) of a single LED, Ohno (2005), via colour-science.

    Parameters
    ----------
    peak_nm, fwhm_nm : float
    wavelengths_nm : (W,) array_like, uniform 1 nm steps

    Returns
    -------
    (W,) ndarray

    References
    ----------
    Ohno (2005); ``colour.sd_single_led(..., method="Ohno 2005")``.

    Examples
    --------
    >>> led_spectrum(660.0, 20.0, np.array([650.0, 660.0, 670.0])).round(6).tolist()
    [0.5, 1.0, 0.5]
    """
    import colour

    w = np.asarray(wavelengths_nm, dtype=float)
    shape = colour.SpectralShape(float(w[0]), float(w[-1]), float(np.round(w[1] - w[0], 9)))
    sd = colour.sd_single_led(float(peak_nm), shape=shape, method="Ohno 2005",
                              half_spectral_width=ohno_width_for_fwhm(fwhm_nm))
    return np.interp(w, sd.wavelengths, sd.values)


@lru_cache(maxsize=4)
def _v_lambda(key):
    import colour

    v = colour.SDS_LEFS["CIE 1924 Photopic Standard Observer"]
    return np.interp(WAVELENGTHS_NM, v.wavelengths, v.values, left=0.0, right=0.0)


def photopic_V(wavelengths_nm=WAVELENGTHS_NM) -> np.ndarray:
    """CIE 1924 photopic luminous efficiency V(lambda) (colour-science), zero outside 360-830 nm.

    Examples
    --------
    >>> float(photopic_V(np.array([555.0]))[0])
    1.0
    """
    w = np.asarray(wavelengths_nm, dtype=float)
    return np.interp(w, WAVELENGTHS_NM, _v_lambda("1924"))


def luminous_efficacy_lm_W(spectrum, wavelengths_nm=WAVELENGTHS_NM) -> float:
    """Luminous efficacy of radiation ``683 sum(V S) / sum(S)`` (lm/W).

    References
    ----------
    CIE photometry, K_m = 683 lm/W.

    Examples
    --------
    >>> round(luminous_efficacy_lm_W(led_spectrum(555.0, 20.0)), 0)
    662.0
    """
    s = np.asarray(spectrum, dtype=float)
    w = np.asarray(wavelengths_nm, dtype=float)
    return float(K_M * np.trapezoid(photopic_V(w) * s, w) / np.trapezoid(s, w))


def photons_per_joule(spectrum, wavelengths_nm=WAVELENGTHS_NM) -> float:
    """Mean photons per joule of a spectrum, ``sum(S lambda / hc) / sum(S)``.

    Examples
    --------
    >>> f"{photons_per_joule(led_spectrum(660.0, 20.0)):.3e}"
    '3.323e+18'
    """
    s = np.asarray(spectrum, dtype=float)
    w = np.asarray(wavelengths_nm, dtype=float)
    return float(np.trapezoid(s * w * 1e-9, w) / (H_PLANCK * C_LIGHT) / np.trapezoid(s, w))


def beam_exponent(half_angle_deg: float) -> float:
    """Exponent ``m`` of ``cos^m`` with half intensity at ``half_angle_deg`` (Moreno and Sun 2008).

    Examples
    --------
    >>> round(beam_exponent(60.0), 3), round(beam_exponent(15.0), 2)
    (1.0, 19.99)
    """
    th = np.radians(float(half_angle_deg))
    if not 0 < th < np.pi / 2:
        raise InputError(f"beam half-angle must be between 0 and 90 degrees, got {half_angle_deg}")
    return float(np.log(0.5) / np.log(np.cos(th)))


def relative_intensity(off_axis_deg, half_angle_deg: float):
    """``I(theta) / I(0) = cos^m(theta)`` (zero beyond 90 degrees).

    Examples
    --------
    >>> round(float(relative_intensity(15.0, 15.0)), 3)
    0.5
    """
    th = np.radians(np.asarray(off_axis_deg, dtype=float))
    c = np.clip(np.cos(th), 0.0, 1.0)
    return c ** beam_exponent(half_angle_deg)


def beam_solid_angle_sr(half_angle_deg: float) -> float:
    """Flux / on-axis intensity of a ``cos^m`` beam: ``2 pi / (m + 1)`` sr.

    Examples
    --------
    >>> round(beam_solid_angle_sr(60.0), 4)
    3.1416
    """
    return float(2 * np.pi / (beam_exponent(half_angle_deg) + 1.0))


@dataclass(frozen=True)
class LedSpec:
    """Datasheet description of one LED (SI units inside; see ``data/leds.yaml``)."""

    name: str
    colour: str
    peak_nm: float
    fwhm_nm: float
    half_angle_deg: float
    vf_V: float
    if_A: float
    luminous_intensity_bin_cd: tuple[float, float] | None = None
    wall_plug_efficiency: float | None = None
    family: str = ""
    note: str = ""

    def __post_init__(self):
        if (self.luminous_intensity_bin_cd is None) == (self.wall_plug_efficiency is None):
            raise InputError(f"LED {self.name}: give exactly one of luminous_intensity_cd or wall_plug_efficiency")
        for k in ("peak_nm", "fwhm_nm", "vf_V", "if_A"):
            v = getattr(self, k)
            if not np.isfinite(v) or v <= 0:
                raise InputError(f"LED {self.name}: {k} must be positive, got {v}")
        beam_exponent(self.half_angle_deg)
        if self.wall_plug_efficiency is not None and not 0 < self.wall_plug_efficiency <= 1:
            raise InputError(f"LED {self.name}: wall_plug_efficiency must be in (0, 1]")

    # --- spectra and conversions -------------------------------------------------------
    def spectrum(self, wavelengths_nm=WAVELENGTHS_NM) -> np.ndarray:
        """Spectral radiant intensity per nm (W/sr/nm) on axis, at the test current."""
        s = led_spectrum(self.peak_nm, self.fwhm_nm, wavelengths_nm)
        w = np.asarray(wavelengths_nm, dtype=float)
        return s / np.trapezoid(s, w) * self.radiant_intensity_W_sr

    @property
    def efficacy_lm_W(self) -> float:
        """Luminous efficacy of the LED's radiation (lm/W)."""
        return luminous_efficacy_lm_W(led_spectrum(self.peak_nm, self.fwhm_nm))

    @property
    def beam_sr(self) -> float:
        return beam_solid_angle_sr(self.half_angle_deg)

    @property
    def electrical_power_W(self) -> float:
        return self.vf_V * self.if_A

    @property
    def radiant_intensity_W_sr(self) -> float:
        """On-axis radiant intensity (W/sr): bin centre / efficacy, or WPE x power / beam."""
        if self.luminous_intensity_bin_cd is not None:
            return self.luminous_intensity_cd / self.efficacy_lm_W
        return self.wall_plug_efficiency * self.electrical_power_W / self.beam_sr

    @property
    def luminous_intensity_cd(self) -> float:
        """On-axis luminous intensity (cd): the bin centre, or from the radiant intensity."""
        if self.luminous_intensity_bin_cd is not None:
            lo, hi = self.luminous_intensity_bin_cd
            return 0.5 * (lo + hi)
        return self.radiant_intensity_W_sr * self.efficacy_lm_W

    @property
    def photon_intensity_per_s_sr(self) -> float:
        return self.radiant_intensity_W_sr * photons_per_joule(led_spectrum(self.peak_nm, self.fwhm_nm))

    @property
    def efficiency(self) -> float:
        """Wall-plug efficiency (radiant flux / electrical power); derived for binned LEDs."""
        if self.wall_plug_efficiency is not None:
            return self.wall_plug_efficiency
        return self.radiant_intensity_W_sr * self.beam_sr / self.electrical_power_W

    def power_for_radiant_intensity_W(self, intensity_W_sr):
        """Electrical power for an on-axis radiant intensity, at this LED's efficiency and beam
        (assumes intensity proportional to drive, i.e. several LEDs or a bigger die)."""
        return np.asarray(intensity_W_sr, dtype=float) * self.beam_sr / self.efficiency

    def to_dict(self) -> dict:
        d = asdict(self)
        d.update(radiant_intensity_W_sr=self.radiant_intensity_W_sr,
                 luminous_intensity_cd=self.luminous_intensity_cd, efficacy_lm_W=self.efficacy_lm_W,
                 efficiency=self.efficiency, electrical_power_W=self.electrical_power_W, beam_sr=self.beam_sr)
        return d


def _led_from_entry(name, e, path=None) -> LedSpec:
    if not isinstance(e, dict):
        raise InputError(f"LED {name!r}: expected a mapping of fields", path)
    known = {"family", "colour", "peak_nm", "fwhm_nm", "half_angle_deg", "vf_V", "if_A",
             "luminous_intensity_cd", "wall_plug_efficiency", "note"}
    extra = set(e) - known
    if extra:
        raise InputError(f"LED {name!r}: unknown field(s) {', '.join(sorted(extra))}", path)
    try:
        bin_cd = e.get("luminous_intensity_cd")
        if bin_cd is not None:
            bin_cd = tuple(float(v) for v in (bin_cd if isinstance(bin_cd, (list, tuple)) else [bin_cd, bin_cd]))
            if len(bin_cd) != 2 or bin_cd[0] <= 0 or bin_cd[1] < bin_cd[0]:
                raise InputError(f"LED {name!r}: luminous_intensity_cd must be [min, max] > 0", path)
        return LedSpec(
            name=str(name), colour=str(e.get("colour", "")), peak_nm=float(e["peak_nm"]),
            fwhm_nm=float(e["fwhm_nm"]), half_angle_deg=float(e["half_angle_deg"]), vf_V=float(e["vf_V"]),
            if_A=float(e["if_A"]), luminous_intensity_bin_cd=bin_cd,
            wall_plug_efficiency=None if e.get("wall_plug_efficiency") is None else float(e["wall_plug_efficiency"]),
            family=str(e.get("family", "")), note=str(e.get("note", "")),
        )
    except KeyError as k:
        raise InputError(f"LED {name!r}: missing field {k.args[0]!r}", path) from None
    except (TypeError, ValueError) as err:
        if isinstance(err, InputError):
            raise
        raise InputError(f"LED {name!r}: {err}", path) from None


def load_leds(path=None) -> dict[str, LedSpec]:
    """LEDs from a YAML file shaped like ``data/leds.yaml`` (the bundled set when ``path`` is None).

    Examples
    --------
    >>> sorted(load_leds())[:2]
    ['L-53SGC', 'L-53SRC-A']
    """
    if path is None:
        text, where = read_text("leds.yaml"), None
    else:
        from pathlib import Path

        p = Path(path)
        try:
            text = p.read_text("utf-8")
        except OSError as e:
            raise InputError(f"cannot read LED file: {e.strerror}", p) from None
        where = str(p)
    doc = parse_yaml(text, where)
    if not isinstance(doc, dict) or not isinstance(doc.get("leds"), dict) or not doc["leds"]:
        raise InputError("an LED file needs a non-empty 'leds:' mapping of name -> fields", where)
    return {name: _led_from_entry(name, e, where) for name, e in doc["leds"].items()}


@lru_cache(maxsize=1)
def _bundled():
    return load_leds()


def get_led(name: str) -> LedSpec:
    """A bundled LED by name (see ``data/leds.yaml``)."""
    leds = _bundled()
    if name not in leds:
        raise InputError(f"unknown LED {name!r}; known: {', '.join(sorted(leds))}")
    return leds[name]
