"""Detection accuracy and ordering on small synthetic eyecam sets with known truth."""

import cv2
import numpy as np
import pytest

from camchar.detect.board import detect_board
from camchar.detect.chessboard import detect_chessboard
from camchar.detect.ordering import canonical_order, symmetry_permutations
from camchar.synth.cameras import preset_camera
from camchar.synth.poses import Pose, sample_poses
from camchar.synth.render import Renderer, RenderSettings
from camchar.synth.truth import feature_truth
from camchar.targets import Board


@pytest.fixture(scope="module")
def eyecam():
    cam = preset_camera("eyecam")
    return cam, Renderer(cam, 3)


def _render_set(eyecam, board, n, seed, **kw):
    cam, r = eyecam
    rng = np.random.default_rng(seed)
    out = []
    for p in sample_poses(cam, board, n, seed=seed, **kw):
        out.append((r.render(board, p, RenderSettings(noise_dn=2.0), rng), feature_truth(cam, board, p)))
    return out


def test_chessboard_accuracy_and_order(eyecam):
    board = Board("chessboard", 9, 6, 0.026)
    errs = []
    for img, truth in _render_set(eyecam, board, 3, seed=11):
        det = detect_board(img, board)
        assert det.status == "found" and det.n_points == 54
        assert np.array_equal(det.object_points, board.object_points())
        errs.append(np.linalg.norm(det.pixels - truth["pixels"], axis=1))  # same ids: order is right
    e = np.concatenate(errs)
    assert np.median(e) < 0.06 and np.percentile(e, 95) < 0.2


def test_refinement_beats_opencv_alone(eyecam):
    board = Board("chessboard", 9, 6, 0.026)
    ours, plain = [], []
    for img, truth in _render_set(eyecam, board, 3, seed=12):
        ours.append(np.linalg.norm(detect_chessboard(img, 9, 6).pixels - truth["pixels"], axis=1))
        plain.append(np.linalg.norm(detect_chessboard(img, 9, 6, refine=None).pixels - truth["pixels"], axis=1))
    assert np.median(np.concatenate(ours)) < 0.8 * np.median(np.concatenate(plain))


def test_colour_rule_survives_half_turn(eyecam):
    # a 9x6 board (10x7 squares, corner squares of different colour) rolled by 180 degrees:
    # feature 0 is still the corner next to the black corner square
    cam, r = eyecam
    board = Board("chessboard", 9, 6, 0.026)
    centre = board.object_points().mean(0)
    R = np.array([[-1.0, 0, 0], [0, -1, 0], [0, 0, 1]])
    pose = Pose(np.array([0.0, 0.0, np.pi]), np.array([0, 0, 0.35]) - R @ centre)
    img = r.render(board, pose, RenderSettings(noise_dn=1.0))
    det = detect_board(img, board)
    truth = feature_truth(cam, board, pose)["pixels"]
    assert np.abs(det.pixels - truth).max() < 0.3


def test_dot_centroids_match_ellipse_centroid_not_centre(eyecam):
    board = Board("dots", 7, 5, 0.03)
    to_centroid, to_centre = [], []
    for img, truth in _render_set(eyecam, board, 3, seed=4, max_tilt_deg=55):
        det = detect_board(img, board)
        if not det.usable:
            continue
        to_centroid.append(np.linalg.norm(det.pixels - truth["centroid_pixels"], axis=1))
        to_centre.append(np.linalg.norm(det.pixels - truth["pixels"], axis=1))
    assert len(to_centroid) >= 2
    a, b = np.concatenate(to_centroid), np.concatenate(to_centre)
    assert np.median(a) < 0.05
    assert np.median(a) < 0.6 * np.median(b)  # the detector measures the ellipse centroid


def test_ellipse_refiner_and_acircles(eyecam):
    board = Board("acircles", 4, 11, 0.02)
    found = 0
    for img, truth in _render_set(eyecam, board, 3, seed=6):
        for refine in ("centroid", "ellipse"):
            det = detect_board(img, board, refine=refine)
            if det.usable:
                found += 1
                assert np.median(np.linalg.norm(det.pixels - truth["centroid_pixels"], axis=1)) < 0.08
    assert found >= 2


def test_charuco_partial_views_kept(eyecam):
    board = Board("charuco", 7, 5, 0.03)
    statuses = []
    for img, truth in _render_set(eyecam, board, 3, seed=2, partial=True):
        det = detect_board(img, board)
        statuses.append(det.status)
        if det.usable:
            assert truth["visible"][det.ids].all()
            assert np.array_equal(det.object_points, board.object_points()[det.ids])
            assert np.median(np.linalg.norm(det.pixels - truth["pixels"][det.ids], axis=1)) < 0.08
    assert "partial" in statuses and sum(s in ("found", "partial") for s in statuses) == 3


def test_symmetry_groups():
    assert len(symmetry_permutations(Board("chessboard", 9, 6, 1))) == 4  # id, half turn, 2 mirrors
    assert len(symmetry_permutations(Board("dots", 5, 5, 1))) == 8
    assert len(symmetry_permutations(Board("acircles", 4, 11, 1))) == 2  # no half turn


@pytest.mark.parametrize("pattern,cols,rows", [("dots", 4, 3), ("dots", 4, 4), ("acircles", 3, 4)])
def test_canonical_order_undoes_relabelling(pattern, cols, rows):
    board = Board(pattern, cols, rows, 0.01)
    theta = np.radians(20)
    rot = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    px = board.object_points()[:, :2] @ rot.T * 3000 + 100
    for p in symmetry_permutations(board):
        got = canonical_order(board, px[p])
        assert np.allclose(got, px)


def test_spline_grid_matches_scipy_interpolation():
    # the refinement's own cubic B-spline (OpenCV prefilter + per-corner weights) against an
    # independent implementation: scipy.ndimage's spline_filter + map_coordinates
    from scipy import ndimage

    from camchar.detect.refine import _spline_coefficients, _symmetric_grid

    rng = np.random.default_rng(5)
    img = cv2.GaussianBlur(rng.uniform(0, 255, (60, 70)), (0, 0), 1.2)
    c = np.array([[30.3, 25.7], [20.05, 40.9]])
    r = 4
    g, gdx, gdy = _symmetric_grid(_spline_coefficients(img), c, r)
    ref_coef = ndimage.spline_filter(img, order=3)
    dy, dx = np.mgrid[-r:r + 1, -r:r + 1]
    for n in range(len(c)):
        xs, ys = c[n, 0] + dx, c[n, 1] + dy
        ref = ndimage.map_coordinates(ref_coef, [ys.ravel(), xs.ravel()], order=3, prefilter=False)
        assert np.allclose(g[n].ravel(), ref, atol=1e-4)
        h = 1e-4
        fd = (ndimage.map_coordinates(ref_coef, [ys.ravel(), xs.ravel() + h], order=3, prefilter=False)
              - ndimage.map_coordinates(ref_coef, [ys.ravel(), xs.ravel() - h], order=3, prefilter=False)) / (2 * h)
        assert np.allclose(gdx[n].ravel(), fd, atol=1e-3)
        fdy = (ndimage.map_coordinates(ref_coef, [ys.ravel() + h, xs.ravel()], order=3, prefilter=False)
               - ndimage.map_coordinates(ref_coef, [ys.ravel() - h, xs.ravel()], order=3, prefilter=False)) / (2 * h)
        assert np.allclose(gdy[n].ravel(), fdy, atol=1e-3)
