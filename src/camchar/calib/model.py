"""The camera-model interface every camchar lens model implements.

SYNOPSIS
--------
>>> import numpy as np
>>> from camchar.calib import PinholeBrown, model_from_dict
>>> cam = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=319.5, cy=239.5, k1=-0.1)
>>> px = cam.project(np.array([[0.1, -0.05, 1.0]]))
>>> bool(np.allclose(cam.unproject(px) * np.linalg.norm([0.1, -0.05, 1.0]), [[0.1, -0.05, 1.0]]))
True
>>> model_from_dict(cam.to_dict()) == cam
True

Conventions
-----------
* Camera frame: x right, y down, z forward (OpenCV's); points are ``(..., 3)`` arrays in metres.
* Pixels: ``(..., 2)`` arrays of ``(col, row)``; the centre of the top-left pixel is (0, 0).
* ``image_size`` is ``(width, height)`` in pixels.
* A model is an immutable value: ``with_params`` returns a new one. Parameters are a flat
  vector with names (``param_names``) so fits, covariances and reports share one order.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np

from camchar.errors import InputError

__all__ = ["CameraModel", "MODELS", "register_model", "model_from_dict"]

#: Registry of lens models: name -> class.  Adding a model is adding an entry.
MODELS: dict[str, type["CameraModel"]] = {}


def register_model(cls: type["CameraModel"]) -> type["CameraModel"]:
    """Class decorator adding ``cls`` to :data:`MODELS` under ``cls.name``."""
    old = MODELS.get(cls.name)
    if old is not None and old.__qualname__ != cls.__qualname__:
        raise ValueError(f"lens model name {cls.name!r} registered twice")
    MODELS[cls.name] = cls
    return cls


class CameraModel(ABC):
    """A central camera: every pixel sees along one ray through one centre.

    Subclasses define ``name``, ``param_names``, ``_project`` and (optionally) faster
    ``unproject`` or analytic Jacobians.
    """

    name: ClassVar[str] = "abstract"
    param_names: ClassVar[tuple[str, ...]] = ()
    #: The residual a fit of this model minimises: ``"pixel"`` (reprojection error in pixels)
    #: or ``"angle"`` (ray angles, for models that map pixels to angles, Mfitvid's).
    residual_kind: ClassVar[str] = "pixel"

    def __init__(self, image_size: tuple[int, int], params: np.ndarray, meta: dict | None = None):
        w, h = (int(v) for v in image_size)
        if w <= 0 or h <= 0:
            raise InputError(f"image size must be positive, got {image_size}")
        self.image_size = (w, h)
        p = np.asarray(params, dtype=float).reshape(-1)
        if p.size != len(self.param_names):
            raise InputError(
                f"{self.name} takes {len(self.param_names)} parameters "
                f"({', '.join(self.param_names)}), got {p.size}"
            )
        if not np.all(np.isfinite(p)):
            raise InputError(f"{self.name} parameters must be finite, got {p.tolist()}")
        self._p = p
        self._p.setflags(write=False)
        self.meta = dict(meta or {})

    # --- parameters -------------------------------------------------------------------
    @property
    def params(self) -> np.ndarray:
        """Flat parameter vector in the order of ``param_names`` (read-only)."""
        return self._p

    def param(self, name: str) -> float:
        """One parameter by name."""
        return float(self._p[self.param_names.index(name)])

    def with_params(self, params: np.ndarray) -> "CameraModel":
        """A copy of this model with another parameter vector."""
        new = object.__new__(type(self))
        new.__dict__.update(self.__dict__)
        p = np.array(params, dtype=float).reshape(-1)
        if p.size != self._p.size:
            raise InputError(f"{self.name}: expected {self._p.size} parameters, got {p.size}")
        p.setflags(write=False)
        new._p = p
        new.meta = dict(self.meta)
        return new

    # --- geometry ---------------------------------------------------------------------
    @abstractmethod
    def _project(self, points_cam: np.ndarray, params: np.ndarray) -> np.ndarray:
        """Project ``(N, 3)`` points with the given parameter vector to ``(N, 2)`` pixels."""

    def project(self, points_cam: np.ndarray) -> np.ndarray:
        """Project camera-frame points to pixels.

        Parameters
        ----------
        points_cam : (..., 3) array_like
            Points (or ray directions) in the camera frame.

        Returns
        -------
        pixels : (..., 2) ndarray
            ``(col, row)``; NaN where the point cannot be imaged (behind the camera or outside
            the model's domain).
        """
        pts = np.asarray(points_cam, dtype=float)
        if pts.shape[-1] != 3:
            raise InputError(f"points must have shape (..., 3), got {pts.shape}")
        out = self._project(pts.reshape(-1, 3), self._p)
        return out.reshape(pts.shape[:-1] + (2,))

    def unproject(self, pixels: np.ndarray) -> np.ndarray:
        """Unit rays ``(..., 3)`` for pixels ``(..., 2)``.

        The default inverts :meth:`project` by Gauss-Newton on the normalised image plane;
        subclasses with a closed-form inverse override it.
        """
        px = np.asarray(pixels, dtype=float)
        if px.shape[-1] != 2:
            raise InputError(f"pixels must have shape (..., 2), got {px.shape}")
        flat = px.reshape(-1, 2)
        rays = _invert_projection(self, flat)
        return rays.reshape(px.shape[:-1] + (3,))

    def project_jacobian(self, points_cam: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pixels and their Jacobians with respect to the points and the parameters.

        Returns
        -------
        pixels : (N, 2) ndarray
        d_points : (N, 2, 3) ndarray
        d_params : (N, 2, P) ndarray

        The default uses central differences; models override it with analytic forms.
        """
        pts = np.asarray(points_cam, dtype=float).reshape(-1, 3)
        px = self._project(pts, self._p)
        d_pts = np.empty((pts.shape[0], 2, 3))
        for j in range(3):
            h = 1e-6 * np.maximum(1.0, np.abs(pts[:, j]))
            a = pts.copy()
            b = pts.copy()
            a[:, j] += h
            b[:, j] -= h
            d_pts[:, :, j] = (self._project(a, self._p) - self._project(b, self._p)) / (2 * h)[:, None]
        d_par = np.empty((pts.shape[0], 2, self._p.size))
        for j in range(self._p.size):
            h = 1e-6 * max(1.0, abs(self._p[j]))
            a = self._p.copy()
            b = self._p.copy()
            a[j] += h
            b[j] -= h
            d_par[:, :, j] = (self._project(pts, a) - self._project(pts, b)) / (2 * h)
        return px, d_pts, d_par

    # --- summaries ----------------------------------------------------------------------
    def pixel_grid(self, step: int = 16) -> np.ndarray:
        """``(M, 2)`` pixel centres on a regular grid covering the whole image."""
        w, h = self.image_size
        cols = np.linspace(0, w - 1, max(2, w // step + 1))
        rows = np.linspace(0, h - 1, max(2, h // step + 1))
        cc, rr = np.meshgrid(cols, rows)
        return np.stack([cc.ravel(), rr.ravel()], axis=-1)

    def field_of_view_deg(self) -> dict[str, float]:
        """Horizontal, vertical and diagonal field of view (degrees) through the image edges.

        Where the model has no ray at an edge or corner (a circular fisheye image, whose
        corners lie outside the image circle, or a model that folds over inside the image),
        the field reaches to the outermost pixel on that line with a ray, the angle from the
        axis still increasing.
        """
        w, h = self.image_size
        cx, cy = (w - 1) / 2, (h - 1) / 2
        c = np.array([cx, cy])
        ends = np.array([[-0.5, cy], [w - 0.5, cy], [cx, -0.5], [cx, h - 0.5], [-0.5, -0.5], [w - 0.5, h - 0.5]])
        rays = self.unproject(np.vstack([c, ends]))  # one call: some models unproject iteratively
        axis = rays[0]

        def reach(i):
            if np.all(np.isfinite(rays[1 + i])):
                return rays[1 + i]
            t = np.linspace(0.0, 1.0, 257)[1:]
            line = self.unproject(c + t[:, None] * (ends[i] - c))
            ok = np.all(np.isfinite(line), axis=1)
            with np.errstate(invalid="ignore"):
                theta = np.arccos(np.clip(line @ axis, -1, 1))
                rising = np.r_[True, np.diff(theta) > 0]
            good = np.cumprod(ok & rising).astype(bool)
            return line[np.flatnonzero(good)[-1]] if good.any() else np.full(3, np.nan)

        def angle(i, j):
            a, b = reach(i), reach(j)
            return float(np.degrees(np.arccos(np.clip(np.dot(a, b), -1, 1))))

        return {"horizontal": angle(0, 1), "vertical": angle(2, 3), "diagonal": angle(4, 5)}

    # --- serialisation ------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Self-describing plain-data form (JSON-ready)."""
        d = {
            "model": self.name,
            "image_size": list(self.image_size),
            "params": {n: float(v) for n, v in zip(self.param_names, self._p)},
        }
        d.update(self._extra_dict())
        if self.meta:
            d["meta"] = self.meta
        return d

    def _extra_dict(self) -> dict[str, Any]:
        """Model-specific settings beyond the parameter vector (e.g. polynomial order)."""
        return {}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "CameraModel":
        """Inverse of :meth:`to_dict`; use :func:`model_from_dict` to dispatch on the name."""
        return model_from_dict(d)

    @classmethod
    def _from_dict(cls, d: dict[str, Any]) -> "CameraModel":
        params = d.get("params", {})
        try:
            p = [float(params[n]) for n in cls.param_names] if isinstance(params, dict) else params
        except KeyError as e:
            raise InputError(f"{cls.name} model is missing parameter {e.args[0]!r}") from None
        return cls.from_vector(tuple(d["image_size"]), p, meta=d.get("meta"))

    @classmethod
    def from_vector(cls, image_size, params, meta=None) -> "CameraModel":
        obj = object.__new__(cls)
        CameraModel.__init__(obj, image_size, params, meta)
        return obj

    def __eq__(self, other: object) -> bool:
        return (
            type(other) is type(self)
            and self.image_size == other.image_size
            and self._extra_dict() == other._extra_dict()
            and np.array_equal(self._p, other._p)
        )

    def __hash__(self) -> int:
        return hash((self.name, self.image_size, self._p.tobytes()))

    def __repr__(self) -> str:
        ps = ", ".join(f"{n}={v:.6g}" for n, v in zip(self.param_names, self._p))
        return f"{type(self).__name__}({self.image_size}, {ps})"


def model_from_dict(d: dict[str, Any]) -> CameraModel:
    """Build any registered model from its :meth:`CameraModel.to_dict` form."""
    if not isinstance(d, dict) or "model" not in d or "image_size" not in d:
        raise InputError("a camera model needs 'model' and 'image_size' entries")
    name = d["model"]
    if name not in MODELS:
        raise InputError(f"unknown lens model {name!r}; known: {', '.join(sorted(MODELS))}")
    return MODELS[name]._from_dict(d)


def _invert_projection(model: CameraModel, pixels: np.ndarray, iters: int = 30) -> np.ndarray:
    """Rays for pixels by Gauss-Newton on (a, b) with ray = (a, b, 1) normalised."""
    n = pixels.shape[0]
    w, h = model.image_size
    # Start from a pinhole guess with the focal length implied by the image centre.
    c = np.array([(w - 1) / 2, (h - 1) / 2])
    f0 = _rough_focal(model)
    ab = (pixels - c) / f0
    for _ in range(iters):
        pts = np.concatenate([ab, np.ones((n, 1))], axis=1)
        px, dp, _ = _fd_points(model, pts)
        r = px - pixels
        J = dp[:, :, :2]
        ok = np.all(np.isfinite(r), axis=1) & np.all(np.isfinite(J.reshape(n, -1)), axis=1)
        if not ok.any():
            break
        step = np.zeros_like(ab)
        det = J[:, 0, 0] * J[:, 1, 1] - J[:, 0, 1] * J[:, 1, 0]
        good = ok & (np.abs(det) > 1e-12)
        inv = np.empty((n, 2, 2))
        inv[good, 0, 0] = J[good, 1, 1] / det[good]
        inv[good, 1, 1] = J[good, 0, 0] / det[good]
        inv[good, 0, 1] = -J[good, 0, 1] / det[good]
        inv[good, 1, 0] = -J[good, 1, 0] / det[good]
        step[good] = np.einsum("nij,nj->ni", inv[good], r[good])
        ab = ab - step
        if np.nanmax(np.abs(r[good]), initial=0.0) < 1e-10:
            break
    rays = np.concatenate([ab, np.ones((n, 1))], axis=1)
    rays /= np.linalg.norm(rays, axis=1, keepdims=True)
    final = model._project(rays, model.params)
    bad = ~np.all(np.abs(final - pixels) < 1e-6 * max(w, h), axis=1)
    rays[bad] = np.nan
    return rays


def _rough_focal(model: CameraModel) -> float:
    px = model._project(np.array([[0.0, 0.0, 1.0], [0.01, 0.0, 1.0]]), model.params)
    f = (px[1, 0] - px[0, 0]) / 0.01
    return float(f) if np.isfinite(f) and f > 0 else float(max(model.image_size))


def _fd_points(model: CameraModel, pts: np.ndarray):
    px = model._project(pts, model.params)
    d = np.empty((pts.shape[0], 2, 3))
    for j in range(2):
        h = 1e-7
        a = pts.copy()
        a[:, j] += h
        b = pts.copy()
        b[:, j] -= h
        d[:, :, j] = (model._project(a, model.params) - model._project(b, model.params)) / (2 * h)
    d[:, :, 2] = 0.0
    return px, d, None
