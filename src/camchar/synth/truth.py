"""Exact feature positions of synthetic views, and the ``truth.json`` file.

A circle on the board does not image to an ellipse centred on the image of its centre:
under perspective (and lens distortion) the centroid of the imaged dot is displaced from
the projected centre, by an amount that grows with tilt and dot size. Heikkilä and Silvén
correct for it; a dot detector that measures centroids measures the *ellipse centroid*.
So both are recorded: ``pixels`` (projected feature points, exact for chessboard and
ChArUco corners and for dot centres) and, for dot grids, ``centroid_pixels``: the
area-weighted centroid of each dot's image, ``integral p(x) |J(x)| dA / integral |J(x)| dA``
over the dot's disc, where ``J`` is the Jacobian of the board-to-image map, evaluated by an
equal-area polar midpoint rule.

The ``truth.json`` file (schema ``camchar.synth-truth/1``)::

    {"schema": "camchar.synth-truth/1",
     "camera": {...CameraModel.to_dict()...},
     "board": {...Board.to_dict()...},
     "render": {...RenderSettings.to_dict(), "supersample": 3, "seed": 1},
     "pixel_convention": "pixel centres at integer coordinates; (0, 0) = centre of the top-left pixel",
     "views": [{"image": "0001.png", "rvec": [...], "tvec": [...],   # board -> camera
                "ids": [0, 1, ...], "pixels": [[col, row] or null, ...],
                "visible": [true, ...],                               # in front and inside the image
                "centroid_pixels": [[col, row], ...]}]}               # dot grids only

References
----------
- Heikkilä, J. and Silvén, O. (1997). A four-step camera calibration procedure with implicit
  image correction. CVPR 1997, 1106-1112 (circular control points, centroid bias).
- Heikkilä, J. (2000). Geometric camera calibration using circular control points.
  IEEE TPAMI 22(10), 1066-1077.

Examples
--------
>>> import numpy as np
>>> from camchar.calib import PinholeBrown
>>> from camchar.targets import Board
>>> from camchar.synth.poses import Pose
>>> cam = PinholeBrown((640, 480), fx=500.0, fy=500.0, cx=319.5, cy=239.5)
>>> b = Board("dots", 3, 3, 0.02)
>>> frontal = Pose(np.zeros(3), np.array([-0.02, -0.02, 0.3]))
>>> t = feature_truth(cam, b, frontal)
>>> t["pixels"][4].round(6).tolist()  # the middle dot sits on the optical axis
[319.5, 239.5]
>>> bool(np.allclose(t["centroid_pixels"], t["pixels"], atol=1e-6))  # frontal: no bias
True
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from camchar.calib import CameraModel, model_from_dict
from camchar.synth import lenses as _lenses  # noqa: F401 - registers the "radial-lens" model for truth files
from camchar.errors import InputError
from camchar.synth.poses import Pose, project_board_points
from camchar.targets import Board
from camchar.io.jsonfile import read_json

__all__ = ["TRUTH_SCHEMA", "feature_truth", "dot_centroids", "SynthTruth", "load_truth", "PIXEL_CONVENTION"]

TRUTH_SCHEMA = "camchar.synth-truth/1"
PIXEL_CONVENTION = "pixel centres at integer coordinates; (0, 0) = centre of the top-left pixel"


def dot_centroids(camera: CameraModel, pose: Pose, centres_board: np.ndarray, diameter_m: float,
                  n_r: int = 24, n_a: int = 72) -> np.ndarray:
    """Area-weighted centroids of the images of discs on the board.

    Parameters
    ----------
    camera : CameraModel
    pose : Pose
    centres_board : (N, 3) ndarray
        Disc centres in the board frame (z = 0).
    diameter_m : float
    n_r, n_a : int
        Rings and angles of the equal-area polar midpoint rule.

    Returns
    -------
    centroids : (N, 2) ndarray
        NaN for a dot that is not entirely imaged.

    References
    ----------
    - Heikkilä, J. (2000). Geometric camera calibration using circular control points.
      IEEE TPAMI 22(10), 1066-1077.
    """
    R = diameter_m / 2
    # equal-area cells: radius sqrt of the midpoint of [i/n_r, (i+1)/n_r]
    rho = R * np.sqrt((np.arange(n_r) + 0.5) / n_r)
    phi = 2 * np.pi * (np.arange(n_a) + 0.5) / n_a
    dx = (rho[:, None] * np.cos(phi)[None, :]).ravel()
    dy = (rho[:, None] * np.sin(phi)[None, :]).ravel()
    c = np.asarray(centres_board, dtype=float)
    h = R * 1e-3
    pts = np.stack([c[:, None, 0] + dx[None, :], c[:, None, 1] + dy[None, :], np.zeros((len(c), dx.size))], -1)

    def proj(p):
        return project_board_points(camera, pose, p.reshape(-1, 3))[0].reshape(p.shape[:-1] + (2,))

    p0 = proj(pts)
    ex = np.array([h, 0, 0])
    ey = np.array([0, h, 0])
    jx = (proj(pts + ex) - proj(pts - ex)) / (2 * h)
    jy = (proj(pts + ey) - proj(pts - ey)) / (2 * h)
    area = np.abs(jx[..., 0] * jy[..., 1] - jx[..., 1] * jy[..., 0])
    return np.sum(p0 * area[..., None], axis=1) / np.sum(area, axis=1)[:, None]


def feature_truth(camera: CameraModel, board: Board, pose: Pose) -> dict[str, np.ndarray]:
    """Exact feature pixels of one view.

    Returns
    -------
    truth : dict
        ``ids`` (N,), ``pixels`` (N, 2) (NaN when not imaged), ``visible`` (N,) bool
        (in front of the camera and inside the image), and for dot grids ``centroid_pixels``
        (N, 2).
    """
    pts = board.object_points()
    px, front = project_board_points(camera, pose, pts)
    w, h = camera.image_size
    with np.errstate(invalid="ignore"):
        inside = (px[:, 0] >= -0.5) & (px[:, 0] <= w - 0.5) & (px[:, 1] >= -0.5) & (px[:, 1] <= h - 0.5)
    out = {"ids": np.arange(board.n_points), "pixels": px, "visible": front & inside & np.all(np.isfinite(px), 1)}
    if board.pattern in ("dots", "acircles"):
        out["centroid_pixels"] = dot_centroids(camera, pose, pts, board.dot_diameter)
    return out


def _xy_or_none(a: np.ndarray) -> list:
    return [None if not np.all(np.isfinite(p)) else [float(p[0]), float(p[1])] for p in a]


def _from_xy(rows) -> np.ndarray:
    return np.array([[np.nan, np.nan] if r is None else r for r in rows], dtype=float).reshape(-1, 2)


class SynthTruth:
    """The contents of a ``truth.json``: camera, board, per-view poses and feature pixels.

    Attributes
    ----------
    camera : CameraModel
    board : Board
    render : dict
    views : list of dict
        Each with ``image`` (str, relative to the truth file), ``pose`` (Pose), ``ids``,
        ``pixels``, ``visible`` and (dots) ``centroid_pixels`` as arrays.
    root : Path or None
        Folder of the truth file (images are relative to it).
    """

    def __init__(self, camera: CameraModel, board: Board, views: list[dict], render: dict | None = None,
                 root: Path | None = None):
        self.camera = camera
        self.board = board
        self.views = views
        self.render = dict(render or {})
        self.root = root

    def image_paths(self) -> list[Path]:
        base = self.root or Path(".")
        return [base / v["image"] for v in self.views]

    def to_dict(self) -> dict[str, Any]:
        views = []
        for v in self.views:
            d = {"image": v["image"], **v["pose"].to_dict(), "ids": [int(i) for i in v["ids"]],
                 "pixels": _xy_or_none(v["pixels"]), "visible": [bool(b) for b in v["visible"]]}
            if "centroid_pixels" in v:
                d["centroid_pixels"] = _xy_or_none(v["centroid_pixels"])
            views.append(d)
        return {"schema": TRUTH_SCHEMA, "camera": self.camera.to_dict(), "board": self.board.to_dict(),
                "render": self.render, "pixel_convention": PIXEL_CONVENTION, "views": views}

    @classmethod
    def from_dict(cls, d: dict[str, Any], source: str | Path | None = None) -> "SynthTruth":
        if not isinstance(d, dict) or d.get("schema") != TRUTH_SCHEMA:
            raise InputError(f"not a camchar synthetic truth file (schema {TRUTH_SCHEMA!r} expected)", source)
        try:
            views = []
            for v in d["views"]:
                view = {"image": v["image"], "pose": Pose.from_dict(v), "ids": np.asarray(v["ids"], dtype=int),
                        "pixels": _from_xy(v["pixels"]), "visible": np.asarray(v["visible"], dtype=bool)}
                if "centroid_pixels" in v:
                    view["centroid_pixels"] = _from_xy(v["centroid_pixels"])
                views.append(view)
            return cls(model_from_dict(d["camera"]), Board.from_dict(d["board"]), views, d.get("render"),
                       root=None if source is None else Path(source).parent)
        except (KeyError, TypeError, ValueError) as e:
            if isinstance(e, InputError):
                raise
            raise InputError(f"malformed truth file ({type(e).__name__}: {e})", source) from None


def load_truth(path: str | Path) -> SynthTruth:
    """Read a ``truth.json`` written by :func:`camchar.synth.render_calibration_set`."""
    path = Path(path)
    if path.is_dir():
        path = path / "truth.json"
    d = read_json(path)
    return SynthTruth.from_dict(d, path)
