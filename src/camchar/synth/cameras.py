"""Camera presets for synthetic images, read from ``synth/data/cameras.yaml``.

The ``eyecam`` preset is the Eyecam micro-camera of the original study: 768 x 576 pixels,
3.66 mm lens and a 92-degree field angle, **taken as the diagonal field of view** (the
angle between the rays through the outer corners of opposite corner pixels), with strong
barrel distortion that stays monotonic over the whole image. Its focal length in pixels is
solved from the field angle.

References
----------
- Cranfield MSc study (2008), Eyecam datasheet: 3.66 mm board lens, 92 degree field angle.
- OpenCV, "Camera Calibration and 3D Reconstruction" (calib3d): distortion models.

Examples
--------
>>> cam = preset_camera("eyecam")
>>> cam.image_size
(768, 576)
>>> round(cam.field_of_view_deg()["diagonal"], 3)
92.0
>>> sorted(CAMERA_PRESETS)
['eyecam', 'eyecam-fisheye', 'fisheye150', 'fisheye185', 'stereographic', 'webcam', 'wide']

The lenses outside the pinhole family (``fisheye150``, ``fisheye185``, ``stereographic``,
``eyecam-fisheye``, :class:`camchar.synth.lenses.RadialLens`) have the field the data file
states:

>>> {n: round(preset_camera(n).field_of_view_deg()["diagonal"], 6)
...  for n in ("fisheye150", "fisheye185", "stereographic", "eyecam-fisheye")}
{'fisheye150': 150.0, 'fisheye185': 185.0, 'stereographic': 160.0, 'eyecam-fisheye': 92.0}
"""

from __future__ import annotations

import functools
from importlib import resources

import numpy as np
import yaml
from scipy.optimize import brentq

from camchar.calib import MODELS, CameraModel
from camchar.errors import InputError

__all__ = ["CAMERA_PRESETS", "preset_camera", "radial_mapping", "is_radially_monotonic"]


@functools.cache
def _presets() -> dict:
    text = resources.files("camchar.synth").joinpath("data/cameras.yaml").read_text(encoding="utf-8")
    return yaml.safe_load(text)


class _Names:
    """Lazy view of the preset names (reads the data file on first use)."""

    def __iter__(self):
        return iter(_presets())

    def __contains__(self, name):
        return name in _presets()

    def __len__(self):
        return len(_presets())

    def __repr__(self):
        return repr(sorted(_presets()))


#: Names of the built-in presets (``--camera``).
CAMERA_PRESETS = _Names()


def _build(spec: dict, f: float) -> CameraModel:
    cls = MODELS[spec["model"]]
    w, h = spec["image_size"]
    values = {"fx": spec.get("fx", f), "fy": spec.get("fy", f),
              "cx": spec.get("cx", (w - 1) / 2), "cy": spec.get("cy", (h - 1) / 2)}
    params = [float(values.get(n, spec.get(n, 0.0))) for n in cls.param_names]
    meta = {"preset": spec.get("name", ""), "description": spec.get("description", "")}
    return cls.from_vector((w, h), params, meta=meta)


def _build_radial(spec: dict) -> CameraModel:
    """A :class:`~camchar.synth.lenses.RadialLens` preset, its focal length in closed form."""
    from camchar.synth.lenses import PROJECTIONS, RadialLens

    w, h = spec["image_size"]
    proj = PROJECTIONS[spec["projection"]]
    k = tuple(float(spec.get(n, 0.0)) for n in ("k1", "k2", "k3", "k4")[: proj.n_coeffs])
    cx, cy = float(spec.get("cx", (w - 1) / 2)), float(spec.get("cy", (h - 1) / 2))
    if "diagonal_fov_deg" in spec:  # corner pixel's outer edge at half the diagonal field
        f = float(np.hypot(cx + 0.5, cy + 0.5) / proj.forward(np.radians(float(spec["diagonal_fov_deg"])) / 2, k))
    elif "image_circle_diameter_px" in spec:
        f = (float(spec["image_circle_diameter_px"]) / 2
             / float(proj.forward(np.radians(float(spec["field_deg"])) / 2, k)))
    else:
        f = float(spec["fx"])
    meta = {"preset": spec.get("name", ""), "description": spec.get("description", "")}
    for key in ("diagonal_fov_deg", "pose_aim"):
        if key in spec:
            meta[key] = spec[key]
    return RadialLens((w, h), spec["projection"], float(spec.get("fx", f)), float(spec.get("fy", f)), cx, cy, k=k,
                      field_deg=spec.get("field_deg"), meta=meta)


#: Preset builders by model name (default: the OpenCV-style models, focal length by root finding).
_BUILDERS = {"radial-lens": _build_radial}


def preset_camera(name: str) -> CameraModel:
    """The camera model of a built-in preset.

    Parameters
    ----------
    name : str
        One of :data:`CAMERA_PRESETS` (``"eyecam"``, ``"webcam"``, ``"wide"``, ``"fisheye150"``,
        ``"fisheye185"``, ``"stereographic"``, ``"eyecam-fisheye"``).

    Returns
    -------
    camera : CameraModel
        For presets given by ``diagonal_fov_deg`` the focal length (``fx = fy``) is solved so
        that :meth:`CameraModel.field_of_view_deg` ``["diagonal"]`` equals it.

    References
    ----------
    - Cranfield MSc study (2008), Eyecam datasheet (3.66 mm lens, 92 degree field angle).

    Examples
    --------
    >>> cam = preset_camera("webcam")
    >>> cam.param("fx"), cam.param("cx")
    (600.0, 319.5)
    """
    presets = _presets()
    if name not in presets:
        raise InputError(f"unknown camera preset {name!r}; known: {', '.join(sorted(presets))}")
    spec = dict(presets[name], name=name)
    if spec["model"] in _BUILDERS:
        return _BUILDERS[spec["model"]](spec)
    if "diagonal_fov_deg" not in spec:
        return _build(spec, 0.0)
    target = float(spec["diagonal_fov_deg"])
    w, h = spec["image_size"]

    def excess(f):
        return _build(spec, f).field_of_view_deg()["diagonal"] - target

    # FOV falls as f grows; bracket between a very short and a very long focal length.
    f = brentq(excess, 0.05 * max(w, h), 20.0 * max(w, h), xtol=1e-9)
    cam = _build(spec, f)
    cam.meta["diagonal_fov_deg"] = target
    return cam


def radial_mapping(camera: CameraModel, n: int = 2000) -> tuple[np.ndarray, np.ndarray]:
    """Image radius (px) against off-axis angle (rad) along the image diagonal.

    Parameters
    ----------
    camera : CameraModel
    n : int
        Samples from the image centre to the corner (to the image circle when the camera has
        one, ``image_circle_px``, that ends before the corner).

    Returns
    -------
    theta_rad : (n,) ndarray
        Angle of each pixel's ray to the optical axis.
    radius_px : (n,) ndarray
        Distance of the pixel from the image centre.

    Examples
    --------
    >>> th, r = radial_mapping(preset_camera("eyecam"), 5)
    >>> round(float(np.degrees(th[-1])), 2)
    46.0
    """
    w, h = camera.image_size
    c = np.array([(w - 1) / 2, (h - 1) / 2])
    corner = np.array([-0.5, -0.5])
    circle = getattr(camera, "image_circle_px", lambda: None)()
    if circle is not None and circle < np.linalg.norm(corner - c):
        corner = c + (corner - c) * (circle * (1 - 1e-9) / np.linalg.norm(corner - c))
    t = np.linspace(0.0, 1.0, n)
    px = c + t[:, None] * (corner - c)
    rays = camera.unproject(px)
    theta = np.arccos(np.clip(rays[:, 2], -1, 1))
    return theta, np.linalg.norm(px - c, axis=1)


def is_radially_monotonic(camera: CameraModel, n: int = 2000) -> bool:
    """True when every pixel out to the image corner (or circle) unprojects and angle grows with radius.

    Examples
    --------
    >>> is_radially_monotonic(preset_camera("eyecam"))
    True
    """
    theta, _ = radial_mapping(camera, n)
    return bool(np.all(np.isfinite(theta)) and np.all(np.diff(theta) > 0))
