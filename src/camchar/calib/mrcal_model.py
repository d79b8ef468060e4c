"""Any mrcal lens model as a camchar camera model (projection through ``mrcal.project``).

The model holds mrcal's lens-model string (``"LENSMODEL_OPENCV8"``,
``"LENSMODEL_SPLINED_STEREOGRAPHIC_order=3_Nx=16_Ny=12_fov_x_deg=100"``, ...) and its
intrinsics vector; ``param_names`` are generated (``fx fy cx cy`` then the distortion names
of OpenCV models, or ``s0, s1, ...`` for spline control points).

References
----------
- Kogan, D. mrcal: "Lens models" (https://mrcal.secretsauce.net/lensmodels.html).

Examples
--------
>>> import numpy as np
>>> cam = MrcalModel((640, 480), "LENSMODEL_OPENCV4", [500.0, 500.0, 319.5, 239.5, -0.1, 0.0, 0.0, 0.0])
>>> cam.param_names[4:]
('k1', 'k2', 'p1', 'p2')
>>> from camchar.calib import PinholeBrown
>>> ref = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=319.5, cy=239.5, k1=-0.1)
>>> p = np.array([[0.2, -0.1, 1.0]])
>>> bool(np.allclose(cam.project(p), ref.project(p)))
True
"""

from __future__ import annotations

from typing import Any

import numpy as np

from camchar.calib.model import CameraModel, register_model
from camchar.errors import InputError

__all__ = ["MrcalModel"]

_OPENCV_NAMES = ("k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6", "s1", "s2", "s3", "s4", "tau_x", "tau_y")


def _mrcal():
    try:
        import mrcal
    except ImportError as e:  # pragma: no cover - mrcal is a project dependency
        raise InputError(f"mrcal is not installed ({e}); install it with pip install --no-deps mrcal") from None
    return mrcal


def _names(lensmodel: str, n: int) -> tuple[str, ...]:
    core = ("fx", "fy", "cx", "cy")
    if lensmodel.startswith("LENSMODEL_OPENCV"):
        return core + _OPENCV_NAMES[: n - 4]
    if lensmodel.startswith("LENSMODEL_SPLINED"):
        return core + tuple(f"s{i}" for i in range(n - 4))
    return core[: min(4, n)] + tuple(f"d{i}" for i in range(n - 4))


@register_model
class MrcalModel(CameraModel):
    """A camera model evaluated by mrcal (any ``LENSMODEL_*``)."""

    name = "mrcal"
    param_names: tuple[str, ...] = ()

    def __init__(self, image_size, lensmodel: str, intrinsics, meta=None):
        mrcal = _mrcal()
        try:
            n = mrcal.lensmodel_num_params(lensmodel)
        except Exception:  # noqa: BLE001 - mrcal raises plain errors for unknown models
            raise InputError(f"unknown mrcal lens model {lensmodel!r}") from None
        self.lensmodel = str(lensmodel)
        self.param_names = _names(self.lensmodel, n)
        super().__init__(image_size, intrinsics, meta)

    @property
    def _central_pinhole(self) -> bool:
        return self.lensmodel.startswith(("LENSMODEL_OPENCV", "LENSMODEL_PINHOLE"))

    def _project(self, points_cam, params):
        q = _mrcal().project(np.ascontiguousarray(points_cam, dtype=float), self.lensmodel, np.asarray(params, float))
        q = np.array(q, dtype=float).reshape(-1, 2)
        if self._central_pinhole:
            q[~(points_cam[:, 2] > 0)] = np.nan
        return q

    def project_jacobian(self, points_cam):
        pts = np.ascontiguousarray(np.asarray(points_cam, float).reshape(-1, 3))
        q, dq_dp, dq_di = _mrcal().project(pts, self.lensmodel, np.asarray(self._p, float), get_gradients=True)
        q = np.array(q, dtype=float)
        if self._central_pinhole:
            q[~(pts[:, 2] > 0)] = np.nan
        return q, np.array(dq_dp, dtype=float), np.array(dq_di, dtype=float)

    def unproject(self, pixels):
        px = np.asarray(pixels, dtype=float)
        rays = _mrcal().unproject(np.ascontiguousarray(px.reshape(-1, 2)), self.lensmodel,
                                  np.asarray(self._p, float), normalize=True)
        rays = np.array(rays, dtype=float).reshape(-1, 3)
        # unprojection that does not reproject is outside the model's domain
        with np.errstate(invalid="ignore"):
            back = self._project(rays, self._p)
            bad = ~np.all(np.abs(back - px.reshape(-1, 2)) < 1e-3, axis=1)
        rays[bad] = np.nan
        return rays.reshape(px.shape[:-1] + (3,))

    def _extra_dict(self) -> dict[str, Any]:
        return {"lensmodel": self.lensmodel}

    @classmethod
    def _from_dict(cls, d):
        if "lensmodel" not in d:
            raise InputError("an mrcal model needs its 'lensmodel' string")
        params = d["params"]
        if isinstance(params, dict):
            names = _names(d["lensmodel"], len(params))
            try:
                params = [params[n] for n in names]
            except KeyError as e:
                raise InputError(f"mrcal model is missing parameter {e.args[0]!r}") from None
        return cls(tuple(d["image_size"]), d["lensmodel"], params, meta=d.get("meta"))

    def to_mrcal(self):
        """The same model as an ``mrcal.cameramodel`` (identity extrinsics)."""
        return _mrcal().cameramodel(intrinsics=(self.lensmodel, np.asarray(self._p, float)),
                                    imagersize=np.array(self.image_size))
