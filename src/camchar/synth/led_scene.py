"""Synthetic LED scenes with known truth: Experiment-2-like images of red LEDs.

SYNOPSIS
--------
>>> cam = camera_preset("consumer")
>>> scene = LEDScene(leds=[LED(0.0, 0.0, 1.0)], lighting="room")
>>> image, truth = render_led_scene(scene, cam, seed=1)
>>> image.shape, image.dtype, truth["leds"][0]["col"]
((600, 800, 3), dtype('uint8'), 399.5)

The renderer is radiometric in relative units. Each material (grey wall, a non-emitting
red sample such as the study's A4 folder, an LED) has a spectrum; its three raw channel
responses are integrals of spectrum x channel sensitivity (Gaussian-lobe models from the
camera preset, ``camchar/colour/data/cameras.yaml``). A white wall in room light gives a
green response of 1; an LED's ``radiance`` is its red response in the same unit (the
Kingbright L-53SRC-DW is about 1000 times brighter than a room-lit white wall per unit
area; 300 is used). An LED is a disc (its 5 mm lens at its distance through a pinhole of
focal length ``focal_px``) at its exact subpixel position, blurred by the Gaussian PSF on an
8 x 8 sub-pixel grid and only then integrated over pixels (optics before pixels, as in a
camera); the rest of the scene is blurred by the same PSF, and a weak wide halo is added. The
camera then applies channel crosstalk, automatic white balance (grey-world on the room
illuminant, locked in the dark), automatic exposure (mean green to ``target``, clamped;
beyond the shutter range it is gain, which raises the noise), Gaussian read + shot noise, a
soft knee, the sRGB transfer function, the video levels ``black_level..white_level`` and
noise added after the clip (``video_noise_dn``: the analogue link, compression).

Truth: LED centres in pixels (``(col, row)``, centre of the top-left pixel = (0, 0)),
their disc radii, the exposure used, and the true spectrum parameters.

References
----------
- Ohno, Y. (2005). Spectral design considerations for white LED color rendering.
  Optical Engineering, 44(11), 111302 (LED spectrum model, via colour-science).
- IEC 61966-2-1:1999 (sRGB transfer function).
- ITU-R BT.601 (video levels 16-235 of the Eyecam's PAL digitiser).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from camchar.errors import InputError

__all__ = [
    "LED", "Sample", "LEDScene", "CameraPreset", "camera_preset", "camera_presets",
    "render_led_scene", "experiment2_scenes", "write_experiment2",
]

_WL = np.arange(380.0, 781.0, 1.0)
LIGHTING_LEVELS = {"room": 1.0, "dark": 3e-4}


@dataclass(frozen=True)
class LED:
    """A round LED facing the camera at ``(x_m, y_m)`` off-axis (x right, y down), ``distance_m`` away."""

    x_m: float
    y_m: float
    distance_m: float
    label: str = "led"
    peak_nm: float = 660.0
    fwhm_nm: float = 20.0
    radiance: float = 300.0
    diameter_m: float = 0.005


@dataclass(frozen=True)
class Sample:
    """A non-emitting rectangular colour sample (e.g. the study's red A4 folder)."""

    x_m: float
    y_m: float
    distance_m: float
    width_m: float = 0.21
    height_m: float = 0.297
    label: str = "folder"
    step_nm: float = 600.0          # reflectance rises from ``low`` to ``high`` around here
    low: float = 0.05
    high: float = 0.70


@dataclass(frozen=True)
class LEDScene:
    """LEDs and samples in front of a grey wall under room light or in the dark."""

    leds: list = field(default_factory=list)
    samples: list = field(default_factory=list)
    lighting: str = "room"
    illuminant: str = "A"
    wall_reflectance: float = 0.45


@dataclass(frozen=True)
class CameraPreset:
    """A camera's colour model (see ``camchar/colour/data/cameras.yaml``)."""

    name: str
    description: str
    image_size: tuple
    focal_px: float
    psf_sigma_px: float
    halo_fraction: float
    halo_sigma_px: float
    sensitivities: dict
    crosstalk: tuple
    white_balance: str
    exposure: dict
    knee: float
    white_level: float
    black_level: float
    noise: dict
    video_noise_dn: float = 0.0

    def to_dict(self) -> dict:
        return asdict(self)

    def channel_sensitivities(self, wavelength_nm: np.ndarray = _WL) -> np.ndarray:
        """``(3, L)`` relative sensitivities of R, G, B (sums of Gaussian lobes)."""
        wl = np.asarray(wavelength_nm, float)
        return np.array([sum(w * np.exp(-0.5 * ((wl - p) / s) ** 2) for p, s, w in self.sensitivities[c])
                         for c in ("R", "G", "B")])


@lru_cache(maxsize=None)
def camera_presets() -> dict:
    """All camera presets from the package data, by name."""
    from importlib.resources import files

    import yaml

    data = yaml.safe_load((files("camchar.colour") / "data" / "cameras.yaml").read_text(encoding="utf-8"))
    out = {}
    for name, d in data.items():
        d = dict(d)
        d["image_size"] = tuple(d["image_size"])
        d["crosstalk"] = tuple(tuple(r) for r in d["crosstalk"])
        out[name] = CameraPreset(name=name, **d)
    return out


def camera_preset(name: str) -> CameraPreset:
    """One camera preset ("eyecam", "consumer")."""
    presets = camera_presets()
    if name not in presets:
        raise InputError(f"unknown camera preset {name!r}; known: {', '.join(presets)}")
    return presets[name]


def _led_spectrum(led: LED) -> np.ndarray:
    from camchar.colour.chromaticity import ohno_width_from_fwhm

    d = ohno_width_from_fwhm(led.fwhm_nm)
    g = np.exp(-(((_WL - led.peak_nm) / d) ** 2))
    return (g + 2 * g**5) / 3


@lru_cache(maxsize=None)
def _illuminant(name: str) -> np.ndarray:
    import colour

    sd = colour.SDS_ILLUMINANTS[name].copy().align(colour.SpectralShape(380, 780, 1))
    return np.asarray(sd.values, float)


def _sample_reflectance(s: Sample) -> np.ndarray:
    return s.low + (s.high - s.low) / (1 + np.exp(-(_WL - s.step_nm) / 12.0))


def _responses(scene: LEDScene, cam: CameraPreset):
    sens = cam.channel_sensitivities()
    e = _illuminant(scene.illuminant)
    norm = (e * sens[1]).sum()
    level = LIGHTING_LEVELS.get(scene.lighting)
    if level is None:
        raise InputError(f"lighting {scene.lighting!r} is not one of {', '.join(LIGHTING_LEVELS)}")
    white = (e * sens).sum(axis=1) / norm           # a white surface in room light
    wall = level * scene.wall_reflectance * white
    samples = [level * (e * _sample_reflectance(s) * sens).sum(axis=1) / norm for s in scene.samples]
    leds = []
    for led in scene.leds:
        spec = _led_spectrum(led)
        raw = (spec * sens).sum(axis=1)
        leds.append(led.radiance * raw / raw[0])
    return white, wall, samples, leds


def _box_overlap(lo: float, hi: float, n: int) -> np.ndarray:
    """Length of [lo, hi] inside each pixel [i - 0.5, i + 0.5], i = 0..n-1."""
    i = np.arange(n, dtype=float)
    return np.clip(np.minimum(hi, i + 0.5) - np.maximum(lo, i - 0.5), 0.0, 1.0)


def _disc_coverage(shape, col: float, row: float, radius: float, ss: int = 8) -> tuple[slice, slice, np.ndarray]:
    h, w = shape
    r = radius + 1.0
    r0, r1 = max(0, int(np.floor(row - r))), min(h, int(np.ceil(row + r)) + 1)
    c0, c1 = max(0, int(np.floor(col - r))), min(w, int(np.ceil(col + r)) + 1)
    sub = (np.arange(ss) + 0.5) / ss - 0.5
    rr = (np.arange(r0, r1)[:, None] + sub[None, :]).reshape(-1)
    cc = (np.arange(c0, c1)[:, None] + sub[None, :]).reshape(-1)
    inside = ((rr[:, None] - row) ** 2 + (cc[None, :] - col) ** 2) <= radius**2
    cov = inside.reshape(r1 - r0, ss, c1 - c0, ss).mean(axis=(1, 3))
    return slice(r0, r1), slice(c0, c1), cov


def _led_spot(shape, col: float, row: float, radius: float, sigma_px: float, ss: int = 8):
    """An LED disc blurred by the optics *before* pixel integration, as a real camera forms it.

    Blurring pixel coverage instead would pull a sub-pixel LED's light to the centre of the
    pixel it falls in (up to ~0.2 px from its true position). Returns slices and per-pixel
    coverage (area fraction units: the sum over pixels is the disc area in px^2).
    """
    from scipy.ndimage import gaussian_filter

    h, w = shape
    reach = radius + 4.0 * sigma_px + 1.0
    r0, r1 = max(0, int(np.floor(row - reach))), min(h, int(np.ceil(row + reach)) + 1)
    c0, c1 = max(0, int(np.floor(col - reach))), min(w, int(np.ceil(col + reach)) + 1)
    sub = (np.arange(ss) + 0.5) / ss - 0.5
    rr = (np.arange(r0, r1)[:, None] + sub[None, :]).reshape(-1)
    cc = (np.arange(c0, c1)[:, None] + sub[None, :]).reshape(-1)
    d2 = (rr[:, None] - row) ** 2 + (cc[None, :] - col) ** 2
    # anti-aliased edge: each sub-sample covered by the fraction of it inside the disc
    disc = np.clip((radius - np.sqrt(d2)) * ss + 0.5, 0.0, 1.0)
    if disc.sum() == 0:  # smaller than one sub-sample: a point at the nearest one
        disc.flat[np.argmin(d2)] = 1.0
    disc *= np.pi * radius**2 * ss * ss / disc.sum()  # exact area, whatever the sampling
    if sigma_px > 0:
        disc = gaussian_filter(disc, sigma_px * ss, mode="constant")
    spot = disc.reshape(r1 - r0, ss, c1 - c0, ss).mean(axis=(1, 3))
    return slice(r0, r1), slice(c0, c1), spot


def render_led_scene(scene: LEDScene, camera: CameraPreset | str, seed: int | None = 0,
                     exposure: float | None = None) -> tuple[np.ndarray, dict]:
    """Render one image of ``scene`` through ``camera``.

    Parameters
    ----------
    scene : LEDScene
    camera : CameraPreset or str
    seed : int, optional
        Noise and wall-texture seed.
    exposure : float, optional
        Force this exposure (relative units) instead of the preset's automatic exposure.

    Returns
    -------
    image : (H, W, 3) uint8 ndarray
        RGB image.
    truth : dict
        ``leds``: label, col, row, radius_px, distance_m, peak_nm, fwhm_nm, radiance;
        ``samples``: label and rect ``[x, y, w, h]``; ``exposure``, ``camera``, ``lighting``.
    """
    from scipy.ndimage import gaussian_filter

    cam = camera_preset(camera) if isinstance(camera, str) else camera
    rng = np.random.default_rng(seed)
    w, h = cam.image_size
    cx, cy = (w - 1) / 2.0, (h - 1) / 2.0
    white, wall, sample_resp, led_resp = _responses(scene, cam)

    # Wall with a gentle illumination gradient and faint texture.
    yy, xx = np.mgrid[0:h, 0:w]
    shade = 1.0 + 0.12 * np.cos(2 * np.pi * xx / w * 0.7 + rng.uniform(0, 6)) * np.cos(np.pi * yy / h)
    texture = gaussian_filter(rng.normal(0, 0.03, (h, w)), 2.0) * 3
    wall_map = np.clip(shade + texture, 0.5, 1.5)
    raw = wall[:, None, None] * wall_map[None]
    truth = {"camera": cam.name, "lighting": scene.lighting, "leds": [], "samples": []}
    for s, resp in zip(scene.samples, sample_resp):
        f = cam.focal_px / s.distance_m
        c0, c1 = cx + f * (s.x_m - s.width_m / 2), cx + f * (s.x_m + s.width_m / 2)
        r0, r1 = cy + f * (s.y_m - s.height_m / 2), cy + f * (s.y_m + s.height_m / 2)
        cov = _box_overlap(r0, r1, h)[:, None] * _box_overlap(c0, c1, w)[None, :]
        raw = raw * (1 - cov)[None] + resp[:, None, None] * (cov * wall_map)[None]
        x0, y0 = max(0, int(np.ceil(c0))), max(0, int(np.ceil(r0)))
        x1, y1 = min(w, int(np.floor(c1))), min(h, int(np.floor(r1)))
        truth["samples"].append({"label": s.label, "rect": [x0, y0, max(0, x1 - x0), max(0, y1 - y0)],
                                 "distance_m": s.distance_m})
    led_layer = np.zeros((3, h, w))
    spots = []
    for led, resp in zip(scene.leds, led_resp):
        f = cam.focal_px / led.distance_m
        col, row = cx + f * led.x_m, cy + f * led.y_m
        radius = f * led.diameter_m / 2
        if not (0 <= col <= w - 1 and 0 <= row <= h - 1):
            raise InputError(f"LED {led.label!r} falls outside the {w} x {h} image")
        rs, cs, cov = _disc_coverage((h, w), col, row, radius)
        led_layer[:, rs, cs] += resp[:, None, None] * cov[None]  # for the halo only
        spots.append((resp, _led_spot((h, w), col, row, radius, cam.psf_sigma_px)))
        truth["leds"].append({"label": led.label, "col": float(col), "row": float(row),
                              "radius_px": float(radius), "distance_m": led.distance_m,
                              "peak_nm": led.peak_nm, "fwhm_nm": led.fwhm_nm, "radiance": led.radiance})
    sig = cam.psf_sigma_px
    raw = np.stack([gaussian_filter(ch, sig) for ch in raw])  # the extended scene
    for resp, (rs, cs, spot) in spots:  # LEDs: blurred before pixel integration
        raw[:, rs, cs] += resp[:, None, None] * spot[None]
    if cam.halo_fraction > 0 and scene.leds:
        raw += cam.halo_fraction * np.stack([gaussian_filter(ch, cam.halo_sigma_px) for ch in led_layer])

    m = np.asarray(cam.crosstalk, float)
    raw = np.einsum("ij,jhw->ihw", m, raw)
    gains = np.ones(3)
    if cam.white_balance == "auto":
        grey = m @ white
        gains = grey[1] / grey
    raw *= gains[:, None, None]
    ex = exposure
    if ex is None:
        e = cam.exposure
        ex = float(np.clip(e["target"] / max(raw[1].mean(), 1e-12), e["min"], e["max"]))
    sigv = ex * raw
    nz = cam.noise
    gain_factor = max(1.0, ex / cam.exposure.get("shutter_max", np.inf)) ** nz.get("gain_exponent", 0.5)
    sd = gain_factor * np.sqrt(nz["read"] ** 2 + nz["shot"] * np.clip(sigv, 0, None))
    sigv = sigv + rng.normal(0.0, 1.0, sigv.shape) * sd
    k = cam.knee
    over = sigv > k
    sigv = np.where(over, k + (1 - k) * (1 - np.exp(-(np.maximum(sigv, k) - k) / (1 - k))), sigv)
    import colour

    enc = colour.cctf_encoding(np.clip(sigv, 0.0, 1.0), function="sRGB")
    out = cam.black_level + (cam.white_level - cam.black_level) * enc
    if cam.video_noise_dn > 0:  # after the clip: a saturated LED still flickers by a few levels
        out = out + rng.normal(0.0, cam.video_noise_dn, out.shape)
    image = np.clip(np.round(out), 0, 255).astype(np.uint8).transpose(1, 2, 0)
    truth["exposure"] = ex
    truth["gain_factor"] = gain_factor
    return np.ascontiguousarray(image), truth


#: The study's Experiment 2 positions: (image, distance_m, lighting); 0006/0007 show the red folder.
EXPERIMENT2 = [("0000", 0.15, "room"), ("0001", 0.53, "room"), ("0002", 1.15, "room"),
               ("0003", 1.15, "dark"), ("0004", 2.30, "room"), ("0005", 2.30, "dark")]
FOLDER_IMAGES = [("0006", 0.15, "room"), ("0007", 1.00, "room")]


def experiment2_scenes(seed: int = 0, led_separation_m: float = 0.1) -> list[tuple[str, LEDScene]]:
    """The Experiment-2 set: two LEDs 0.1 m apart (top, bottom) at each position; two folder shots.

    LED positions get a random subpixel jitter (seeded) so that centroid tests are not on a grid.
    """
    rng = np.random.default_rng(seed)
    out = []
    for name, d, light in EXPERIMENT2:
        x = rng.uniform(-0.01, 0.01) * d
        y = rng.uniform(-0.01, 0.01) * d
        leds = [LED(x, y - led_separation_m / 2, d, "top"), LED(x, y + led_separation_m / 2, d, "bottom")]
        out.append((name, LEDScene(leds=leds, lighting=light)))
    for name, d, light in FOLDER_IMAGES:
        out.append((name, LEDScene(samples=[Sample(0.0, 0.0, d, width_m=min(0.21, 0.35 * d),
                                                   height_m=min(0.297, 0.25 * d))], lighting=light)))
    return out


def _roi(col: float, row: float, radius: float, shape) -> list[int]:
    """A square ROI over the LED's bright core, at least 3 x 3 pixels, inside the image."""
    half = max(1, int(round(0.7 * radius)))
    h, w = shape
    x0, y0 = int(round(col)) - half, int(round(row)) - half
    x0, y0 = min(max(0, x0), w - (2 * half + 1)), min(max(0, y0), h - (2 * half + 1))
    return [x0, y0, 2 * half + 1, 2 * half + 1]


def write_experiment2(out_dir: str | Path, camera: str = "eyecam", seed: int = 0, force: bool = False) -> dict:
    """Render the Experiment-2 set and write images, ``manifest.csv`` and ``truth.json``.

    Returns
    -------
    dict
        The truth (also written), with ``images`` (file names) and ``manifest`` path.
    """
    from camchar.colour.images import write_image
    from camchar.colour.manifest import Region, write_manifest
    from camchar.io.atomic import atomic_write_json, check_writable

    cam = camera_preset(camera)
    out_dir = Path(out_dir)
    check_writable(out_dir / "manifest.csv", force)
    regions, truth = [], {"schema": "camchar.led-scene-truth/1", "camera": cam.to_dict(), "seed": seed, "images": []}
    dist = {n: d for n, d, _ in EXPERIMENT2 + FOLDER_IMAGES}
    for i, (name, scene) in enumerate(experiment2_scenes(seed)):
        img, t = render_led_scene(scene, cam, seed=seed * 1000 + i)
        fname = f"{camera}-{name}.png"
        write_image(out_dir / fname, img)
        t["image"] = fname
        truth["images"].append(t)
        for led in t["leds"]:
            x, y, w, h = _roi(led["col"], led["row"], led["radius_px"], img.shape[:2])
            regions.append(Region(fname, camera, dist[name], scene.lighting, led["label"], x, y, w, h, "led"))
        for s in t["samples"]:
            x, y, w, h = s["rect"]
            mx, my = w // 4, h // 4   # the middle half of the sample, away from its edges
            regions.append(Region(fname, camera, dist[name], scene.lighting, s["label"],
                                  x + mx, y + my, max(1, w - 2 * mx), max(1, h - 2 * my), "sample"))
    write_manifest(out_dir / "manifest.csv", regions, comments=[
        f"camchar synthetic Experiment 2, camera preset {camera!r}, seed {seed}",
        "LED ROIs are squares over each LED's core; samples use the middle half of the folder"], force=True)
    atomic_write_json(out_dir / "truth.json", truth)
    truth["manifest"] = str(out_dir / "manifest.csv")
    return truth
