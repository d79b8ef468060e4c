"""Lenses outside the pinhole family: closed forms, round trips, fields, rendering and detection."""

from importlib import resources

import numpy as np
import pytest
import yaml

from camchar.calib import OpenCVFisheye, model_from_dict
from camchar.calib.diagnostics import projection_diff
from camchar.detect.chessboard import detect_chessboard
from camchar.synth import lenses
from camchar.synth.calibset import render_calibration_set
from camchar.synth.cameras import preset_camera
from camchar.synth.lenses import PROJECTIONS, RadialLens
from camchar.synth.poses import sample_poses
from camchar.synth.render import Renderer, RenderSettings
from camchar.synth.truth import feature_truth, load_truth
from camchar.targets import Board

NEW = ("fisheye150", "fisheye185", "stereographic", "eyecam-fisheye")
BOARD = Board("chessboard", 9, 6, 0.026)
THETA = np.radians(np.array([0.0, 1e-4, 5.0, 30.0, 45.0, 60.0, 80.0, 89.0]))


def test_projections_match_closed_forms():
    t = THETA
    assert np.allclose(lenses.perspective(t), np.tan(t))
    assert np.allclose(lenses.equidistant(t), t)
    assert np.allclose(lenses.stereographic(t), 2 * np.tan(t / 2))
    assert np.allclose(lenses.equisolid(t), 2 * np.sin(t / 2))
    assert np.allclose(lenses.orthographic(t), np.sin(t))
    k = (0.03, -0.002, 1e-4, -1e-5)
    assert np.allclose(lenses.kannala_brandt(t, k), t + k[0] * t**3 + k[1] * t**5 + k[2] * t**7 + k[3] * t**9)
    # special values: the horizon of a stereographic lens at 2 f, of an equisolid at sqrt(2) f
    assert lenses.stereographic(np.pi / 2) == pytest.approx(2.0)
    assert lenses.equisolid(np.pi / 2) == pytest.approx(np.sqrt(2.0))


def test_projections_against_each_other():
    t = THETA[1:]
    # Kannala-Brandt without coefficients is the equidistant projection
    assert np.array_equal(lenses.kannala_brandt(t, (0, 0, 0, 0)), lenses.equidistant(t))
    # half-angle identities: stereographic = 2 perspective(theta / 2), equisolid = 2 orthographic(theta / 2)
    assert np.allclose(lenses.stereographic(t), 2 * lenses.perspective(t / 2))
    assert np.allclose(lenses.equisolid(t), 2 * lenses.orthographic(t / 2))
    # all agree to first order near the axis, and order strictly off it (Kannala and Brandt 2006, fig. 1)
    small = np.radians(0.01)
    for p in PROJECTIONS.values():
        assert p.forward(small, (0.0,) * p.n_coeffs) / small == pytest.approx(1.0, abs=1e-7)
    order = [lenses.perspective, lenses.stereographic, lenses.equidistant, lenses.equisolid, lenses.orthographic]
    vals = np.array([f(t[1:]) for f in order])
    assert np.all(np.diff(vals, axis=0) < 0)


@pytest.mark.parametrize("name", list(PROJECTIONS))
def test_inverse_projections(name):
    p = PROJECTIONS[name]
    k = (-0.04, 0.004, 0.0, 0.0)[: p.n_coeffs]
    t = np.linspace(0.0, min(p.max_theta_rad, np.radians(175.0)) * 0.999, 200)
    assert np.allclose(p.inverse(p.forward(t, k), k), t, atol=1e-11)


def test_kb_lens_equals_opencv_fisheye():
    # an independent implementation of the same model: camchar.calib.fisheye
    k = (-0.04, 0.004, 0.001, -0.0005)
    a = RadialLens((1000, 750), "kannala-brandt", 500.0, 502.0, 499.0, 376.0, k=k)
    b = OpenCVFisheye((1000, 750), 500.0, 502.0, 499.0, 376.0, *k)
    rng = np.random.default_rng(0)
    rays = rng.normal(size=(500, 3))
    rays[:, 2] = np.abs(rays[:, 2]) + 0.2
    assert np.abs(a.project(rays) - b.project(rays)).max() < 1e-9
    d = projection_diff(a, b, rotate=False)
    assert d["max_px"] < 1e-6 and d["valid"] > 1000


@pytest.mark.parametrize("name", NEW)
def test_round_trip_over_whole_field(name):
    cam = preset_camera(name)
    # rays over the whole field, including beyond 90 degrees when the lens images them
    theta_max = min(cam.max_theta_rad, np.radians(170.0))
    th = np.linspace(0.0, theta_max, 60)
    ph = np.linspace(-np.pi, np.pi, 37)
    tt, pp = np.meshgrid(th, ph)
    rays = np.stack([np.sin(tt) * np.cos(pp), np.sin(tt) * np.sin(pp), np.cos(tt)], -1).reshape(-1, 3)
    back = cam.unproject(cam.project(rays))
    assert np.abs(back - rays).max() < 1e-9
    px = cam.pixel_grid(16)
    rays_px = cam.unproject(px)
    ok = np.all(np.isfinite(rays_px), axis=1)
    assert np.abs(cam.project(rays_px[ok]) - px[ok]).max() < 1e-7
    if name == "fisheye185":
        assert np.degrees(th.max()) == pytest.approx(92.5)
        assert (rays[:, 2] < 0).sum() > 0  # some of the rays tested are behind the image plane
        beyond = np.array([[np.sin(np.radians(93.0)), 0.0, np.cos(np.radians(93.0))]])
        assert np.isnan(cam.project(beyond)).all()  # outside the image circle
    else:
        assert ok.all()


def test_fields_as_in_data_file():
    text = resources.files("camchar.synth").joinpath("data/cameras.yaml").read_text()
    spec = yaml.safe_load(text)
    for name in NEW:
        stated = spec[name].get("diagonal_fov_deg", spec[name].get("field_deg"))
        fov = preset_camera(name).field_of_view_deg()
        assert fov["diagonal"] == pytest.approx(stated, abs=1e-9)
    # the circular fisheye: the whole 185-degree circle lies inside the frame
    fe = preset_camera("fisheye185")
    assert fe.field_of_view_deg() == pytest.approx({"horizontal": 185.0, "vertical": 185.0, "diagonal": 185.0})
    assert 2 * fe.image_circle_px() == pytest.approx(740.0) and 740 < min(fe.image_size)
    # below 180 degrees the field equals the base definition (angle between the edge rays)
    cam = preset_camera("stereographic")
    base = super(RadialLens, cam).field_of_view_deg()
    assert cam.field_of_view_deg() == pytest.approx(base, abs=1e-9)
    # the eyecam-fisheye has the eyecam's sensor and field, not its lens
    eye, eq = preset_camera("eyecam"), preset_camera("eyecam-fisheye")
    assert eq.image_size == eye.image_size and eq.projection == "equisolid"
    assert projection_diff(eye, eq)["max_px"] > 1.0  # same field, another radial profile


@pytest.mark.parametrize("name", NEW)
def test_model_dict_round_trip(name):
    cam = preset_camera(name)
    again = model_from_dict(cam.to_dict())
    assert again == cam and again.meta == cam.meta
    assert again.field_of_view_deg() == cam.field_of_view_deg()


def test_fisheye185_poses_reach_the_circle_edge():
    cam = preset_camera("fisheye185")
    poses = sample_poses(cam, BOARD, 9, seed=1)
    centre, radius = np.array([cam.param("cx"), cam.param("cy")]), cam.image_circle_px()
    reach = []
    for p in poses:
        t = feature_truth(cam, BOARD, p)
        assert t["visible"].all()
        assert np.linalg.norm(t["pixels"] - centre, axis=1).max() < radius
        pc = BOARD.object_points() @ p.rotation_matrix.T + p.tvec
        reach.append(np.degrees(np.arctan2(np.hypot(pc[:, 0], pc[:, 1]), pc[:, 2])).max())
    assert max(reach) > 80.0  # boards at the edge of the circle, not only near the axis


@pytest.mark.parametrize("name", NEW)
def test_partial_views_cut_by_the_frame_or_circle(name):
    cam = preset_camera(name)
    poses = sample_poses(cam, BOARD, 6, seed=2, partial=True)
    n_vis = [int(feature_truth(cam, BOARD, p)["visible"].sum()) for p in poses]
    assert min(n_vis) < BOARD.n_points and max(n_vis) == BOARD.n_points
    if name == "fisheye185":  # a board cut by the image circle shows corners beyond 90 degrees
        theta = []
        for p in poses:
            t = feature_truth(cam, BOARD, p)
            pc = BOARD.object_points()[t["visible"]] @ p.rotation_matrix.T + p.tvec
            theta.append(np.degrees(np.arctan2(np.hypot(pc[:, 0], pc[:, 1]), pc[:, 2])).max())
            assert np.all(np.isfinite(t["pixels"][t["visible"]]))
        assert 90.0 < max(theta) <= 92.5


def test_fisheye185_renders_beyond_90_degrees_and_dark_outside():
    cam = preset_camera("fisheye185")
    poses = sample_poses(cam, BOARD, 9, seed=1)
    r = Renderer(cam, supersample=1)
    behind = r.rays[..., 2] < 0  # samples whose rays point behind the image plane
    assert behind.sum() > 1000
    hits = [np.isfinite(r.board_coordinates(p)[0][behind]).sum() for p in poses]
    assert max(hits) > 0  # some board is seen along rays more than 90 degrees off the axis
    img = r.render(BOARD, poses[0], RenderSettings(noise_dn=0.0, blur_px=0.0, vignetting=0.0))
    rr, cc = np.mgrid[0:img.shape[0], 0:img.shape[1]]
    dist = np.hypot(cc - cam.param("cx"), rr - cam.param("cy"))
    assert np.all(img[dist > cam.image_circle_px() + 1] == 0)
    assert np.all(img[dist < cam.image_circle_px() - 1] >= 30)  # background or board inside


def test_truth_file_round_trip(tmp_path):
    cam = preset_camera("fisheye185")
    truth = render_calibration_set(cam, BOARD, 1, 3, tmp_path, supersample=1)
    again = load_truth(tmp_path)
    assert again.camera == cam and again.camera.to_dict() == cam.to_dict()
    assert np.array_equal(again.views[0]["pixels"], truth.views[0]["pixels"])
    assert again.views[0]["visible"].all()


@pytest.mark.slow
@pytest.mark.parametrize("name", ["fisheye185", "stereographic"])
def test_detected_corners_match_truth(name):
    cam = preset_camera(name)
    pose = sample_poses(cam, BOARD, 2, seed=3)[1]  # aimed at a corner: far off the axis
    img = Renderer(cam, supersample=3).render(BOARD, pose, RenderSettings())
    det = detect_chessboard(img, BOARD.cols, BOARD.rows)
    assert det.status == "found" and len(det.ids) == BOARD.n_points, det.reason
    err = np.linalg.norm(det.pixels - feature_truth(cam, BOARD, pose)["pixels"][det.ids], axis=1)
    assert np.sqrt(np.mean(err**2)) < 0.1 and err.max() < 0.3
