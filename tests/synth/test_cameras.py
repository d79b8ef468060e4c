"""Camera presets: the eyecam's 92-degree diagonal field and its monotonic distortion."""

import numpy as np
import pytest

from camchar.errors import InputError
from camchar.synth.cameras import CAMERA_PRESETS, is_radially_monotonic, preset_camera, radial_mapping


def test_eyecam_geometry():
    cam = preset_camera("eyecam")
    assert cam.image_size == (768, 576)
    assert cam.param("fx") == cam.param("fy")
    assert (cam.param("cx"), cam.param("cy")) == (383.5, 287.5)
    fov = cam.field_of_view_deg()
    assert fov["diagonal"] == pytest.approx(92.0, abs=1e-6)
    # independent check: angle between the two corner rays (outer pixel edges)
    r = cam.unproject(np.array([[-0.5, -0.5], [767.5, 575.5]]))
    assert np.degrees(np.arccos(r[0] @ r[1])) == pytest.approx(92.0, abs=1e-6)
    # and the other diagonal
    r = cam.unproject(np.array([[767.5, -0.5], [-0.5, 575.5]]))
    assert np.degrees(np.arccos(r[0] @ r[1])) == pytest.approx(92.0, abs=1e-6)


def test_eyecam_strong_barrel_and_monotonic():
    cam = preset_camera("eyecam")
    k1, k2 = cam.param("k1"), cam.param("k2")
    assert k1 < 0
    # radial map r_d = r (1 + k1 r^2 + k2 r^4): derivative > 0 well past the image corner
    r_corner = np.tan(np.radians(46.0))
    r = np.linspace(0, 1.5 * r_corner, 5001)
    assert np.all(1 + 3 * k1 * r**2 + 5 * k2 * r**4 > 0)
    compression = 1 + k1 * r_corner**2 + k2 * r_corner**4
    assert compression < 0.85  # strong: > 15 % radial compression at the corner
    theta, radius = radial_mapping(cam)
    assert np.all(np.diff(theta) > 0) and np.all(np.diff(radius) > 0)
    assert np.degrees(theta[-1]) == pytest.approx(46.0, abs=1e-6)


@pytest.mark.parametrize("name", list(CAMERA_PRESETS))
def test_presets_monotonic_and_round_trip(name):
    cam = preset_camera(name)
    assert is_radially_monotonic(cam)
    px = cam.pixel_grid(32)
    circle = getattr(cam, "image_circle_px", lambda: None)()
    imaged = np.ones(len(px), bool)
    if circle is not None:  # a circular fisheye: pixels outside its image circle see nothing
        imaged = np.linalg.norm(px - [cam.param("cx"), cam.param("cy")], axis=1) < circle
        assert 0 < imaged.sum() < len(px)
        assert np.isnan(cam.unproject(px[~imaged])).all()
    back = cam.project(cam.unproject(px[imaged]))
    assert np.abs(back - px[imaged]).max() < 1e-6
    assert cam.meta["preset"] == name


def test_wide_fov():
    assert preset_camera("wide").field_of_view_deg()["diagonal"] == pytest.approx(125.0, abs=1e-6)


def test_unknown_preset():
    with pytest.raises(InputError, match="unknown camera preset"):
        preset_camera("nope")
