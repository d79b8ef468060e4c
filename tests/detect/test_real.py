"""Real photo sets (../shared/data/real): camchar finds the board at least as often as
OpenCV's own detectors with their default settings, and orders features consistently."""

import glob

import cv2
import numpy as np
import pytest

from camchar.detect.batch import detect_images
from camchar.targets import Board

pytestmark = [pytest.mark.slow, pytest.mark.real]

# set, subfolder glob, board (geometry from each set's meta.json)
SETS = [
    ("opencv-stereo-9x6", "left*.jpg", Board("chessboard", 9, 6, 0.030)),
    ("bouguet-calib-example", "Image*.tif", Board("chessboard", 13, 12, 0.030)),
    ("gopro-hero3-fisheye", "*.JPG", Board("chessboard", 15, 9, 0.026)),
    ("rosi-industrial-calibration", "mcircle_10x10/images/*.png", Board("dots", 10, 10, 0.0254)),
    ("rosi-industrial-calibration", "charuco_5x7/images/*.png",
     Board("charuco", 4, 6, 0.036195, marker_size_m=0.018256, dictionary="DICT_6X6_250")),
]


def plain_opencv_found(path: str, board: Board) -> int:
    """1 when OpenCV's plain detector (default flags) finds the board in the image."""
    img = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
    size = (board.cols, board.rows)
    if board.pattern == "chessboard":
        return int(cv2.findChessboardCorners(img, size)[0] or cv2.findChessboardCornersSB(img, size)[0])
    if board.pattern == "dots":
        return int(cv2.findCirclesGrid(img, size, flags=cv2.CALIB_CB_SYMMETRIC_GRID)[0])
    cb = cv2.aruco.CharucoBoard((board.cols + 1, board.rows + 1), board.spacing_m, board.marker_size,
                                cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, board.dictionary)))
    _, ids, _, _ = cv2.aruco.CharucoDetector(cb).detectBoard(img)
    return int(ids is not None and len(ids) >= 6)


@pytest.mark.parametrize("name,pattern,board", SETS, ids=[f"{s[0]}:{s[2].pattern}" for s in SETS])
def test_found_at_least_as_often_as_opencv(real_data, name, pattern, board):
    files = sorted(glob.glob(str(real_data(name) / pattern)))
    assert files, f"no images matching {pattern} in {name}"
    dets = detect_images(files, board, workers=2)
    ours = len(dets.usable)
    theirs = sum(plain_opencv_found(f, board) for f in files)
    assert ours >= theirs, f"{name}: camchar {ours} vs OpenCV {theirs} of {len(files)}"
    assert ours >= 0.6 * len(files)
    for v in dets.usable:
        assert np.array_equal(v.object_points, board.object_points()[v.ids])


def test_circle_grid_origin_dot_has_one_id(real_data):
    # The rosi grid has one enlarged origin dot; OpenCV's order can flip by 180 degrees
    # between views, camchar's canonical order must give the big dot the same id in all.
    board = Board("dots", 10, 10, 0.0254)
    files = sorted(glob.glob(str(real_data("rosi-industrial-calibration") / "mcircle_10x10/images/*.png")))
    dets = detect_images(files, board, workers=2)
    big = []
    for v in dets.usable:
        img = cv2.imread(v.image, cv2.IMREAD_GRAYSCALE).astype(float)
        g = v.pixels.reshape(10, 10, 2)
        sp = np.median(np.linalg.norm(np.diff(g, axis=1), axis=-1))
        yy, xx = np.mgrid[0:img.shape[0], 0:img.shape[1]]
        ink = [np.clip(200 - img[(xx - p[0]) ** 2 + (yy - p[1]) ** 2 < (0.45 * sp) ** 2], 0, None).sum()
               for p in v.pixels]
        big.append(int(np.argmax(ink)))
    assert len(big) == len(files) and len(set(big)) == 1
