"""ChArUco marker search (camchar.detect.charuco): the downscaled passes keep the corners as
accurate as a full-resolution search, small markers are still all found, and a fisheye's
partial views lose no corner against OpenCV's plain CharucoDetector."""

import cv2
import numpy as np
import pytest

import camchar.detect.charuco as ch
from camchar.calib import PinholeBrown
from camchar.detect.charuco import detect_charuco, find_markers
from camchar.synth.cameras import preset_camera
from camchar.synth.patterns import charuco_board
from camchar.synth.poses import sample_poses
from camchar.synth.render import Renderer, RenderSettings
from camchar.synth.truth import feature_truth
from camchar.targets import Board

#: the geometry of the real rosi-industrial-calibration board (5 x 7 squares, DICT_6X6_250)
ROSI = Board("charuco", 4, 6, 0.036195, marker_size_m=0.018256)
#: a board of few, large markers (5 x 4 squares)
LARGE = Board("charuco", 4, 3, 0.05, marker_size_m=0.035)
#: large enough for the half-size first pass (HALF_SIZE_FROM_PX)
CAM = PinholeBrown((1024, 768), fx=950.0, fy=950.0, cx=511.5, cy=383.5, k1=-0.08)


def _render(cam, board, n, seed, **kw):
    r = Renderer(cam, 2)
    rng = np.random.default_rng(seed)
    return [(r.render(board, p, RenderSettings(noise_dn=2.0), rng), feature_truth(cam, board, p))
            for p in sample_poses(cam, board, n, seed=seed, **kw)]


def _plain_corners(img, board):
    _, ids, _, _ = cv2.aruco.CharucoDetector(charuco_board(board)).detectBoard(img)
    return 0 if ids is None else len(ids)


@pytest.fixture(scope="module")
def large_markers():
    """Two 1024x768 views with markers of about 80-130 px, and their truth."""
    return _render(CAM, LARGE, 2, seed=7, fill=(0.7, 0.85), max_tilt_deg=30)


def test_large_markers_kept_from_the_half_size_pass(large_markers, monkeypatch):
    half, errs = [], []
    for img, truth in large_markers:
        det = detect_charuco(img, LARGE)
        assert det.status == "found" and det.meta["path"] == "cheap pass" and det.meta["scale"] == 2
        half.append(det.pixels)
        errs.append(np.linalg.norm(det.pixels - truth["pixels"][det.ids], axis=1))
    e = np.concatenate(errs)
    assert np.median(e) < 0.03 and np.percentile(e, 95) < 0.07
    monkeypatch.setattr(ch, "HALF_SIZE_FROM_PX", 10**6)  # the same search at full resolution
    for (img, _), px in zip(large_markers, half):
        det = detect_charuco(img, LARGE)
        assert det.status == "found" and det.meta["scale"] == 1
        # the markers only seed the corners: the corners do not depend on where they came from
        assert np.abs(det.pixels - px).max() < 0.005


def test_downscaled_search_finds_dropped_markers(large_markers):
    img, _ = large_markers[0]
    geo = ch._geo(LARGE)
    markers, _ = find_markers(img, LARGE)
    assert len(markers) == 10
    drop = sorted(markers)[::3]
    kept = {i: q for i, q in markers.items() if i not in drop}
    rows, quads, _ = ch._predict(geo, kept)
    assert sorted(geo.ids[rows].tolist()) == drop
    got, f = ch._search_round(img, geo, quads)
    assert f >= 2  # markers of 80+ px keep MIN_CELL_PX per cell at half size or less
    assert set(drop) <= set(got)
    # unrefined corners are within a downscaled pixel of the first pass's, and the same once
    # refined at full resolution
    assert max(np.abs(got[i] - markers[i]).max() for i in drop) <= f + 0.5
    refined = [ch._refine_marker_corners(img, np.stack([m[i] for i in drop]), geo.cells) for m in (got, markers)]
    assert np.abs(refined[0] - refined[1]).max() < 0.05


def test_small_markers_all_found():
    # markers of about 15-22 px, 2 px per bit cell or less at half size: that pass misses
    # some, the full-resolution searches find every corner (as OpenCV's plain detector does)
    views = _render(CAM, ROSI, 3, seed=3, fill=(0.25, 0.3), max_tilt_deg=30)
    errs = []
    for img, truth in views:
        det = detect_charuco(img, ROSI)
        assert det.meta["path"] in ("searched", "full frame")
        assert det.status == "found" and det.n_points == _plain_corners(img, ROSI) == truth["visible"].sum()
        errs.append(np.linalg.norm(det.pixels - truth["pixels"][det.ids], axis=1))
    e = np.concatenate(errs)
    assert np.median(e) < 0.04 and np.percentile(e, 95) < 0.09


def test_fisheye_partial_views_lose_no_corner():
    # 160 degree stereographic lens: a homography of the whole board would mispredict the
    # markers far from the ones seen; the predictions from the nearest markers do not
    board = Board("charuco", 9, 6, 0.03)
    cam = preset_camera("stereographic")
    views = _render(cam, board, 6, seed=3, partial=True, fill=(0.5, 0.9))
    paths = set()
    for img, truth in views:
        det = detect_charuco(img, board)
        paths.add(det.meta["path"])
        assert det.n_points >= _plain_corners(img, board)
        if det.usable:
            assert np.median(np.linalg.norm(det.pixels - truth["pixels"][det.ids], axis=1)) < 0.06
    assert "searched" in paths


def test_no_board_searches_the_full_frame():
    img = np.random.default_rng(0).integers(60, 200, (480, 640), dtype=np.uint8)
    det = detect_charuco(img, ROSI)
    assert det.status == "not-found" and det.meta["path"] == "full frame" and det.meta["markers"] == 0


def test_area_average_maps_back_to_pixel_centres():
    # a bright block's centroid at full resolution equals its centroid at half size mapped by
    # (c + 0.5) f - 0.5: the geometry _aruco uses for marker corners found downscaled
    img = np.zeros((64, 80), np.uint8)
    img[10:30, 20:44] = 200  # whole 2 x 2 blocks: mass and centroid carried exactly
    ys, xs = np.nonzero(img)
    small = ch._downscale(img, 2).astype(float)
    yy, xx = np.mgrid[:small.shape[0], :small.shape[1]]
    c_small = np.array([(xx * small).sum(), (yy * small).sum()]) / small.sum()
    assert np.allclose((c_small + 0.5) * 2 - 0.5, [xs.mean(), ys.mean()])
    assert ch._downscale(np.zeros((7, 9), np.uint8), 2).shape == (3, 4)
