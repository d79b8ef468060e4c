"""Ground truth: dot ellipse centroids against the analytic conic centre; truth.json I/O."""

import json

import numpy as np
import pytest

from camchar.calib import PinholeBrown
from camchar.errors import InputError
from camchar.synth.poses import Pose
from camchar.synth.truth import SynthTruth, dot_centroids, feature_truth, load_truth
from camchar.targets import Board

PIN = PinholeBrown((640, 480), fx=500.0, fy=510.0, cx=322.0, cy=236.0)


def _conic_centre(cam, pose, centre, radius):
    """Centre of the image ellipse of a board circle under a pinhole camera (projective conic)."""
    K = cam.camera_matrix
    R = pose.rotation_matrix
    H = K @ np.column_stack([R[:, 0], R[:, 1], pose.tvec])
    x0, y0 = centre
    C = np.array([[1, 0, -x0], [0, 1, -y0], [-x0, -y0, x0**2 + y0**2 - radius**2]])
    Hi = np.linalg.inv(H)
    Ci = Hi.T @ C @ Hi
    return -np.linalg.solve(Ci[:2, :2], Ci[:2, 2])


def test_ellipse_centroid_matches_conic_centre_and_differs_from_centre():
    pose = Pose(np.array([0.7, -0.4, 0.1]), np.array([-0.05, -0.03, 0.25]))
    board = Board("dots", 4, 3, 0.03, dot_diameter_m=0.018)
    pts = board.object_points()
    got = dot_centroids(PIN, pose, pts, board.dot_diameter)
    want = np.array([_conic_centre(PIN, pose, p[:2], board.dot_diameter / 2) for p in pts])
    assert np.abs(got - want).max() < 2e-3
    centre = feature_truth(PIN, board, pose)["pixels"]
    shift = np.linalg.norm(got - centre, axis=1)
    assert shift.min() > 0.1  # the projected centre is not the ellipse centre under tilt
    # the offset grows with dot size (second order in the radius): halving the dot quarters it
    small = dot_centroids(PIN, pose, pts, board.dot_diameter / 2)
    ratio = np.linalg.norm(small - centre, axis=1) / shift
    assert np.allclose(ratio, 0.25, atol=0.02)


def test_frontal_dots_have_no_offset():
    board = Board("dots", 3, 3, 0.02)
    pose = Pose(np.zeros(3), np.array([-0.02, -0.02, 0.3]))
    t = feature_truth(PIN, board, pose)
    assert np.abs(t["centroid_pixels"] - t["pixels"]).max() < 1e-3


def test_visibility_flags():
    board = Board("chessboard", 9, 6, 0.03)
    pose = Pose(np.zeros(3), np.array([-0.35, -0.05, 0.4]))  # board hangs off the left edge
    t = feature_truth(PIN, board, pose)
    px = t["pixels"]
    assert t["visible"].any() and not t["visible"].all()
    assert np.all(px[t["visible"], 0] >= -0.5)
    assert np.all(px[~t["visible"], 0] < -0.5)


def test_truth_file_round_trip(tmp_path):
    board = Board("acircles", 4, 5, 0.02)
    pose = Pose(np.array([0.2, 0.1, 0.0]), np.array([-0.05, -0.04, 0.3]))
    view = {"image": "0001.png", "pose": pose, **feature_truth(PIN, board, pose)}
    truth = SynthTruth(PIN, board, [view], {"seed": 1})
    (tmp_path / "truth.json").write_text(json.dumps(truth.to_dict()))
    back = load_truth(tmp_path)
    assert back.camera == PIN and back.board == board
    v = back.views[0]
    assert np.array_equal(v["pose"].rvec, pose.rvec)
    assert np.allclose(v["pixels"], view["pixels"]) and np.allclose(v["centroid_pixels"], view["centroid_pixels"])
    assert back.image_paths() == [tmp_path / "0001.png"]


def test_truth_file_errors(tmp_path):
    p = tmp_path / "truth.json"
    p.write_text("{not json")
    with pytest.raises(InputError, match="not valid JSON"):
        load_truth(p)
    p.write_text('{"schema": "other"}')
    with pytest.raises(InputError, match="not a camchar synthetic truth file"):
        load_truth(p)
