"""The ChArUco marker search on the real rosi-industrial-calibration set (../shared/data/real):
as many corners as OpenCV's plain CharucoDetector in every view, and the same corners as a
full-frame, full-resolution marker detection refined the same way."""

import glob

import cv2
import numpy as np
import pytest

from camchar.detect.charuco import detect_charuco
from camchar.detect.refine import refine_corners_symmetric
from camchar.synth.patterns import charuco_board
from camchar.targets import Board

pytestmark = [pytest.mark.real]

BOARD = Board("charuco", 4, 6, 0.036195, marker_size_m=0.018256, dictionary="DICT_6X6_250")


def _full_frame(gray, detector):
    """Independent path: OpenCV's full-frame detection (markers cornerSubPix-ed), then the same
    symmetric refinement and window radius as detect_charuco."""
    from scipy.spatial import cKDTree

    corners, ids, _, _ = detector.detectBoard(gray)
    if ids is None or len(ids) < 2:
        return np.zeros(0, int), np.zeros((0, 2))
    ids = ids.ravel()
    order = np.argsort(ids)
    px = corners.reshape(-1, 2).astype(float)[order]
    rad = np.clip(0.18 * cKDTree(px).query(px, k=2)[0][:, 1], 1.5, 5.0)
    return ids[order], refine_corners_symmetric(gray, px, rad)


def test_rosi_charuco_corners_match_full_frame_search(real_data):
    files = sorted(glob.glob(str(real_data("rosi-industrial-calibration") / "charuco_5x7/images/*.png")))
    assert len(files) == 16
    cb = charuco_board(BOARD)
    plain = cv2.aruco.CharucoDetector(cb)
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    full = cv2.aruco.CharucoDetector(cb, cv2.aruco.CharucoParameters(), params)
    moved, ours_total, plain_total = [], 0, 0
    for f in files:
        gray = cv2.imread(f, cv2.IMREAD_GRAYSCALE)
        det = detect_charuco(gray, BOARD)
        plain_ids = plain.detectBoard(gray)[1]
        n_plain = 0 if plain_ids is None else len(plain_ids)
        n_ours = det.n_points if det.usable else 0
        assert n_ours >= (n_plain if n_plain >= 6 else 0), f
        ours_total, plain_total = ours_total + n_ours, plain_total + n_plain
        ids, px = _full_frame(gray, full)
        if det.usable and len(ids):
            common, i0, i1 = np.intersect1d(ids, det.ids, return_indices=True)
            assert len(common) == len(ids), f  # every corner of the full-frame search is found
            moved.append(np.linalg.norm(px[i0] - det.pixels[i1], axis=1))
    m = np.concatenate(moved)
    assert np.median(m) < 0.005 and np.percentile(m, 95) < 0.02
    assert ours_total > plain_total  # markers the full-frame thresholds miss are found
