"""Finding LEDs: bright compact blobs with subpixel intensity-weighted centroids.

Two entry points share one blob measurer:

* :func:`find_leds` -- no prior knowledge: threshold brightness halfway between the
  image's median (the background) and its maximum, keep compact connected components
  (scikit-image ``label`` / ``regionprops``) of plausible size;
* :func:`detect_leds` -- apply a :class:`Detector` (a feature, a threshold and a size range,
  normally chosen per camera by :mod:`camchar.colour.separability`).

A blob's centre is the centroid of ``max(brightness - background, 0)`` over a disc two
pixels wider than the component, re-centred on the estimate three times: the faint skirt
of the PSF (cut off by any threshold) still counts, the window is symmetric about the LED
(the thresholded edge follows the noise), and a saturated, flat-topped core stays centred.
For components of 5 pixels or more the centre is then refined to the area centroid of the
half-level iso-contour (linear interpolation between pixels, ``skimage.measure.find_contours``):
a saturated LED is a sampled top-hat whose pixel centroid aliases by up to ~0.15 px, while
its interpolated edge does not. A clipped blob (a flat top of 6 pixels or more within 3 % of
its peak) is finally refined by :func:`camchar.colour.radial.radial_profile_centre`: the
centre about which the window is best described by a free radial profile, which holds for
any tone curve and any amount of clipping (a face-on LED is rotationally symmetric; the knee,
gamma and the clip act on pixel values only). It halves the error of large clipped LEDs
(consumer preset at 0.15 m: max 0.074 -> 0.034 px). On the synthetic Experiment-2 scenes
(``camchar.synth.led_scene``, which blurs each LED before pixel integration as optics do) the
largest error against the true position is 0.03 px (Eyecam, down to 0.4 px LED radius) and
0.09 px (consumer); ``benchmarks/bench_colour.py`` prints it beside OpenCV's centroids.
Pixel convention: ``(col, row)``
with the centre of the top-left pixel at (0, 0).

The detector file (``camchar.colour-detector/1``, JSON)::

    {"schema": "camchar.colour-detector/1", "camera": "eyecam",
     "feature": "brightness", "direction": ">", "threshold": 0.62,
     "min_area_px": 2, "max_area_px": 5000, "max_eccentricity": 0.95,
     "evidence": {"auc": 1.0, "dprime": 9.1, "tpr": 1.0, "fpr": 0.0, ...}}

Feature values are on RGB scaled to [0, 1] by the white level (see
:mod:`camchar.colour.features`).

References
----------
- van der Walt, S. et al. (2014). scikit-image: image processing in Python. PeerJ 2:e453
  (``skimage.measure.label``, ``regionprops``, ``find_contours``).
- Parthasarathy, R. (2012). Rapid, accurate particle tracking by calculation of radial
  symmetry centers. Nature Methods 9, 724-726 (the radial-symmetry centre; see
  :mod:`camchar.colour.radial` for the profile fit used on clipped blobs).

Examples
--------
>>> import numpy as np
>>> img = np.full((20, 20, 3), 40, np.uint8)
>>> img[9:12, 5:8] = 250
>>> [(round(b.col, 2), round(b.row, 2), b.area_px) for b in find_leds(img)]
[(6.0, 10.0, 9)]
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from camchar.colour.features import FEATURES, feature_map, scaled_rgb
from camchar.errors import InputError
from camchar.io.jsonfile import read_json
from camchar.registry import method_name

__all__ = ["Blob", "Detector", "find_leds", "detect_leds", "measure_blobs", "load_detector", "save_detector",
           "DETECTOR_SCHEMA", "blob_rect"]

DETECTOR_SCHEMA = "camchar.colour-detector/1"


@dataclass(frozen=True)
class Blob:
    """One LED candidate: subpixel centre, size and brightness."""

    col: float
    row: float
    area_px: int
    diameter_px: float
    eccentricity: float
    peak: float
    bbox: tuple  # (x, y, w, h) of the thresholded component

    def to_dict(self) -> dict:
        d = asdict(self)
        d["bbox"] = list(self.bbox)
        return d


@dataclass
class Detector:
    """A per-camera LED detection rule: ``feature direction threshold`` plus a size filter."""

    feature: str
    threshold: float
    direction: str = ">"
    camera: str = ""
    min_area_px: int = 1
    max_area_px: int = 5000
    max_eccentricity: float = 0.97
    evidence: dict = field(default_factory=dict)

    def __post_init__(self):
        self.feature = method_name(FEATURES, self.feature, "feature")
        if self.direction not in (">", "<"):
            raise InputError(f"direction must be '>' or '<', got {self.direction!r}")

    def mask(self, image: np.ndarray) -> np.ndarray:
        v = feature_map(image, self.feature)
        return v > self.threshold if self.direction == ">" else v < self.threshold

    def to_dict(self) -> dict:
        return {"schema": DETECTOR_SCHEMA, **asdict(self)}

    @classmethod
    def from_dict(cls, d: dict, source=None) -> "Detector":
        if not isinstance(d, dict) or d.get("schema") != DETECTOR_SCHEMA:
            raise InputError(f"not a camchar detector file (schema {DETECTOR_SCHEMA!r} expected)", source)
        try:
            return cls(**{k: d[k] for k in ("feature", "threshold") },
                       **{k: d[k] for k in ("direction", "camera", "min_area_px", "max_area_px",
                                            "max_eccentricity", "evidence") if k in d})
        except KeyError as e:
            raise InputError(f"detector lacks {e.args[0]!r}", source) from None
        except TypeError as e:
            raise InputError(f"bad detector field: {e}", source) from None


def save_detector(path: str | Path, det: Detector, force: bool = False) -> Path:
    """Write a detector file atomically."""
    from camchar.io.atomic import atomic_write_json

    return atomic_write_json(path, det.to_dict(), force=force)


def load_detector(path: str | Path) -> Detector:
    """Read a detector file (errors name the file)."""
    path = Path(path)
    d = read_json(path)
    return Detector.from_dict(d, path)


def measure_blobs(image: np.ndarray, mask: np.ndarray, min_area_px: int = 1, max_area_px: int = 5000,
                  max_eccentricity: float = 0.97, grow_px: int = 2,
                  skirt_px: float = 3.0) -> list[Blob]:
    """Blobs of ``mask`` in ``image`` with brightness-weighted subpixel centroids.

    Parameters
    ----------
    image : (M, N[, 3]) ndarray
    mask : (M, N) bool ndarray
        Candidate pixels.
    min_area_px, max_area_px : int
        Size filter on the thresholded component.
    max_eccentricity : float
        Shape filter: reject elongated components (LEDs are round).
    grow_px : int
        Margin (pixels) of the disc centroid window beyond the component's equivalent radius.
    skirt_px : float
        Margin (pixels) of the radial-profile window of clipped blobs beyond the component's
        equivalent radius: the unclipped skirt that carries the subpixel information.

    Returns
    -------
    list of Blob
        Sorted by row, then column.
    """
    from skimage.measure import label, regionprops

    bright = scaled_rgb(image).mean(axis=2)
    mask = np.asarray(mask, bool)
    if mask.shape != bright.shape:
        raise InputError(f"mask shape {mask.shape} differs from image shape {bright.shape}")
    bg = float(np.median(bright[~mask])) if (~mask).any() else 0.0
    lab = label(mask, connectivity=2)
    out = []
    h, w = bright.shape
    for p in regionprops(lab):
        if not (min_area_px <= p.area <= max_area_px):
            continue
        ecc = float(p.eccentricity) if p.area > 2 else 0.0
        if ecc > max_eccentricity:
            continue
        r0, c0, r1, c1 = p.bbox
        radius = np.sqrt(p.area / np.pi) + grow_px + 0.5
        R0, C0 = max(0, int(np.floor(r0 - radius))), max(0, int(np.floor(c0 - radius)))
        R1, C1 = min(h, int(np.ceil(r1 + radius))), min(w, int(np.ceil(c1 + radius)))
        comp = lab[R0:R1, C0:C1] == p.label
        free = (lab[R0:R1, C0:C1] == 0) | comp      # other components stay out of the window
        wimg = np.clip(bright[R0:R1, C0:C1] - bg, 0, None) * free
        rr, cc = np.mgrid[R0:R1, C0:C1]
        cy, cx = p.centroid
        tot = 0.0
        # A disc window re-centred on the estimate: symmetric about the LED, unlike the
        # thresholded component whose edge follows the noise.
        for _ in range(3):
            wts = wimg * (((rr - cy) ** 2 + (cc - cx) ** 2) <= radius**2)
            tot = wts.sum()
            if tot <= 0:
                break
            cy, cx = (wts * rr).sum() / tot, (wts * cc).sum() / tot
        if tot <= 0:
            continue
        peak = float(bright[R0:R1, C0:C1][comp].max())
        ccen = _contour_centroid(np.where(free, bright[R0:R1, C0:C1], bg), bg + 0.5 * (peak - bg))
        if ccen is not None and p.area >= 5 and np.hypot(ccen[0] + R0 - cy, ccen[1] + C0 - cx) < 1.0:
            cy, cx = ccen[0] + R0, ccen[1] + C0
        if _is_clipped(bright[R0:R1, C0:C1][comp], bg):
            cy, cx = _clipped_centre(bright, lab, p.label, (cy, cx), np.sqrt(p.area / np.pi) + skirt_px)
        out.append(Blob(col=float(cx), row=float(cy),
                        area_px=int(p.area), diameter_px=float(p.equivalent_diameter_area),
                        eccentricity=ecc, peak=float(bright[R0:R1, C0:C1][comp].max()),
                        bbox=(int(c0), int(r0), int(c1 - c0), int(r1 - r0))))
    return sorted(out, key=lambda b: (b.row, b.col))


def _is_clipped(values: np.ndarray, bg: float, tol: float = 0.03, min_px: int = 6) -> bool:
    """A flat top: at least ``min_px`` pixels within ``tol`` of the peak (relative to background)."""
    peak = float(values.max())
    return int((values >= peak - tol * (peak - bg)).sum()) >= min_px


def _clipped_centre(bright: np.ndarray, lab: np.ndarray, label: int, start_rc, radius_px: float):
    """Radial-profile fit (:mod:`camchar.colour.radial`) over a disc window around ``start_rc``."""
    from camchar.colour.radial import radial_profile_centre

    h, w = bright.shape
    m = int(np.ceil(radius_px)) + 2
    r0, c0 = max(0, int(start_rc[0]) - m), max(0, int(start_rc[1]) - m)
    r1, c1 = min(h, int(start_rc[0]) + m + 1), min(w, int(start_rc[1]) + m + 1)
    sub = lab[r0:r1, c0:c1]
    row, col = radial_profile_centre(bright[r0:r1, c0:c1], (start_rc[0] - r0, start_rc[1] - c0), radius_px,
                                     valid=(sub == 0) | (sub == label))
    return row + r0, col + c0


def _contour_centroid(win: np.ndarray, level: float):
    """Area centroid (row, col) of the largest closed iso-contour of ``win`` at ``level``."""
    from skimage.measure import find_contours

    padded = np.pad(win, 1, mode="constant", constant_values=min(float(win.min()), level - 1.0))
    best, best_area = None, 0.0
    for c in find_contours(padded, level):
        if len(c) < 4 or not np.allclose(c[0], c[-1]):
            continue
        y, x = c[:, 0] - 1.0, c[:, 1] - 1.0
        cross = x[:-1] * y[1:] - x[1:] * y[:-1]
        a = cross.sum() / 2.0
        if abs(a) > best_area:
            best_area = abs(a)
            best = ((((y[:-1] + y[1:]) * cross).sum() / (6 * a)), (((x[:-1] + x[1:]) * cross).sum() / (6 * a)))
    return best


def find_leds(image: np.ndarray, min_area_px: int = 3, max_area_px: int = 5000, level: float = 0.5,
              max_eccentricity: float = 0.97, min_contrast: float = 0.12) -> list[Blob]:
    """Bright compact blobs: brightness above ``median + level * (max - median)``.

    Parameters
    ----------
    image : (M, N[, 3]) ndarray of uint8 or uint16
    min_area_px, max_area_px : int
        Size filter.
    level : float
        Where between background (median) and the brightest pixel the threshold lies.
    min_contrast : float
        No LED unless the brightest pixel exceeds the median by this much (brightness scaled
        to [0, 1]); a textured wall alone reaches about 0.07.

    Returns
    -------
    list of Blob
    """
    bright = scaled_rgb(image).mean(axis=2)
    med, mx = float(np.median(bright)), float(bright.max())
    if mx - med < min_contrast:  # nothing stands out from the background
        return []
    return measure_blobs(image, bright > med + level * (mx - med), min_area_px, max_area_px, max_eccentricity)


def detect_leds(image: np.ndarray, detector: Detector) -> list[Blob]:
    """Apply a per-camera :class:`Detector` to an image."""
    return measure_blobs(image, detector.mask(image), detector.min_area_px, detector.max_area_px,
                         detector.max_eccentricity)


def blob_rect(blob: Blob, shape, min_half: int = 1) -> tuple[int, int, int, int]:
    """A square ROI over a blob's core (about 0.7 x its radius), inside an image of ``shape``."""
    half = max(min_half, int(round(0.35 * blob.diameter_px)))
    h, w = shape[:2]
    size = min(2 * half + 1, w, h)
    x = min(max(0, int(round(blob.col)) - half), w - size)
    y = min(max(0, int(round(blob.row)) - half), h - size)
    return (x, y, size, size)
