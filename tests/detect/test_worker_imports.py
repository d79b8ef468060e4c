"""What a detection worker imports: the detection workers are forked before the fitting
modules are loaded (camchar.pipeline), so a detector that pulls in SciPy or numpy.ma costs
every worker that import (half a second for scipy.spatial). Each pattern is rendered here and
detected in a fresh interpreter, which then lists the SciPy and numpy.ma modules it loaded."""

import subprocess
import sys

import cv2
import numpy as np
import pytest

from camchar.synth.cameras import preset_camera
from camchar.synth.poses import sample_poses
from camchar.synth.render import Renderer, RenderSettings
from camchar.targets import Board

CODE = """
import sys
from camchar.detect.batch import detect_one
from camchar.targets import Board
det = detect_one(sys.argv[1], Board(*{args!r}, **{kwargs!r}))
heavy = sorted(m for m in sys.modules if m.split(".")[0] == "scipy" or m.split(".")[:2] == ["numpy", "ma"])
print(det.status, *heavy)
"""

BOARDS = {  # Board(*args, **kwargs)
    "chessboard": (("chessboard", 9, 6, 0.025), {}),
    "charuco": (("charuco", 4, 6, 0.036), {"marker_size_m": 0.018}),
    "dots": (("dots", 7, 6, 0.03), {}),
}


@pytest.mark.parametrize("pattern", BOARDS)
def test_detection_imports_neither_scipy_nor_numpy_ma(pattern, tmp_path):
    args, kwargs = BOARDS[pattern]
    board = Board(*args, **kwargs)
    cam = preset_camera("webcam")
    img = Renderer(cam, 2).render(board, sample_poses(cam, board, 1, seed=3)[0], RenderSettings(noise_dn=1.0),
                                  np.random.default_rng(0))
    cv2.imwrite(str(tmp_path / "view.png"), img)
    out = subprocess.run([sys.executable, "-c", CODE.format(args=args, kwargs=kwargs), str(tmp_path / "view.png")],
                         capture_output=True, text=True, check=True).stdout.split()
    assert out[0] in ("found", "partial"), out
    assert out[1:] == []
