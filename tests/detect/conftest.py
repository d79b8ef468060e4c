"""Small synthetic chessboard images for the batch, CLI and bad-input tests."""

import cv2
import numpy as np
import pytest

from camchar.calib import PinholeBrown
from camchar.synth.poses import sample_poses
from camchar.synth.render import Renderer, RenderSettings
from camchar.targets import Board

BOARD = Board("chessboard", 6, 4, 0.03)


@pytest.fixture
def board():
    """The 6x4 chessboard of :func:`small_views`."""
    return BOARD


@pytest.fixture(scope="session")
def small_views():
    """Six 320x240 renders of a 6x4 chessboard (list of uint8 arrays)."""
    cam = PinholeBrown((320, 240), fx=300.0, fy=300.0, cx=159.5, cy=119.5, k1=-0.1)
    r = Renderer(cam, 2)
    rng = np.random.default_rng(0)
    return [r.render(BOARD, p, RenderSettings(noise_dn=1.0), rng) for p in sample_poses(cam, BOARD, 6, seed=1)]


@pytest.fixture
def good_dir(tmp_path, small_views):
    d = tmp_path / "good"
    d.mkdir()
    for i, img in enumerate(small_views[:4]):
        cv2.imwrite(str(d / f"view{i}.png"), img)
    return d


@pytest.fixture
def bad_dir(tmp_path, small_views):
    """Good views plus every kind of bad file."""
    d = tmp_path / "mixed"
    d.mkdir()
    for i, img in enumerate(small_views[:3]):
        cv2.imwrite(str(d / f"view{i}.png"), img)
    ok, jpg = cv2.imencode(".jpg", small_views[3])
    jpg = jpg.tobytes()
    (d / "corrupt.jpg").write_bytes(jpg[:20] + bytes(np.random.default_rng(1).integers(0, 256, 3000, dtype=np.uint8))
                                    + b"\xff\xd9")
    (d / "truncated.jpg").write_bytes(jpg[: len(jpg) // 2])
    (d / "text.png").write_text("this is not a picture\n")
    (d / "zero.png").write_bytes(b"")
    cv2.imwrite(str(d / "other_size.png"), cv2.resize(small_views[4], (400, 300)))
    cv2.imwrite(str(d / "blank.png"), np.full((240, 320), 128, np.uint8))
    return d
