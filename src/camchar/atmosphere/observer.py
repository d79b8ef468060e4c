"""Observers of a point source: a camera (the main model) and the human eye (Allard's law).

Camera
------
For an LED of spectral radiant intensity ``I(lambda)`` (W/sr/nm) at range ``d`` through a path
of transmittance ``T(lambda)``, the electrons in the brightest pixel of its image are::

    S = t f_spot A_ap tau_o  sum I(lambda) T(lambda) / d^2 QE(lambda) lambda/(hc) dlambda

with ``A_ap = pi (f / 2N)^2``. The background in one pixel of solid angle ``Omega_pix`` is::

    B = t A_ap Omega_pix tau_o  sum L_app(lambda) QE(lambda) lambda/(hc) dlambda

where ``L_app = L_bg T + L_horizon (1 - T)`` (Koschmieder: the path adds airlight
proportional to ``1 - T`` of the horizon sky), and ``L(lambda)`` has the CIE D65 shape scaled to
the background luminance. Noise is shot (signal and background), dark and read noise.
Auto-exposure drives the background to ``auto_exposure_target`` of the full well within the
camera's exposure range. The point is **detected** when

1. the background does not saturate the pixel (the LED's own excess is clipped at full well),
2. ``SNR = S / sqrt(S + B + D t + r^2) >= snr_threshold`` (default 6), and
3. the contrast ``S / B >= clutter_contrast`` (default 0.05): a non-uniform bright background
   (cloud edges, terrain, compression blocks of an 8-bit video) hides a point whose contrast is
   below a few per cent whatever the shot noise. The 5 % default sits between Koschmieder's 2 %
   for a large uniform target seen by eye (Koschmieder 1924; WMO-No. 8) and the 5-10 %
   pixel-to-pixel variation of a textured sky or of MPEG-2/JPEG artefacts at 8 bits (1 DN is
   0.4-1 % of a mid-grey background, block artefacts several DN).

Human
-----
Allard's law ``E = I T / d^2`` against the threshold illuminance ``E_t(B)``.

References
----------
- Koschmieder, H. (1924). Theorie der horizontalen Sichtweite. Beitr. Phys. freien Atmos. 12.
- WMO (2018). Guide to Instruments and Methods of Observation (WMO-No. 8), Vol. I ch. 9
  (visibility; 0.05 contrast threshold for MOR, Allard's law).
- CIE S 017:2020 / IEC 60050-845, 17-31-025: Allard's law; IES/IALA: visual threshold in
  point vision 2e-7 lux against a dark background.
- ICAO (2005). Manual of Runway Visual Range Observing and Reporting Practices, Doc 9328
  AN/908, 3rd ed. (and ICAO Annex 3, Meteorological Service for International Air
  Navigation): visual threshold of illumination as a function of background luminance,
  ``log10 E_t = 0.05 (log10 B)^2 + 0.573 log10 B - 6.667`` (E_t lux, B cd/m^2).
  Consistency check: at B = 1 cd/m^2 it gives 10^-6.667 = 2.15e-7 lux, the 2e-7 lux
  point-vision threshold against a dark background (IES/IALA) to within 8 %.
- Janesick, J. R. (2007). Photon Transfer. SPIE Press (shot/read/dark noise model).
- EMVA Standard 1288 (2021), release 4.0 (camera noise model, QE, full well).

Examples
--------
>>> cam = get_camera("eyecam")
>>> round(cam.aperture_area_m2 * 1e6, 3)
7.306
>>> f"{threshold_illuminance_lux(1.0):.2e}"
'2.15e-07'
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, replace
from functools import lru_cache
from pathlib import Path

import numpy as np

from camchar.atmosphere._data import read_table, read_text
from camchar.atmosphere.led import H_PLANCK, C_LIGHT, K_M, WAVELENGTHS_NM, photopic_V
from camchar.errors import InputError
from camchar.io.yamlfile import parse_yaml
from camchar.registry import dispatch

__all__ = [
    "CameraSpec", "load_cameras", "get_camera", "camera_from_calibration", "Background", "get_background",
    "backgrounds", "background_spectral_radiance", "CameraDetection", "camera_detection",
    "threshold_illuminance_lux", "THRESHOLD_METHODS", "allard_illuminance_lux",
    "SNR_THRESHOLD", "CLUTTER_CONTRAST",
]

SNR_THRESHOLD = 6.0
CLUTTER_CONTRAST = 0.05


# --- cameras -------------------------------------------------------------------------------

@dataclass(frozen=True)
class CameraSpec:
    """Radiometric description of a camera (SI inside)."""

    name: str
    description: str
    ifov_rad: tuple[float, float]
    focal_length_mm: float
    f_number: float
    optics_transmission: float
    qe: tuple[tuple[float, float], ...]
    read_noise_e: float
    dark_current_e_s: float
    full_well_e: float
    exposure_s: tuple[float, float]
    auto_exposure_target: float
    spot_fraction: float
    ifov_source: str = "preset"

    @property
    def aperture_area_m2(self) -> float:
        d = self.focal_length_mm * 1e-3 / self.f_number
        return float(np.pi * d * d / 4.0)

    @property
    def pixel_solid_angle_sr(self) -> float:
        return float(self.ifov_rad[0] * self.ifov_rad[1])

    def qe_curve(self, wavelengths_nm=None) -> np.ndarray:
        if wavelengths_nm is None:
            return _qe_on_grid(self.qe)
        q = np.asarray(self.qe, dtype=float)
        return np.interp(np.asarray(wavelengths_nm, float), q[:, 0], q[:, 1], left=0.0, right=0.0)

    def to_dict(self) -> dict:
        d = asdict(self)
        d.update(aperture_area_m2=self.aperture_area_m2, pixel_solid_angle_sr=self.pixel_solid_angle_sr)
        return d


@lru_cache(maxsize=32)
def _qe_on_grid(qe) -> np.ndarray:
    q = np.asarray(qe, dtype=float)
    return np.interp(WAVELENGTHS_NM, q[:, 0], q[:, 1], left=0.0, right=0.0)


def _camera_from_entry(name, e, where=None) -> CameraSpec:
    try:
        ifov = e["ifov_rad"]
        ifov = (float(ifov), float(ifov)) if not isinstance(ifov, (list, tuple)) else (float(ifov[0]), float(ifov[1]))
        cam = CameraSpec(
            name=str(name), description=str(e.get("description", "")), ifov_rad=ifov,
            focal_length_mm=float(e["focal_length_mm"]), f_number=float(e["f_number"]),
            optics_transmission=float(e["optics_transmission"]),
            qe=tuple((float(a), float(b)) for a, b in e["qe"]), read_noise_e=float(e["read_noise_e"]),
            dark_current_e_s=float(e["dark_current_e_s"]), full_well_e=float(e["full_well_e"]),
            exposure_s=(float(e["exposure_s"][0]), float(e["exposure_s"][1])),
            auto_exposure_target=float(e["auto_exposure_target"]), spot_fraction=float(e["spot_fraction"]),
        )
    except KeyError as k:
        raise InputError(f"camera {name!r}: missing field {k.args[0]!r}", where) from None
    except (TypeError, ValueError) as err:
        raise InputError(f"camera {name!r}: {err}", where) from None
    if min(cam.ifov_rad) <= 0 or cam.f_number <= 0 or cam.full_well_e <= 0 or not 0 < cam.spot_fraction <= 1:
        raise InputError(f"camera {name!r}: ifov, f-number, full well must be positive and spot fraction in (0, 1]",
                         where)
    return cam


@lru_cache(maxsize=1)
def load_cameras() -> dict[str, CameraSpec]:
    """The bundled camera presets (``data/cameras.yaml``).

    Examples
    --------
    >>> sorted(load_cameras())
    ['eyecam', 'machine-vision']
    """
    doc = parse_yaml(read_text("cameras.yaml"))
    return {n: _camera_from_entry(n, e) for n, e in doc["cameras"].items()}


def get_camera(name: str) -> CameraSpec:
    """A camera preset by name."""
    cams = load_cameras()
    if name not in cams:
        raise InputError(f"unknown camera preset {name!r}; known: {', '.join(sorted(cams))}")
    return cams[name]


def _read_camera_model(path: Path):
    try:  # another camchar module may own the file formats; use it when present
        from camchar.calib.formats import read_model  # type: ignore[attr-defined]
    except ImportError:
        read_model = None
    if read_model is not None:
        try:
            return read_model(path)
        except InputError:
            raise
        except Exception:  # noqa: BLE001 - fall back to plain JSON below
            pass
    from camchar.calib import model_from_dict

    try:
        doc = json.loads(path.read_text("utf-8"))
    except OSError as e:
        raise InputError(f"cannot read camera model: {e.strerror}", path) from None
    except json.JSONDecodeError as e:
        raise InputError(f"not a camchar JSON camera model: {e.msg}", path, e.lineno) from None
    if isinstance(doc, dict) and "model" not in doc and isinstance(doc.get("camera"), dict):
        doc = doc["camera"]
    return model_from_dict(doc)


def camera_from_calibration(base: CameraSpec, model_path) -> CameraSpec:
    """``base`` with its angle per pixel measured from a camchar calibration file.

    The pixel's angular size is the angle between the rays of neighbouring pixels at the image
    centre (columns and rows separately).
    """
    path = Path(model_path)
    model = _read_camera_model(path)
    w, h = model.image_size
    c = np.array([(w - 1) / 2.0, (h - 1) / 2.0])
    rays = model.unproject(np.array([c, c + [1.0, 0.0], c + [0.0, 1.0]]))
    if not np.all(np.isfinite(rays)):
        raise InputError("camera model cannot unproject the image centre", path)
    ax = float(np.arccos(np.clip(rays[0] @ rays[1], -1, 1)))
    ay = float(np.arccos(np.clip(rays[0] @ rays[2], -1, 1)))
    return replace(base, ifov_rad=(ax, ay), ifov_source=f"calibration {path.name}")


# --- backgrounds -------------------------------------------------------------------------------

@dataclass(frozen=True)
class Background:
    name: str
    luminance_cd_m2: float
    horizon_cd_m2: float
    description: str = ""


@lru_cache(maxsize=1)
def backgrounds() -> dict[str, Background]:
    """Background presets (``data/backgrounds.csv``).

    Examples
    --------
    >>> backgrounds()["day"].luminance_cd_m2
    8000.0
    """
    cols, rows = read_table("backgrounds.csv")
    return {r[0]: Background(r[0], float(r[1]), float(r[2]), r[3]) for r in rows}


def get_background(name: str | None = None, luminance_cd_m2: float | None = None) -> Background:
    """A preset, or a custom luminance (then the horizon sky is taken equal to it)."""
    if luminance_cd_m2 is not None:
        v = float(luminance_cd_m2)
        if not np.isfinite(v) or v < 0:
            raise InputError(f"background luminance must be >= 0 cd/m^2, got {luminance_cd_m2}")
        return Background("custom", v, v, "user-given luminance")
    bg = backgrounds()
    if name not in bg:
        raise InputError(f"unknown background preset {name!r}; known: {', '.join(bg)}")
    return bg[name]


@lru_cache(maxsize=1)
def _d65_unit_luminance():
    import colour

    d = colour.SDS_ILLUMINANTS["D65"]
    s = np.interp(WAVELENGTHS_NM, d.wavelengths, d.values, left=0.0, right=0.0)
    # D65 tabulated to 780 nm here: extend the near-IR with its last value falling off as lambda^-4-ish
    tail = WAVELENGTHS_NM > 780
    s[tail] = s[WAVELENGTHS_NM == 780][0] * (780.0 / WAVELENGTHS_NM[tail]) ** 4
    lum = K_M * np.trapezoid(photopic_V() * s, WAVELENGTHS_NM)
    return s / lum


def background_spectral_radiance(luminance_cd_m2: float) -> np.ndarray:
    """Spectral radiance (W/m^2/sr/nm) on ``WAVELENGTHS_NM`` of a D65-shaped background.

    Examples
    --------
    >>> L = background_spectral_radiance(100.0)
    >>> round(float(683 * np.trapezoid(photopic_V() * L, WAVELENGTHS_NM)), 6)
    100.0
    """
    return _d65_unit_luminance() * float(luminance_cd_m2)


# --- camera detection --------------------------------------------------------------------------

@dataclass
class CameraDetection:
    """Electrons, noise and the detection decision for one LED/range/background."""

    range_m: float
    exposure_s: float
    signal_e: float
    signal_unclipped_e: float
    background_e: float
    dark_e: float
    read_noise_e: float
    snr: float
    contrast: float
    background_saturated: bool
    signal_clipped: bool
    band_transmittance: float
    detected: bool
    margin: float
    limiting: str

    def to_dict(self) -> dict:
        return asdict(self)


_PHOTONS = WAVELENGTHS_NM * 1e-9 / (H_PLANCK * C_LIGHT)  # photons per joule at each wavelength


def _electrons_per_s(spectral_W, cam: CameraSpec) -> float:
    return float(np.trapezoid(spectral_W * cam.qe_curve() * _PHOTONS, WAVELENGTHS_NM))


def auto_exposure_s(cam: CameraSpec, background_rate_e_s: float, exposure_s: float | None = None) -> float:
    """Exposure the camera picks: background at ``auto_exposure_target`` x full well, clipped to range."""
    if exposure_s is not None:
        return float(exposure_s)
    lo, hi = cam.exposure_s
    if background_rate_e_s <= 0:
        return hi
    return float(np.clip(cam.auto_exposure_target * cam.full_well_e / background_rate_e_s, lo, hi))


def camera_detection(led_spectral_W_sr, range_m, transmittance_spectral, cam: CameraSpec, background: Background,
                     snr_threshold: float = SNR_THRESHOLD, clutter_contrast: float = CLUTTER_CONTRAST,
                     exposure_s: float | None = None) -> CameraDetection:
    """Detect one point source with a camera (see the module docstring for the model).

    Parameters
    ----------
    led_spectral_W_sr : (W,) ndarray
        Spectral radiant intensity towards the camera (W/sr/nm) on ``WAVELENGTHS_NM``.
    range_m : float
    transmittance_spectral : (W,) ndarray
        Path transmittance on ``WAVELENGTHS_NM``.
    cam : CameraSpec
    background : Background

    References
    ----------
    Janesick (2007); EMVA 1288; Koschmieder (1924).
    """
    d = float(range_m)
    if not np.isfinite(d) or d <= 0:
        raise InputError(f"range must be a positive number of metres, got {range_m}")
    T = np.asarray(transmittance_spectral, dtype=float)
    k = cam.aperture_area_m2 * cam.optics_transmission
    sig_rate = cam.spot_fraction * k * _electrons_per_s(led_spectral_W_sr * T / d**2, cam)
    L_app = (background_spectral_radiance(background.luminance_cd_m2) * T
             + background_spectral_radiance(background.horizon_cd_m2) * (1.0 - T))
    bg_rate = k * cam.pixel_solid_angle_sr * _electrons_per_s(L_app, cam)
    t = auto_exposure_s(cam, bg_rate + cam.dark_current_e_s, exposure_s)
    S0, B, D = sig_rate * t, bg_rate * t, cam.dark_current_e_s * t
    room = cam.full_well_e - B - D
    saturated = room <= 0
    S = float(np.clip(S0, 0.0, max(room, 0.0)))
    noise = np.sqrt(S + B + D + cam.read_noise_e**2)
    snr = S / noise
    contrast = S / (B + D) if B + D > 0 else np.inf
    tband_w = led_spectral_W_sr * cam.qe_curve() * _PHOTONS
    tband = float(np.trapezoid(tband_w * T, WAVELENGTHS_NM) / max(np.trapezoid(tband_w, WAVELENGTHS_NM), 1e-300))
    contrast_margin = contrast / clutter_contrast if clutter_contrast > 0 else np.inf
    margin = 0.0 if saturated else float(min(snr / snr_threshold, contrast_margin))
    detected = bool(not saturated and snr >= snr_threshold and contrast >= clutter_contrast)
    limiting = _limiting(saturated, S0 > room, tband, B, D, cam.read_noise_e, snr / snr_threshold,
                         contrast / clutter_contrast if clutter_contrast > 0 else np.inf)
    return CameraDetection(d, t, S, float(S0), float(B), float(D), cam.read_noise_e, float(snr), float(contrast),
                           bool(saturated), bool(S0 > room), tband, detected, margin, limiting)


def _limiting(saturated, clipped, tband, B, D, r, m_snr, m_clutter) -> str:
    if saturated:
        return "saturation"
    if clipped and min(m_snr, m_clutter) < 1:
        return "saturation"
    if tband < np.exp(-1.0):
        return "extinction"
    if m_clutter < m_snr:
        return "clutter"
    if B > r * r + D:
        return "background"
    return "sensor noise"


# --- human observer ------------------------------------------------------------------------------

def threshold_illuminance_ICAO(background_cd_m2):
    """Threshold illuminance (lux) for a point light against background luminance B (cd/m^2).

    ``log10 E_t = 0.05 (log10 B)^2 + 0.573 log10 B - 6.667``, with ``B`` floored at
    1e-2 cd/m^2 (below that the eye is dark-adapted and the threshold stops falling).
    At ``B = 1`` cd/m^2 it gives 2.15e-7 lux, consistent with the 2e-7 lux night threshold
    of :func:`threshold_illuminance_dark`.

    References
    ----------
    - ICAO (2005). Manual of Runway Visual Range Observing and Reporting Practices,
      Doc 9328 AN/908, 3rd ed.; ICAO Annex 3.

    Examples
    --------
    >>> f"{threshold_illuminance_ICAO(1.0):.3g}"
    '2.15e-07'
    >>> f"{threshold_illuminance_ICAO(1e4):.2e}"
    '2.66e-04'
    """
    b = np.maximum(np.asarray(background_cd_m2, dtype=float), 1e-2)
    lb = np.log10(b)
    return 10.0 ** (0.05 * lb * lb + 0.573 * lb - 6.667)


def threshold_illuminance_dark(background_cd_m2):
    """Constant 2e-7 lux: visual threshold in point vision against a dark background (IES/IALA).

    Examples
    --------
    >>> float(threshold_illuminance_dark(0.0))
    2e-07
    """
    return np.full(np.shape(background_cd_m2), 2e-7) if np.ndim(background_cd_m2) else 2e-7


#: Registry: method name -> function(B cd/m^2) -> E_t lux.
THRESHOLD_METHODS = {"ICAO Doc 9328": threshold_illuminance_ICAO, "Dark background": threshold_illuminance_dark}


def threshold_illuminance_lux(background_cd_m2, method: str = "ICAO Doc 9328"):
    """Threshold illuminance by method (see :data:`THRESHOLD_METHODS`).

    Examples
    --------
    >>> float(threshold_illuminance_lux(1.0, "Dark background"))
    2e-07
    """
    return dispatch(THRESHOLD_METHODS, method, "threshold method")(background_cd_m2)


def allard_illuminance_lux(intensity_cd, transmittance, range_m):
    """Allard's law ``E = I T / d^2`` (lux).

    References
    ----------
    CIE S 017:2020, 17-31-025 (Allard's law).

    Examples
    --------
    >>> allard_illuminance_lux(1.8, 1.0, 6.0)
    0.05
    """
    d = np.asarray(range_m, dtype=float)
    if np.any(d <= 0):
        raise InputError("range must be positive")
    if not np.ndim(d):
        return float(intensity_cd * transmittance / d**2)
    return np.asarray(intensity_cd, dtype=float) * np.asarray(transmittance, dtype=float) / d**2
