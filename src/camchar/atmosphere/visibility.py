"""Marker visibility: detection range, required intensity and power, LED choice, the report's data.

Horizontal line of sight at the flight altitude (the follower and the marker fly together);
transmittance from :func:`camchar.atmosphere.extinction` per nm, the camera model of
:mod:`camchar.atmosphere.observer`.

``visibility.json`` (schema ``"camchar.visibility/1"``): the dict of :func:`visibility_report`,
written with its figures (:mod:`camchar.atmosphere.plots`) by
:func:`camchar.atmosphere.outputs.write_visibility` (also importable from here)::

    {
      "schema": "camchar.visibility/1",
      "inputs": {"altitude_km", "range_m", "background": {name, luminance_cd_m2, horizon_cd_m2},
                 "camera": CameraSpec dict, "visibility_km" (null = Elterman clear ~23 km),
                 "snr_threshold", "clutter_contrast", "method"},
      "table": [ {"rank", "led", "colour", "peak_nm", "required_radiant_W_sr",
                  "required_luminous_cd", "required_electrical_W", "datasheet_radiant_W_sr",
                  "datasheet_luminous_cd", "margin" (datasheet / required intensity; >= 1 detected),
                  "max_range_m" (datasheet intensity), "limiting", "transmittance",
                  "feasible" (one datasheet unit is detected at range_m: margin >= 1, max_range_m >= range_m),
                  "achievable" (some drive or number of units of this LED is: required_* finite)} ...],
      "recommendation": "one sentence",
      "curves": {
        "snr_vs_range": {"range_m": [...], "snr": {led: [...]}, "threshold": 6},
        "range_vs_altitude": {"altitude_km": [...], "max_range_m": {led: [...]}},
        "range_vs_background": {"luminance_cd_m2": [...], "max_range_m": {led: [...]}},
        "extinction_vs_altitude": {"altitude_km": [...], "total_km": {led: [...]}}
      },
      "study_table": [rows of camchar.atmosphere.study.study_comparison()],
      "plots": {"extinction_vs_altitude": "extinction_vs_altitude.png", "transmittance_vs_range": ...,
                "snr_vs_range": ..., "range_vs_background": ...}   (PNG; a PDF of each beside it)
    }

Ranges in metres, coefficients in km^-1, intensities on the LED axis.

References
----------
- Elterman (1968); Koschmieder (1924); Ohno (2005) — see :mod:`camchar.atmosphere`.

Examples
--------
>>> from camchar.atmosphere.led import get_led
>>> from camchar.atmosphere.observer import get_camera, get_background
>>> d = detect(get_led("L-53SRC-DW"), 5.0, 0.0, get_camera("eyecam"), get_background("indoor"))
>>> d.detected, d.signal_clipped, d.limiting
(True, True, 'background')
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from camchar.atmosphere.elterman import EXTINCTION_METHODS, extinction
from camchar.atmosphere.led import WAVELENGTHS_NM, LedSpec, load_leds, photopic_V, relative_intensity
from camchar.atmosphere.observer import (
    CLUTTER_CONTRAST, SNR_THRESHOLD, Background, CameraSpec, allard_illuminance_lux, camera_detection,
    threshold_illuminance_lux,
)
from camchar.atmosphere.outputs import write_visibility  # re-exported: the writer of the report
from camchar.errors import InputError
from camchar.registry import method_name

__all__ = [
    "spectral_transmittance", "detect", "snr_vs_range", "max_detection_range", "required_intensity",
    "choose_led", "human_max_range", "visibility_report", "write_visibility", "CANDIDATES",
]

#: LEDs ranked by ``choose_led`` by default: one per colour plus the study's two Kingbrights.
CANDIDATES = ("hp-deep-red-660", "hp-red-630", "hp-amber-590", "hp-green-528", "hp-blue-470",
              "hp-royal-blue-450", "hp-nir-850", "L-53SRC-DW", "L-53SGC")


@lru_cache(maxsize=256)
def _beta_km(altitude_km: float, visibility_km, method: str) -> np.ndarray:
    return np.asarray(extinction(WAVELENGTHS_NM, altitude_km, method=method, visibility_km=visibility_km).total_km)


def spectral_transmittance(altitude_km, range_m, visibility_km=None, method="Elterman 1968") -> np.ndarray:
    """Horizontal-path transmittance on ``WAVELENGTHS_NM`` (300-1100 nm).

    Examples
    --------
    >>> float(spectral_transmittance(1.0, 0.0).min())
    1.0
    """
    r = float(range_m)
    if not np.isfinite(r) or r < 0:
        raise InputError(f"range must be a non-negative number of metres, got {range_m}")
    return np.exp(-_beta_km(float(altitude_km), visibility_km, method) * r / 1000.0)


@lru_cache(maxsize=64)
def _led_spectrum(led: LedSpec) -> np.ndarray:
    return led.spectrum()


def detect(led: LedSpec, range_m, altitude_km, camera: CameraSpec, background: Background, visibility_km=None,
           off_axis_deg=0.0, intensity_scale=1.0, snr_threshold=SNR_THRESHOLD, clutter_contrast=CLUTTER_CONTRAST,
           exposure_s=None, method="Elterman 1968"):
    """Camera detection of one LED (see :func:`camchar.atmosphere.observer.camera_detection`)."""
    spec = _led_spectrum(led) * float(relative_intensity(off_axis_deg, led.half_angle_deg)) * float(intensity_scale)
    T = spectral_transmittance(altitude_km, range_m, visibility_km, method)
    return camera_detection(spec, range_m, T, camera, background, snr_threshold, clutter_contrast, exposure_s)


def snr_vs_range(led, ranges_m, altitude_km, camera, background, **kw) -> np.ndarray:
    """SNR (with clipping) at each range."""
    return np.array([detect(led, r, altitude_km, camera, background, **kw).snr for r in np.asarray(ranges_m, float)])


def max_detection_range(led, altitude_km, camera, background, r_min=0.1, r_max=1e5, **kw) -> float:
    """Largest range (m) at which :func:`detect` says detected (bisection in log range); 0 if never.

    Detection is monotonic in range for this model (signal falls as T/d^2, background does not grow).
    """
    def ok(r):
        return detect(led, r, altitude_km, camera, background, **kw).detected

    if not ok(r_min):
        return 0.0
    if ok(r_max):
        return float(r_max)
    lo, hi = np.log(r_min), np.log(r_max)
    for _ in range(30):  # 13.8 / 2^30: range to 1e-8 relative
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(np.exp(mid)) else (lo, mid)
    return float(np.exp(lo))


@dataclass
class Requirement:
    led: str
    colour: str
    peak_nm: float
    required_radiant_W_sr: float
    required_luminous_cd: float
    required_electrical_W: float
    datasheet_radiant_W_sr: float
    datasheet_luminous_cd: float
    margin: float
    max_range_m: float
    limiting: str
    transmittance: float
    feasible: bool
    achievable: bool

    def to_dict(self):
        from dataclasses import asdict

        return asdict(self)


def required_intensity(led: LedSpec, range_m, altitude_km, camera, background, visibility_km=None,
                       snr_threshold=SNR_THRESHOLD, clutter_contrast=CLUTTER_CONTRAST, method="Elterman 1968",
                       with_range=True) -> Requirement:
    """On-axis intensity (and electrical power) this LED type needs to be detected at ``range_m``.

    The signal is linear in the intensity, so the requirement is solved in closed form:
    ``S >= max(k^2/2 + sqrt(k^4/4 + k^2 N), c (B + D))`` with ``N = B + D + r^2``; not
    ``achievable`` when that exceeds the well left above the background (saturation) or the
    camera has no response at the LED's wavelength.

    ``feasible`` is about one datasheet unit and uses the same test as ``max_range_m``
    (:func:`detect` at the datasheet intensity), so ``feasible``, ``margin >= 1`` and
    ``max_range_m >= range_m`` agree (up to the range search's 1e-8 relative resolution).
    A unit that is not enough can still be ``achievable`` with more drive or more units.
    """
    d1 = detect(led, range_m, altitude_km, camera, background, visibility_km, snr_threshold=snr_threshold,
                clutter_contrast=clutter_contrast, method=method)
    per_unit = d1.signal_unclipped_e / led.radiant_intensity_W_sr  # electrons per W/sr
    k = snr_threshold
    n = d1.background_e + d1.dark_e + camera.read_noise_e**2
    s_req = max(0.5 * k * k + np.sqrt(0.25 * k**4 + k * k * n), clutter_contrast * (d1.background_e + d1.dark_e))
    room = camera.full_well_e - d1.background_e - d1.dark_e
    achievable = per_unit > 0 and s_req <= room
    i_req_out = float(s_req / per_unit) if achievable else np.inf
    limiting = d1.limiting if achievable else ("saturation" if per_unit > 0 else "no camera response")
    rng = max_detection_range(led, altitude_km, camera, background, visibility_km=visibility_km,
                              snr_threshold=snr_threshold, clutter_contrast=clutter_contrast,
                              method=method) if with_range else float("nan")
    margin = led.radiant_intensity_W_sr / i_req_out if achievable and i_req_out > 0 else 0.0
    # d1 is the datasheet unit at range_m: the very test max_detection_range bisects on
    feasible = d1.detected
    return Requirement(
        led.name, led.colour, led.peak_nm, i_req_out, i_req_out * led.efficacy_lm_W,
        float(led.power_for_radiant_intensity_W(i_req_out)), led.radiant_intensity_W_sr, led.luminous_intensity_cd,
        float(margin), rng, limiting, d1.band_transmittance, bool(feasible), bool(achievable))


def choose_led(altitude_km, range_m, camera, background, visibility_km=None, leds=None,
               snr_threshold=SNR_THRESHOLD, clutter_contrast=CLUTTER_CONTRAST, method="Elterman 1968"):
    """Rank LEDs by the electrical power they need for detection at ``range_m``.

    Returns
    -------
    table : list of dict (ranked, achievable first), recommendation : str
    """
    if leds is None:
        allleds = load_leds()
        leds = [allleds[n] for n in CANDIDATES]
    reqs = [required_intensity(led, range_m, altitude_km, camera, background, visibility_km, snr_threshold,
                               clutter_contrast, method) for led in leds]
    reqs.sort(key=lambda r: (not r.achievable, r.required_electrical_W))
    table = []
    for i, r in enumerate(reqs, 1):
        d = r.to_dict()
        d["rank"] = i
        table.append(d)
    best = reqs[0]
    if not best.achievable:
        rec = (f"No LED can be detected at {range_m:g} m against {background.luminance_cd_m2:g} cd/m^2 with the "
               f"{camera.name} camera: the background fills the pixel ({best.limiting}); use a smaller aperture, "
               "a narrow-band filter at the LED wavelength, or a camera with a shorter minimum exposure.")
    else:
        own = ("already enough" if best.feasible else
               f"about {int(np.ceil(1 / best.margin))} units or {best.required_electrical_W:.3g} W electrical needed")
        rec = (f"Use {best.led} ({best.colour}, {best.peak_nm:g} nm): it needs {best.required_luminous_cd:.3g} cd "
               f"({best.required_radiant_W_sr * 1e3:.3g} mW/sr, {best.required_electrical_W:.3g} W) on axis at "
               f"{range_m:g} m, {altitude_km:g} km; one datasheet unit gives margin {best.margin:.2g} ({own}); "
               f"limited by {best.limiting}.")
    return table, rec


def human_max_range(led: LedSpec, altitude_km, background: Background, visibility_km=None,
                    threshold_method="ICAO Doc 9328") -> float:
    """Allard's-law range (m) for the eye: ``I T(d) / d^2 = E_t(B)`` with photopic band transmittance."""
    et = float(threshold_illuminance_lux(background.luminance_cd_m2, threshold_method))
    v = photopic_V() * led.spectrum()
    beta = _beta_km(float(altitude_km), visibility_km, "Elterman 1968")

    def e(d):
        t = float(np.trapezoid(v * np.exp(-beta * d / 1000.0), WAVELENGTHS_NM) / np.trapezoid(v, WAVELENGTHS_NM))
        return allard_illuminance_lux(led.luminous_intensity_cd, t, d)

    lo, hi = np.log(0.01), np.log(1e6)
    if e(np.exp(lo)) < et:
        return 0.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if e(np.exp(mid)) >= et else (lo, mid)
    return float(np.exp(lo))


# --- report ------------------------------------------------------------------------------------

def _curve_leds(table, n=5):
    leds = load_leds()
    names, seen = [], set()
    for row in table:
        if row["colour"] not in seen and len(names) < n:
            names.append(row["led"])
            seen.add(row["colour"])
    return [leds[nm] for nm in names]


def visibility_report(altitude_km, range_m, camera, background, visibility_km=None,
                      snr_threshold=SNR_THRESHOLD, clutter_contrast=CLUTTER_CONTRAST, method="Elterman 1968",
                      curve_points=24) -> dict:
    """Everything ``visibility.json`` holds (see the module docstring for the schema)."""
    from camchar.atmosphere.observer import get_background as _bg
    from camchar.atmosphere.study import study_comparison

    method = method_name(EXTINCTION_METHODS, method, "extinction method")
    table, rec = choose_led(altitude_km, range_m, camera, background, visibility_km,
                            snr_threshold=snr_threshold, clutter_contrast=clutter_contrast, method=method)
    leds = _curve_leds(table)
    kw = dict(visibility_km=visibility_km, snr_threshold=snr_threshold, clutter_contrast=clutter_contrast,
              method=method)
    ranges = np.geomspace(1.0, max(10.0 * range_m, 100.0), curve_points)
    alts = np.linspace(0.0, 20.0, 9)
    lums = np.geomspace(1e-3, 3e4, 12)
    heights = np.arange(0.0, 50.1, 1.0)
    curves = {
        "snr_vs_range": {"range_m": ranges, "threshold": snr_threshold, "snr": {
            led.name: snr_vs_range(led, ranges, altitude_km, camera, background, **kw) for led in leds}},
        "range_vs_altitude": {"altitude_km": alts, "max_range_m": {
            led.name: [max_detection_range(led, a, camera, background, **kw) for a in alts] for led in leds}},
        "range_vs_background": {"luminance_cd_m2": lums, "max_range_m": {
            led.name: [max_detection_range(led, altitude_km, camera, _bg(luminance_cd_m2=b), **kw) for b in lums]
            for led in leds}},
        "extinction_vs_altitude": {"altitude_km": heights, "total_km": {
            led.name: extinction(led.peak_nm, heights, method=method, visibility_km=visibility_km).total_km
            for led in leds}},
        "transmittance_vs_range": {"range_m": ranges, "transmittance": {
            led.name: [float(np.exp(-extinction(led.peak_nm, altitude_km, method=method,
                                                visibility_km=visibility_km).total_km * r / 1000))
                       for r in ranges] for led in leds}},
    }
    return {
        "schema": "camchar.visibility/1",
        "inputs": {"altitude_km": altitude_km, "range_m": range_m,
                   "background": {"name": background.name, "luminance_cd_m2": background.luminance_cd_m2,
                                  "horizon_cd_m2": background.horizon_cd_m2},
                   "camera": camera.to_dict(), "visibility_km": visibility_km, "snr_threshold": snr_threshold,
                   "clutter_contrast": clutter_contrast, "method": method},
        "table": table,
        "recommendation": rec,
        "curves": curves,
        "study_table": study_comparison(),
        "plots": {},
    }
