"""Dot-centroid refinement on drawn dots with known centres, and the corner refinement's
convergence from a pixel off."""

import cv2
import numpy as np

from camchar.detect.refine import refine_corners_symmetric, refine_dots_centroid
from camchar.targets import Board


def _dots_image(board, centres, radius_px, shape=(240, 320), ss=8):
    """Dark anti-aliased discs on a light, slightly sloped background (supersampled ``ss`` x)."""
    H, W = shape
    big = np.full((H * ss, W * ss), 200, np.uint8)
    for c in centres:
        cv2.circle(big, (int(round((c[0] + 0.5) * ss - 0.5)), int(round((c[1] + 0.5) * ss - 0.5))),
                   int(round(radius_px * ss)), 40, -1, lineType=cv2.LINE_8)
    img = cv2.resize(big, (W, H), interpolation=cv2.INTER_AREA).astype(float)
    return img * (1 + 0.001 * np.arange(W))[None, :]  # vignetting-like slope: the ring plane takes it


def test_dot_centroids_and_an_edge_dot():
    board = Board("dots", 4, 3, 0.01)
    true = board.object_points()[:, :2] * 3000 + np.array([60.3, 50.7])  # 30 px pitch
    img = _dots_image(board, true, 7.5)
    start = true + np.random.default_rng(0).normal(0, 0.8, true.shape)
    out = refine_dots_centroid(img, board, start)
    assert np.abs(out - true).max() < 0.05
    shifted = true - np.array([58.0, 0.0])  # the first column's dots cut by the image's left edge
    img2 = _dots_image(board, shifted, 7.5)
    out2 = refine_dots_centroid(img2, board, shifted + 0.3)
    first_col = np.arange(0, board.n_points, board.cols)
    assert np.array_equal(out2[first_col], shifted[first_col] + 0.3)  # window outside the image: kept
    rest = np.setdiff1d(np.arange(board.n_points), first_col)
    assert np.abs(out2[rest] - shifted[rest]).max() < 0.05


def test_symmetric_corner_refinement_from_a_pixel_off():
    yy, xx = np.mgrid[0:60, 0:80].astype(float)
    true = np.array([[20.3, 18.6], [51.7, 40.2]])
    img = 120 + 80 * np.tanh(xx - true[0, 0]) * np.tanh(yy - true[0, 1]) * (xx < 36) \
        + 80 * np.tanh(xx - true[1, 0]) * np.tanh(yy - true[1, 1]) * (xx >= 36)
    out = refine_corners_symmetric(img, true + [[0.9, -0.7], [-0.8, 0.6]], radius_px=np.array([5.0, 5.0]))
    assert np.abs(out - true).max() < 0.01
