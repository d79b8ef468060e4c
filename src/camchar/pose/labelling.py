"""Automatic marker finding and labelling: LED blobs in an image -> labelled marker pixels.

The LEDs are found by :func:`camchar.colour.blobs.find_leds` (brightness and shape: the Eyecams
record a red LED as nearly white: the study's Experiment 2). Blobs are then given marker
labels in one of two ways (:data:`LABELLING_METHODS`; the CLI's ``clockwise`` and ``solve``
name them too, see :func:`camchar.registry.method_name`):

* ``"Clockwise"`` - the study's convention: labels in geometry order go clockwise from
  12 o'clock as seen in the image (A top of fin, B starboard wing tip, C bottom of fin,
  D port wing tip for the Piper Cub seen from behind);
* ``"Solve"`` - every assignment of markers to the brightest blobs is fitted
  (:func:`camchar.pose.fit_pose`) and the one with the smallest chi-square kept; an assignment
  that fits about as well is reported.

References
----------
- Cranfield University MSc thesis (2008, College of Aeronautics): machine vision for a
  follower UAV; Experiment 2 (LED colour response) and Experiment 3 (LED markers on a Piper
  Cub model, labelled clockwise from 12 o'clock as seen from behind).

Examples
--------
>>> import numpy as np
>>> px = np.array([[498.0, 230.0], [416.0, 210.0], [332.0, 238.0], [416.0, 236.0]])
>>> label_clockwise(px, ["A", "B", "C", "D"])[0]
['B', 'A', 'D', 'C']
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np

from camchar.calib.model import CameraModel
from camchar.errors import InputError
from camchar.pose.observations import Geometry, Observation
from camchar.registry import dispatch

__all__ = ["label_clockwise", "label_by_fit", "LABELLING_METHODS", "observation_from_image", "IMAGE_SUFFIXES"]

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")


def label_clockwise(pixels: np.ndarray, labels: list[str]) -> tuple[list[str], np.ndarray]:
    """Labels for ``pixels`` (K, 2), K == len(labels), clockwise from 12 o'clock in the image."""
    px = np.asarray(pixels, dtype=float)
    if px.shape[0] != len(labels):
        raise InputError(f"clockwise labelling needs exactly {len(labels)} blobs, found {px.shape[0]}")
    c = px.mean(axis=0)
    ang = np.arctan2(px[:, 0] - c[0], -(px[:, 1] - c[1]))  # 0 at 12 o'clock, growing clockwise
    first = int(np.argmin(np.abs(ang)))  # the blob nearest 12 o'clock, on either side
    order = np.argsort(np.mod(ang - ang[first], 2 * np.pi))
    out = [""] * len(labels)
    for rank, k in enumerate(order):
        out[k] = labels[rank]
    return out, px


def label_by_fit(model: CameraModel, geometry: Geometry, pixels: np.ndarray, sigma_rad: float = 0.004,
                 max_blobs: int | None = None) -> tuple[list[str], np.ndarray, dict]:
    """Assign geometry labels to blob pixels by fitting every assignment; returns labels, pixels, info."""
    from camchar.pose.fit import fit_pose, pose_starts

    labels = list(geometry.xyz)
    xyz = np.array([geometry.xyz[k] for k in labels])
    px = np.asarray(pixels, dtype=float)
    m = len(labels)
    if px.shape[0] < min(m, 3):
        raise InputError(f"found {px.shape[0]} LED blob(s); need at least {min(m, 3)}")
    k = min(px.shape[0], max_blobs or m)
    px = px[:k]
    n_use = min(m, k)
    fits = []
    for chosen in itertools.combinations(range(m), n_use):
        for perm in itertools.permutations(range(k), n_use):
            mk, pk = xyz[list(chosen)], px[list(perm)]
            quick = [st for st in pose_starts(model, mk, pk) if st[0].startswith("pnp") or st[0] == "behind"]
            try:
                r = fit_pose(model, mk, pk, sigma_rad=sigma_rad, starts=quick)
            except InputError:
                continue
            fits.append((r.chi2, abs(r.value("roll")), chosen, perm))
    if not fits:
        raise InputError("no assignment of markers to blobs gives a pose")
    fits.sort(key=lambda t: t[0])
    # A nearly symmetric layout (the Piper Cub's) also fits with labels rotated by 180 degrees
    # and the camera rolled over: among assignments that fit as well, prefer an upright camera.
    close = [f for f in fits if f[0] - fits[0][0] < 1.0]
    chi2, roll, chosen, perm = min(close, key=lambda f: (f[1] > np.pi / 2, f[0]))
    info = {"chi2": chi2, "n_assignments": len(fits)}
    if len(close) > 1:
        others = [f for f in close if f[2:] != (chosen, perm)]
        info["ambiguous"] = (
            f"{len(others)} other assignment(s) fit about as well (chi2 {others[0][0]:.3g} vs {chi2:.3g}); "
            "kept the one with the camera upright (|roll| < 90 deg)"
        )
    return [labels[i] for i in chosen], px[list(perm)], info


def _label_clockwise_blobs(model: CameraModel, geometry: Geometry, pixels: np.ndarray,
                           sigma_rad: float) -> tuple[list[str], np.ndarray, dict]:
    """:func:`label_clockwise` on the brightest ``len(geometry.xyz)`` blobs, as a labelling method."""
    labels = list(geometry.xyz)
    if pixels.shape[0] < len(labels):
        raise InputError(f"found {pixels.shape[0]} LED blob(s), the geometry has {len(labels)}")
    out, px = label_clockwise(pixels[: len(labels)], labels)
    return out, px, {}


#: Labelling methods: name -> function(model, geometry, pixels (K, 2), sigma_rad) -> (labels, pixels, info).
LABELLING_METHODS = {"Solve": label_by_fit, "Clockwise": _label_clockwise_blobs}


def observation_from_image(path, model: CameraModel, geometry: Geometry, method: str = "Solve",
                           sigma_rad: float = 0.004) -> tuple[Observation, dict]:
    """Find the LEDs in one image and label them (see module docstring).

    The image is read by :func:`camchar.detect.image.read_image` (its header checked against
    the pixel limit before it is decoded): one it refuses raises :class:`InputError` naming it."""
    import cv2

    from camchar.colour.blobs import find_leds
    from camchar.detect.image import read_image

    label = dispatch(LABELLING_METHODS, method, "labelling")
    img, reason = read_image(path, flags=cv2.IMREAD_COLOR)  # the header checked before decoding
    if img is None:
        raise InputError(reason, path)
    img = img[:, :, ::-1]  # OpenCV reads BGR
    h, w = img.shape[:2]
    if (w, h) != tuple(model.image_size):
        raise InputError(f"image is {w} x {h}, the calibration is for {model.image_size[0]} x {model.image_size[1]}",
                         path)
    blobs = sorted(find_leds(img), key=lambda b: -(b.peak * b.area_px))
    px = np.array([[b.col, b.row] for b in blobs], dtype=float).reshape(-1, 2)
    try:
        labels, px, info = label(model, geometry, px, sigma_rad)
    except InputError as e:
        raise InputError(e.message, path) from None
    info["n_blobs"] = len(blobs)
    obs = Observation(Path(path).stem, labels, np.array([geometry.xyz[k] for k in labels]), px, str(path), [])
    return obs, info
