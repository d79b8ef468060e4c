"""A whole synthetic calibration set: images plus ``truth.json``.

Examples
--------
>>> import tempfile
>>> from camchar.synth.cameras import preset_camera
>>> from camchar.targets import Board
>>> out = tempfile.mkdtemp()
>>> truth = render_calibration_set(preset_camera("webcam"), Board("chessboard", 5, 4, 0.03),
...                                n_views=2, seed=1, out_dir=out, supersample=2)
>>> [v["image"] for v in truth.views]
['0001.png', '0002.png']
>>> load_truth(out).views[1]["pixels"].shape
(20, 2)
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Iterable

import cv2
import numpy as np

from camchar.calib import CameraModel
from camchar.errors import InputError
from camchar.io.atomic import atomic_write_bytes, atomic_write_json, check_writable
from camchar.synth.poses import sample_poses
from camchar.synth.render import Renderer, RenderSettings
from camchar.synth.truth import SynthTruth, feature_truth, load_truth
from camchar.targets import Board

__all__ = ["render_calibration_set", "IMAGE_FORMATS", "load_truth"]

IMAGE_FORMATS = ("png", "jpg", "tif")


def render_calibration_set(
    camera: CameraModel,
    board: Board,
    n_views: int,
    seed: int,
    out_dir: str | Path,
    settings: RenderSettings | None = None,
    supersample: int = 3,
    partial: bool = False,
    max_tilt_deg: float = 50.0,
    image_format: str = "png",
    force: bool = False,
    progress: Callable[[Iterable], Iterable] | None = None,
) -> SynthTruth:
    """Render ``n_views`` views of ``board`` through ``camera`` and write them with their truth.

    Parameters
    ----------
    camera : CameraModel
    board : Board
    n_views : int
    seed : int
        Poses and noise are deterministic functions of the seed.
    out_dir : path
        Created if missing; holds ``0001.png ...`` and ``truth.json``.
    settings : RenderSettings, optional
    supersample : int
        Samples per pixel along each axis.
    partial : bool
        Include views cut by the image edge (see :func:`sample_poses`).
    image_format : {"png", "jpg", "tif"}
        File format; with ``"jpg"`` the images are stored at ``settings.jpeg_quality``
        (default 95) instead of being passed through JPEG in memory.
    force : bool
        Overwrite an existing ``truth.json``.
    progress : callable, optional
        Wraps the loop over views (e.g. a progress bar).

    Returns
    -------
    truth : SynthTruth
        Written last, so a ``truth.json`` only exists beside a complete set of images.
    """
    out = Path(out_dir)
    if image_format not in IMAGE_FORMATS:
        raise InputError(f"unknown image format {image_format!r}; use {', '.join(IMAGE_FORMATS)}")
    if out.exists() and not out.is_dir():
        raise InputError("output exists and is not a folder", out)
    check_writable(out / "truth.json", force)
    st = settings or RenderSettings()
    params = []
    quality = st.jpeg_quality
    if image_format == "jpg":
        params = [cv2.IMWRITE_JPEG_QUALITY, int(quality or 95)]
        st = RenderSettings(**{**st.to_dict(), "jpeg_quality": None})
    poses = sample_poses(camera, board, n_views, seed=seed, partial=partial, max_tilt_deg=max_tilt_deg)
    renderer = Renderer(camera, supersample)
    rng = np.random.default_rng([seed, 1])
    views = []
    loop = range(n_views) if progress is None else progress(range(n_views))
    for i in loop:
        pose = poses[i]
        img = renderer.render(board, pose, st, rng)
        name = f"{i + 1:04d}.{image_format}"
        ok, buf = cv2.imencode(f".{image_format}", img, params)
        if not ok:
            raise InputError(f"OpenCV could not encode {image_format}", out / name)
        atomic_write_bytes(out / name, buf.tobytes(), force=True)
        views.append({"image": name, "pose": pose, **feature_truth(camera, board, pose)})
    render = {**st.to_dict(), "supersample": supersample, "seed": seed, "partial": partial,
              "image_format": image_format}
    if image_format == "jpg":
        render["jpeg_quality"] = int(quality or 95)
    truth = SynthTruth(camera, board, views, render, root=out)
    atomic_write_json(out / "truth.json", truth.to_dict(), force=True)
    return truth

