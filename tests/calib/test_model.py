"""The camera-model interface: round trips, Jacobians against finite differences, dicts."""

import numpy as np
import pytest

from camchar.calib import MODELS, CameraModel, OpenCVRational, PinholeBrown, PolyAngle, model_from_dict
from camchar.errors import InputError


def _points(n=200, seed=0):
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-0.7, 0.7, n), rng.uniform(-0.5, 0.5, n), rng.uniform(0.8, 3.0, n)])


MODELS_UNDER_TEST = [
    PinholeBrown((768, 576), fx=300.0, fy=305.0, cx=380.0, cy=290.0, k1=-0.3, k2=0.1, p1=1e-3, p2=-2e-3, k3=-0.01),
    OpenCVRational((640, 480), fx=500.0, fy=498.0, cx=321.0, cy=238.0, k1=0.2, k2=-0.1, k4=0.3, k5=-0.05),
    PolyAngle((768, 576), [2.2e-3, 0, 1e-7, 0, 2e-7, -1e-9, 0, -1e-9, 0], [0, 2.3e-3, 0, 1e-7, 0, 0, -1e-9, 0, -1e-9]),
]


@pytest.mark.parametrize("cam", MODELS_UNDER_TEST, ids=lambda c: c.name)
def test_project_unproject_round_trip(cam):
    pts = _points()
    px = cam.project(pts)
    assert np.all(np.isfinite(px))
    rays = cam.unproject(px)
    np.testing.assert_allclose(np.linalg.norm(rays, axis=-1), 1.0, atol=1e-12)
    unit = pts / np.linalg.norm(pts, axis=1, keepdims=True)
    np.testing.assert_allclose(rays, unit, atol=1e-9)
    np.testing.assert_allclose(cam.project(rays * 2.5), px, atol=1e-7)


@pytest.mark.parametrize("cam", MODELS_UNDER_TEST, ids=lambda c: c.name)
def test_jacobians_match_finite_differences(cam):
    pts = _points(40, seed=1)
    px, d_pts, d_par = cam.project_jacobian(pts)
    for j in range(3):
        h = 1e-6
        a, b = pts.copy(), pts.copy()
        a[:, j] += h
        b[:, j] -= h
        fd = (cam.project(a) - cam.project(b)) / (2 * h)
        np.testing.assert_allclose(d_pts[:, :, j], fd, rtol=1e-5, atol=1e-4)
    p0 = cam.params
    for j in range(p0.size):
        # step chosen to move pixels by about 1e-3 px whatever the parameter's scale
        h = 1e-3 / max(np.abs(d_par[:, :, j]).max(), 1e-12)
        a, b = p0.copy(), p0.copy()
        a[j] += h
        b[j] -= h
        fd = (cam.with_params(a).project(pts) - cam.with_params(b).project(pts)) / (2 * h)
        scale = np.abs(fd).max() + 1e-9
        np.testing.assert_allclose(d_par[:, :, j] / scale, fd / scale, atol=1e-5)


@pytest.mark.parametrize("cam", MODELS_UNDER_TEST, ids=lambda c: c.name)
def test_dict_round_trip_and_registry(cam):
    d = cam.to_dict()
    assert d["model"] in MODELS
    back = model_from_dict(d)
    assert back == cam
    assert isinstance(back, CameraModel)
    pts = _points(10)
    np.testing.assert_array_equal(back.project(pts), cam.project(pts))


def test_points_behind_camera_are_nan():
    cam = MODELS_UNDER_TEST[0]
    px = cam.project(np.array([[0.0, 0.0, -1.0], [0.1, 0.1, 1.0]]))
    assert np.all(np.isnan(px[0])) and np.all(np.isfinite(px[1]))


def test_bad_models_are_rejected_clearly():
    with pytest.raises(InputError, match="unknown lens model"):
        model_from_dict({"model": "nope", "image_size": [10, 10], "params": {}})
    with pytest.raises(InputError, match="missing parameter"):
        model_from_dict({"model": "pinhole-brown", "image_size": [10, 10], "params": {"fx": 1.0}})
    with pytest.raises(InputError, match="finite"):
        PinholeBrown((10, 10), fx=float("nan"), fy=1.0, cx=1.0, cy=1.0)


def test_first_order_poly_is_angle_per_pixel():
    cam = PolyAngle.first_order((768, 576), ifov_x_rad=2.2e-3, ifov_y_rad=2.3e-3)
    assert cam.origin == (383.5, 287.5)
    az, el = cam.angles(np.array([[383.5 + 10, 287.5 - 20]]))[0]
    assert az == pytest.approx(0.022) and el == pytest.approx(0.046)
    # a ray up and to the right lands right of and above the origin
    px = cam.project(np.array([[0.1, -0.1, 1.0]]))[0]
    assert px[0] > 383.5 and px[1] < 287.5


def test_field_of_view_of_pinhole():
    cam = PinholeBrown((640, 480), fx=320.0, fy=320.0, cx=319.5, cy=239.5)
    fov = cam.field_of_view_deg()
    assert fov["horizontal"] == pytest.approx(2 * np.degrees(np.arctan(320 / 320)), rel=1e-6)


def test_distortion_derivatives_without_the_rational_denominator():
    # rational=False skips only the k4..k6 columns; everything else equals the general formula,
    # and the general formula's k derivatives match finite differences
    from camchar.calib.pinhole import distort_normalised

    rng = np.random.default_rng(3)
    xy = rng.uniform(-0.6, 0.6, (50, 2))
    k = np.array([-0.3, 0.1, 1e-3, -2e-3, 0.01, 0.0, 0.0, 0.0])
    full, fast = distort_normalised(xy, k, rational=True), distort_normalised(xy, k, rational=False)
    assert np.array_equal(full[0], fast[0]) and np.allclose(full[1], fast[1], rtol=0, atol=1e-15)
    assert np.allclose(full[2][:, :, :5], fast[2][:, :, :5], rtol=0, atol=1e-15)
    assert not fast[2][:, :, 5:].any() and np.abs(full[2][:, :, 5:]).max() > 0.01
    for j in range(8):
        h = np.zeros(8)
        h[j] = 1e-7
        num = (distort_normalised(xy, k + h)[0] - distort_normalised(xy, k - h)[0]) / 2e-7
        assert np.allclose(num, full[2][:, :, j], atol=1e-6), j
    # a non-zero k4 is never ignored
    k[5] = 0.05
    assert np.allclose(distort_normalised(xy, k, rational=False)[2], distort_normalised(xy, k)[2])
