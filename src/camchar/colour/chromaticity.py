"""Chromaticity of recorded colours and of LED spectra; dominant wavelength.

Camera values are *assumed* to be sRGB-encoded (IEC 61966-2-1: sRGB primaries, D65 white,
the sRGB transfer function). That is what an uncharacterised consumer camera or video
digitiser approximates; it is an assumption, not a measurement, and an LED's recorded xy is
only as good as it. For CIE xy the encoded values are first decoded to linear RGB (values
scaled by the white level, 255 or 65535), then converted to XYZ with the sRGB matrix. The
``rg`` chromaticity ``(R, G) / (R + G + B)`` is computed on the recorded (encoded) values,
as a detector would.

The LED's true colour comes from a spectral model: colour-science's *Ohno (2005)* single-LED
model ``S = (g + 2 g^5) / 3`` with ``g = exp(-((lambda - lambda_p) / D)^2)``. Its parameter
``D`` (``half_spectral_width`` in colour-science) is *not* the full width at half maximum that
datasheets print: S = 1/2 where g = g* (the root of ``g + 2 g^5 = 3/2``, g* = 0.80861), so
``FWHM = 2 D sqrt(-ln g*) = 0.92182 D``; a 20 nm FWHM LED needs ``D = 21.70 nm``.

References
----------
- IEC 61966-2-1:1999, Multimedia systems and equipment - Colour measurement and management -
  Part 2-1: Default RGB colour space - sRGB.
- Ohno, Y. (2005). Spectral design considerations for white LED color rendering.
  Optical Engineering, 44(11), 111302.
- CIE 015:2004 Colorimetry, 3rd ed.: dominant wavelength and excitation purity.
- Kingbright, L-53SRC-D datasheet (peak 660 nm, dominant 640 nm, half-width 20 nm).

Examples
--------
>>> import numpy as np
>>> [round(float(v), 4) for v in srgb_to_xy(np.array([255, 0, 0], np.uint8))]
[0.64, 0.33]
>>> print(f"{ohno_width_from_fwhm(20.0):.2f}")
21.70
"""

from __future__ import annotations

import csv
import io
from dataclasses import asdict, dataclass
from functools import lru_cache

import numpy as np

from camchar.errors import InputError

__all__ = [
    "D65_XY", "CMFS_NAME", "LEDSpec", "rg_chromaticity", "srgb_to_linear", "srgb_to_xy",
    "dominant_wavelength", "ohno_width_from_fwhm", "sd_led_ohno2005", "sd_led", "spectrum_xy",
    "led_spec", "led_specs", "led_colour",
]

CMFS_NAME = "CIE 1931 2 Degree Standard Observer"
D65_XY = np.array([0.3127, 0.3290])


def rg_chromaticity(rgb: np.ndarray) -> np.ndarray:
    """``(r, g) = (R, G) / (R + G + B)`` of ``(..., 3)`` values; (1/3, 1/3) for black.

    Examples
    --------
    >>> rg_chromaticity(np.array([200.0, 100.0, 100.0])).tolist()
    [0.5, 0.25]
    """
    rgb = np.asarray(rgb, dtype=float)
    s = rgb.sum(axis=-1, keepdims=True)
    safe = np.where(s > 0, s, 1.0)
    out = np.where(s > 0, rgb / safe, 1.0 / 3.0)
    return out[..., :2]


def srgb_to_linear(rgb: np.ndarray, white: float | None = None) -> np.ndarray:
    """Decode sRGB-encoded values to linear RGB in [0, 1] (IEC 61966-2-1 transfer function).

    ``white`` is the level of encoded 1.0 (default: 255 for uint8 or floats > 1, 65535 for
    uint16, 1 for floats already in [0, 1]).
    """
    import colour

    arr = np.asarray(rgb)
    if white is None:
        if arr.dtype == np.uint16:
            white = 65535.0
        elif arr.dtype == np.uint8 or np.nanmax(arr) > 1.0:
            white = 255.0
        else:
            white = 1.0
    return colour.cctf_decoding(np.clip(arr.astype(float) / white, 0, 1), function="sRGB")


def srgb_to_xy(rgb: np.ndarray, white: float | None = None) -> np.ndarray:
    """CIE 1931 xy of sRGB-encoded ``(..., 3)`` camera values (decoded to linear first).

    References
    ----------
    IEC 61966-2-1:1999 (sRGB).

    Examples
    --------
    >>> np.round(srgb_to_xy(np.array([[0, 255, 0], [0, 0, 255], [255, 255, 255]], np.uint8)), 4).tolist()
    [[0.3, 0.6], [0.15, 0.06], [0.3127, 0.329]]
    """
    import colour

    lin = srgb_to_linear(rgb, white)
    return colour.XYZ_to_xy(lin @ _srgb_matrix().T)


@lru_cache(maxsize=None)
def _srgb_matrix() -> np.ndarray:
    # Derived from the primaries and D65 (IEC 61966-2-1 prints a 4-digit rounding of it).
    import colour

    cs = colour.RGB_COLOURSPACES["sRGB"]
    return colour.normalised_primary_matrix(cs.primaries, D65_XY)


def dominant_wavelength(xy: np.ndarray, white_xy: np.ndarray = D65_XY) -> tuple[float, float]:
    """Dominant wavelength (nm) and excitation purity of a chromaticity, relative to a white.

    A negative wavelength is colour-science's convention for purples: the complementary
    wavelength, negated. colour-science returns the nearest 1 nm sample of the spectral locus.

    References
    ----------
    CIE 015:2004; colour-science ``colour.dominant_wavelength``.

    Examples
    --------
    >>> dominant_wavelength(np.array([0.64, 0.33]))[0]
    611.0
    """
    import colour

    cmfs = colour.MSDS_CMFS[CMFS_NAME]
    xy = np.asarray(xy, dtype=float)
    wl = float(np.asarray(colour.dominant_wavelength(xy, white_xy, cmfs)[0]))
    purity = float(np.asarray(colour.excitation_purity(xy, white_xy, cmfs)))
    return wl, purity


@lru_cache(maxsize=None)
def _ohno_g_half() -> float:
    from scipy.optimize import brentq

    return float(brentq(lambda g: g + 2.0 * g**5 - 1.5, 0.5, 1.0, xtol=1e-15))


def ohno_width_from_fwhm(fwhm_nm: float) -> float:
    """The Ohno (2005) width parameter D (colour-science's ``half_spectral_width``) for a FWHM.

    References
    ----------
    Ohno (2005), eq. for the single-LED model; derivation in the module docstring.

    Examples
    --------
    >>> round(ohno_width_from_fwhm(0.92182311965), 6)
    1.0
    """
    return float(fwhm_nm) / (2.0 * np.sqrt(-np.log(_ohno_g_half())))


def sd_led_ohno2005(peak_nm: float, fwhm_nm: float, shape=None):
    """Ohno (2005) single-LED spectrum with a given peak and *FWHM*, normalised to peak 1.

    References
    ----------
    Ohno, Y. (2005). Optical Engineering, 44(11), 111302.

    Examples
    --------
    >>> import colour
    >>> sd = sd_led_ohno2005(660, 20, colour.SpectralShape(600, 720, 1))
    >>> round(float(sd[650]), 6), round(float(sd[670]), 6), round(float(sd[660]), 6)
    (0.5, 0.5, 1.0)
    """
    import colour

    shape = shape or colour.SpectralShape(360, 830, 1)
    return colour.sd_single_led(peak_nm, shape=shape, method="Ohno 2005",
                                half_spectral_width=ohno_width_from_fwhm(fwhm_nm))


def sd_led(peak_nm: float, fwhm_nm: float, shape=None):
    """LED spectrum from peak and FWHM: :func:`sd_led_ohno2005`, camchar's LED model."""
    return sd_led_ohno2005(peak_nm, fwhm_nm, shape)


def spectrum_xy(sd) -> np.ndarray:
    """CIE 1931 xy of a spectral distribution (2 degree observer).

    Examples
    --------
    >>> np.round(spectrum_xy(sd_led_ohno2005(660, 20)), 3).tolist()
    [0.725, 0.275]
    """
    import colour

    xyz = colour.sd_to_XYZ(sd, cmfs=colour.MSDS_CMFS[CMFS_NAME], method="Integration")
    return colour.XYZ_to_xy(xyz)


@dataclass(frozen=True)
class LEDSpec:
    """Datasheet values of an LED (package data ``colour/data/leds.csv``)."""

    name: str
    peak_nm: float
    dominant_nm: float
    fwhm_nm: float
    intensity_min_mcd: float
    intensity_max_mcd: float
    viewing_angle_deg: float
    forward_voltage_v: float
    current_ma: float

    @property
    def intensity_cd(self) -> float:
        """Mid-range luminous intensity in candela."""
        return 0.5e-3 * (self.intensity_min_mcd + self.intensity_max_mcd)

    def to_dict(self) -> dict:
        return asdict(self)


def led_specs() -> dict[str, LEDSpec]:
    """All LEDs in the package data, by name."""
    from importlib.resources import files

    text = (files("camchar.colour") / "data" / "leds.csv").read_text(encoding="utf-8")
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.startswith("#")]
    out = {}
    for d in csv.DictReader(io.StringIO("\n".join(lines))):
        out[d["name"]] = LEDSpec(d["name"], *(float(d[k]) for k in list(LEDSpec.__dataclass_fields__)[1:]))
    return out


def led_spec(name: str = "kingbright-l53src-dw") -> LEDSpec:
    """One LED's datasheet values.

    Examples
    --------
    >>> s = led_spec()
    >>> s.peak_nm, s.dominant_nm, s.fwhm_nm
    (660.0, 640.0, 20.0)
    """
    specs = led_specs()
    if name not in specs:
        raise InputError(f"unknown LED {name!r}; known: {', '.join(specs)}")
    return specs[name]


def led_colour(spec: LEDSpec | str = "kingbright-l53src-dw") -> dict:
    """The modelled LED's xy, dominant wavelength and purity, beside the datasheet's dominant.

    Examples
    --------
    >>> c = led_colour()
    >>> c["dominant_nm_model"], c["dominant_nm_datasheet"]
    (648.0, 640.0)
    """
    if isinstance(spec, str):
        spec = led_spec(spec)
    sd = sd_led(spec.peak_nm, spec.fwhm_nm)
    xy = spectrum_xy(sd)
    wl, purity = dominant_wavelength(xy)
    return {
        "led": spec.name, "model": "Ohno 2005", "peak_nm": spec.peak_nm, "fwhm_nm": spec.fwhm_nm,
        "ohno_width_nm": ohno_width_from_fwhm(spec.fwhm_nm), "xy": [float(v) for v in xy],
        "dominant_nm_model": wl, "purity_model": purity, "dominant_nm_datasheet": spec.dominant_nm,
    }
