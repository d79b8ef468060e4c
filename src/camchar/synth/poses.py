"""Board poses for a synthetic calibration "dance".

A good calibration set shows the board in every part of the image - the corners and edges
pin down distortion - and tilted (up to 45-60 degrees) so that focal length and principal
point separate from distance. :func:`sample_poses` cycles the board centre through the
image centre, the four corners and the four edge midpoints, tilts it about a random axis
in its plane and rolls it a little, at a distance that makes it fill a chosen fraction of
the image, and keeps only poses whose features all land inside the image (or, with
``partial=True``, some views that are deliberately cut by the image edge).

Poses map board to camera: ``X_cam = R(rvec) @ X_board + tvec`` (OpenCV's convention).
The roll stays within ``max_roll_deg`` (default 25 degrees) so that the board's +x axis
runs roughly along the image +x axis, which is the orientation rule of
:mod:`camchar.detect`.

The tilt is taken from the optical axis (``aim="optical-axis"``, the default) or, for fisheye
lenses, from the line of sight to the board centre (``aim="line-of-sight"``: the board is first
turned to face the camera, so a board 80 degrees off the axis is not seen edge-on), a camera's
``meta["pose_aim"]`` choosing when ``aim`` is not given. A camera with an image circle
(``image_circle_px()``, e.g. :class:`camchar.synth.lenses.RadialLens` with a ``field_deg``) has
its targets placed inside the circle, the outer ones near its edge, and its features kept
``margin_px`` inside it. "In front of the camera" means inside the lens's field
(``max_theta_rad`` from the axis, which can exceed 90 degrees) for such lenses, ``z > 0`` for
the others.

References
----------
- Zhang, Z. (2000). A flexible new technique for camera calibration. IEEE TPAMI 22(11).
- Bouguet, J.-Y. Camera Calibration Toolbox for Matlab: advice on board orientations.

Examples
--------
>>> from camchar.synth.cameras import preset_camera
>>> from camchar.targets import Board
>>> cam = preset_camera("eyecam")
>>> poses = sample_poses(cam, Board("chessboard", 9, 6, 0.026), 4, seed=1)
>>> len(poses), poses[0].rvec.shape
(4, (3,))
>>> poses == sample_poses(cam, Board("chessboard", 9, 6, 0.026), 4, seed=1)
True
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from camchar.calib import CameraModel
from camchar.calib.geometry import rotation_matrix
from camchar.errors import InputError
from camchar.synth.patterns import sheet_bounds
from camchar.targets import Board

__all__ = ["Pose", "sample_poses", "random_rt_cam_board", "project_board_points", "TARGET_FRACTIONS", "POSE_AIMS"]

#: Where the board centre is aimed, as fractions of (width, height): centre, corners, edges.
TARGET_FRACTIONS = np.array([
    [0.5, 0.5], [0.18, 0.2], [0.82, 0.8], [0.82, 0.2], [0.18, 0.8],
    [0.5, 0.15], [0.85, 0.5], [0.5, 0.85], [0.15, 0.5],
])


@dataclass(frozen=True, eq=False)
class Pose:
    """Board-to-camera pose: ``X_cam = R(rvec) @ X_board + tvec`` (metres, radians)."""

    rvec: np.ndarray
    tvec: np.ndarray

    @property
    def rotation_matrix(self) -> np.ndarray:
        return cv2.Rodrigues(np.asarray(self.rvec, dtype=float).reshape(3, 1))[0]

    def __eq__(self, other):
        return (isinstance(other, Pose) and np.array_equal(self.rvec, other.rvec)
                and np.array_equal(self.tvec, other.tvec))

    def to_dict(self) -> dict:
        return {"rvec": [float(v) for v in self.rvec], "tvec": [float(v) for v in self.tvec]}

    @classmethod
    def from_dict(cls, d: dict) -> "Pose":
        return cls(np.asarray(d["rvec"], dtype=float), np.asarray(d["tvec"], dtype=float))


def project_board_points(camera: CameraModel, pose: Pose, points_board: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pixels of board points and whether each is in front of the camera.

    Parameters
    ----------
    camera : CameraModel
    pose : Pose
    points_board : (N, 3) ndarray

    Returns
    -------
    pixels : (N, 2) ndarray
        NaN where the point cannot be imaged.
    in_front : (N,) bool ndarray
    """
    pc = np.asarray(points_board, dtype=float) @ pose.rotation_matrix.T + np.asarray(pose.tvec, dtype=float)
    return camera.project(pc), _in_field(camera, pc)


def _in_field(camera: CameraModel, pc: np.ndarray) -> np.ndarray:
    """Camera-frame points inside the lens's field: ``z > 0``, or within ``max_theta_rad``."""
    limit = getattr(camera, "max_theta_rad", None)
    if limit is None:
        return pc[:, 2] > 0
    return np.arctan2(np.hypot(pc[:, 0], pc[:, 1]), pc[:, 2]) <= limit


def _aim_optical_axis(R, ray, depth, centre_b):
    """Tilt from the optical axis; the board centre at ``z = depth`` on the ray."""
    if ray[2] <= 0:
        return None
    return R, ray * (depth / ray[2]) - R @ centre_b, np.array([0.0, 0.0, 1.0])


def _aim_line_of_sight(R, ray, depth, centre_b):
    """Tilt from the line of sight: turn the board to face the camera, centre at ``depth`` along the ray."""
    axis = np.cross([0.0, 0.0, 1.0], ray)
    s = np.linalg.norm(axis)
    ang = np.arctan2(s, ray[2])
    r_los = cv2.Rodrigues(axis / s * ang if s > 1e-12 else np.zeros(3))[0]
    R = r_los @ R
    return R, ray * depth - R @ centre_b, ray


#: How a board's tilt is referenced: name -> function(R, ray, depth, centre) -> (R, tvec, forward).
POSE_AIMS = {"optical-axis": _aim_optical_axis, "line-of-sight": _aim_line_of_sight}


def _image_circle(camera: CameraModel):
    """``(centre (2,), radius)`` of the camera's image circle when it ends inside the frame, else None."""
    fn = getattr(camera, "image_circle_px", None)
    radius = fn() if fn is not None else None
    if radius is None:
        return None
    w, h = camera.image_size
    centre = np.asarray(camera.project(np.array([0.0, 0.0, 1.0])), dtype=float)
    if radius >= np.hypot(max(centre[0] + 0.5, w - 0.5 - centre[0]), max(centre[1] + 0.5, h - 0.5 - centre[1])):
        return None
    return centre, float(radius)


def _rough_focal_px(camera: CameraModel) -> float:
    px = camera.project(np.array([[0.0, 0.0, 1.0], [0.01, 0.0, 1.0]]))
    return float(px[1, 0] - px[0, 0]) / 0.01


def _rotation(tilt_rad, tilt_axis_rad, roll_rad):
    axis = np.array([np.cos(tilt_axis_rad), np.sin(tilt_axis_rad), 0.0])
    r_tilt = cv2.Rodrigues(axis * tilt_rad)[0]
    r_roll = cv2.Rodrigues(np.array([0.0, 0.0, roll_rad]))[0]
    return r_tilt @ r_roll


def _inside(px, size, margin, circle=None):
    w, h = size
    ok = np.all(np.isfinite(px), axis=1)
    ok[ok] = (px[ok, 0] >= margin - 0.5) & (px[ok, 0] <= w - 0.5 - margin) & \
             (px[ok, 1] >= margin - 0.5) & (px[ok, 1] <= h - 0.5 - margin)
    if circle is not None:
        ok[ok] = np.linalg.norm(px[ok] - circle[0], axis=1) <= circle[1] - margin
    return ok


#: Targets of a camera with an image circle: the largest target offset lands at this fraction
#: of the circle's radius (a board there reaches the edge of the circle).
CIRCLE_TARGET_FRACTION = 0.9


def _target_pixel(t, size, circle):
    """Pixel a board centre is aimed at, for image fractions ``t`` (inside the circle if any)."""
    w, h = size
    if circle is None:
        return t * [w, h]
    centre, radius = circle
    largest = np.max(np.linalg.norm((TARGET_FRACTIONS - 0.5) * [w, h], axis=1))
    off = (t - 0.5) * [w, h] * (CIRCLE_TARGET_FRACTION * radius / largest)
    norm = np.linalg.norm(off)
    if norm > 0.98 * radius:  # partial views: cut by the circle, centre still inside it
        off *= 0.98 * radius / norm
    return centre + off


@dataclass(frozen=True)
class _Checks:
    """What a candidate pose must satisfy (see :func:`sample_poses`)."""

    camera: CameraModel
    feats: np.ndarray
    keep_in: np.ndarray
    sheet: np.ndarray
    pairs: np.ndarray
    circle: tuple | None
    margin_px: float
    min_spacing_px: float
    sheet_in_field: bool

    def accept(self, pose: Pose, R: np.ndarray, tvec: np.ndarray, forward: np.ndarray, depth: float,
               partial: bool) -> bool:
        size = self.camera.image_size
        _, front = project_board_points(self.camera, pose, self.sheet)
        # the whole sheet in front of the camera; aimed along the line of sight (fisheyes) the
        # sheet may run out of the field (a partial view cut by the image circle)
        if self.sheet_in_field and not front.all():
            return False
        if np.min((self.sheet @ R.T + tvec) @ forward) < 0.05 * depth:
            return False
        px, front_f = project_board_points(self.camera, pose, self.feats)
        pairs = self.pairs
        if partial:
            vis = _inside(px, size, 0.0, self.circle) & front_f
            if not (0.45 <= vis.mean() <= 0.85):
                return False
            pairs = pairs[vis[pairs[:, 0]] & vis[pairs[:, 1]]]  # spacing among the visible features
            if pairs.size == 0:
                return False
        else:
            pk, fk = project_board_points(self.camera, pose, self.keep_in)
            if not (fk.all() and _inside(pk, size, self.margin_px, self.circle).all()):
                return False
        return bool(np.min(np.linalg.norm(px[pairs[:, 0]] - px[pairs[:, 1]], axis=1)) >= self.min_spacing_px)


def _board_geometry(board: Board):
    """What the pose checks need of ``board``: its features, the points that must be seen (the
    outer squares and a bit of white), the sheet's corners, neighbouring feature pairs, the
    features' centre and the seen region's diagonal (m)."""
    feats = board.object_points()
    x0, x1, y0, y1 = sheet_bounds(board)
    centre_b = np.array([(feats[:, 0].min() + feats[:, 0].max()) / 2, (feats[:, 1].min() + feats[:, 1].max()) / 2,
                         0.0])
    s = float(board.spacing_m)
    # the outer squares (and a bit of white) must be seen for a detector to close the grid
    pad = s if board.pattern in ("chessboard", "charuco") else 0.75 * s
    fx0, fx1 = feats[:, 0].min() - pad, feats[:, 0].max() + pad
    fy0, fy1 = feats[:, 1].min() - pad, feats[:, 1].max() + pad
    gx, gy = np.meshgrid(np.linspace(fx0, fx1, 12), np.linspace(fy0, fy1, 9))
    keep_in = np.column_stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)])
    sheet = np.array([[x0, y0, 0], [x1, y0, 0], [x0, y1, 0], [x1, y1, 0]], dtype=float)
    board_diag = float(np.hypot(fx1 - fx0, fy1 - fy0))
    # neighbour pairs for the spacing check
    right = np.arange(board.n_points).reshape(board.rows, board.cols)
    pairs = np.concatenate([
        np.column_stack([right[:, :-1].ravel(), right[:, 1:].ravel()]),
        np.column_stack([right[:-1, :].ravel(), right[1:, :].ravel()]),
    ])
    return feats, keep_in, sheet, pairs, centre_b, board_diag


def sample_poses(
    camera: CameraModel,
    board: Board,
    n_views: int,
    seed: int = 0,
    max_tilt_deg: float = 50.0,
    max_roll_deg: float = 25.0,
    fill: tuple[float, float] = (0.35, 0.65),
    partial: bool = False,
    partial_fraction: float = 0.3,
    margin_px: float = 6.0,
    min_spacing_px: float = 7.0,
    aim: str | None = None,
) -> list[Pose]:
    """Deterministic board poses covering the image, like a calibration dance.

    Parameters
    ----------
    camera : CameraModel
    board : Board
    n_views : int
    seed : int
        Same seed, same poses.
    max_tilt_deg : float
        Largest angle between the board normal and the optical axis (the angle to the line of
        sight is larger for boards off the axis).
    max_roll_deg : float
        Largest rotation of the board about its own normal.
    fill : (float, float)
        Range of board-diagonal to image-diagonal ratios.
    partial : bool
        When true, about ``partial_fraction`` of the views are pushed over an image edge so
        that only 45-85 % of the features are visible; the others are fully visible.
    margin_px : float
        Fully visible views keep the board's outer squares this far inside the image.
    min_spacing_px : float
        Smallest image distance between neighbouring features.
    aim : {"optical-axis", "line-of-sight"}, optional
        What the tilt is measured from (see the module docstring); default the camera's
        ``meta["pose_aim"]``, else ``"optical-axis"``.

    Returns
    -------
    poses : list of Pose

    References
    ----------
    - Zhang, Z. (2000). A flexible new technique for camera calibration. IEEE TPAMI 22(11).
    """
    if n_views < 1:
        raise InputError(f"need at least one view, got {n_views}")
    aim = aim or camera.meta.get("pose_aim", "optical-axis")
    if aim not in POSE_AIMS:
        raise InputError(f"unknown pose aim {aim!r}; use {', '.join(POSE_AIMS)}")
    place = POSE_AIMS[aim]
    rng = np.random.default_rng(seed)
    w, h = camera.image_size
    circle = _image_circle(camera)
    feats, keep_in, sheet, pairs, centre_b, board_diag = _board_geometry(board)
    f_px = _rough_focal_px(camera)
    img_diag = float(np.hypot(w, h)) if circle is None else min(float(np.hypot(w, h)), 2 * circle[1])
    checks = _Checks(camera, feats, keep_in, sheet, pairs, circle, margin_px, min_spacing_px,
                     sheet_in_field=aim == "optical-axis")

    poses = []
    for i in range(n_views):
        # every third view is cut by the image edge (only ChArUco detectors use such views)
        want_partial = partial and (i % round(1 / partial_fraction) == round(1 / partial_fraction) - 1)
        target = TARGET_FRACTIONS[i % len(TARGET_FRACTIONS)]
        pose = None
        for attempt in range(400):
            shrink = 1.0 - min(attempt, 300) / 400  # pull towards the centre when it keeps failing
            t = 0.5 + (target - 0.5) * shrink + rng.normal(0, 0.03, 2)
            frac = rng.uniform(*fill) * (0.7 + 0.3 * shrink)
            if want_partial:
                # a large board aimed near the edge beyond the target, so the edge cuts it
                direction = target - 0.5
                if np.linalg.norm(direction) < 0.1:
                    a = rng.uniform(0, 2 * np.pi)
                    direction = 0.35 * np.array([np.cos(a), np.sin(a)])
                t = 0.5 + direction * rng.uniform(1.1, 1.5) + rng.normal(0, 0.03, 2)
                frac = rng.uniform(max(fill), max(fill) + 0.25)
            tilt = np.radians(max_tilt_deg) * np.sqrt(rng.uniform(0.05, 1.0))
            R = _rotation(tilt, rng.uniform(0, 2 * np.pi), np.radians(rng.uniform(-max_roll_deg, max_roll_deg)))
            depth = board_diag * f_px / (frac * img_diag)
            ray = camera.unproject(np.array([_target_pixel(t, (w, h), circle)]))[0]
            if not np.all(np.isfinite(ray)):
                continue
            placed = place(R, ray, depth, centre_b)
            if placed is None:
                continue
            R, tvec, forward = placed
            pose_try = Pose(cv2.Rodrigues(R)[0].ravel(), tvec)
            if not checks.accept(pose_try, R, tvec, forward, depth, want_partial):
                continue
            pose = pose_try
            break
        if pose is None:
            raise InputError(f"could not place the {board.cols}x{board.rows} {board.pattern} board in view {i + 1} "
                             f"of a {w}x{h} camera (board too large or too small for the image?)")
        poses.append(pose)
    return poses


def random_rt_cam_board(board: Board, n_views: int, seed: int = 0, dist_m: tuple[float, float] = (0.25, 0.45),
                        spread_m: tuple[float, float] = (0.1, 0.08), tilt_rad: float = 0.45,
                        roll_rad: float = 0.2) -> np.ndarray:
    """Random board poses for synthetic fits, the board centre in front of the camera.

    Unlike :func:`sample_poses` no camera is needed and nothing checks that the board stays in
    the image: the rotation vector is Gaussian (``tilt_rad`` about x and y, ``roll_rad`` about
    the optical axis) and the board centre lands at a uniform ``(x, y)`` within ``+-spread_m``
    of the axis, at a uniform depth in ``dist_m``.

    Parameters
    ----------
    board : Board
    n_views : int
    seed : int
        Same seed, same poses.
    dist_m : (float, float)
        Depth range of the board centre (m).
    spread_m : (float, float)
        Largest sideways and vertical offset of the board centre (m).
    tilt_rad, roll_rad : float
        Standard deviations of the rotation-vector components (x and y; z).

    Returns
    -------
    rt_cam_board : (n_views, 6) ndarray
        Rotation vector and translation (m) per view, board to camera coordinates:
        ``x_cam = R(r) x_board + t`` (:func:`camchar.calib.geometry.transform_points`).

    Examples
    --------
    >>> from camchar.targets import Board
    >>> board = Board("chessboard", 9, 6, 0.026)
    >>> rt = random_rt_cam_board(board, 3, seed=1)
    >>> rt.shape, bool(np.all((rt[:, 5] > 0.2) & (rt[:, 5] < 0.5)))
    ((3, 6), True)
    """
    rng = np.random.default_rng(seed)
    c = board.object_points().mean(axis=0)
    out = []
    for _ in range(n_views):
        r = rng.normal(0, tilt_rad, 3)
        r[2] = rng.normal(0, roll_rad)
        t = -rotation_matrix(r) @ c + np.array([rng.uniform(-spread_m[0], spread_m[0]),
                                                 rng.uniform(-spread_m[1], spread_m[1]), rng.uniform(*dist_m)])
        out.append(np.r_[r, t])
    return np.array(out)
