"""Mfitvid imagecal files: the study's example round-trips verbatim; fits of central models; bad files."""

from importlib.resources import files

import numpy as np
import pytest

from camchar.calib import PinholeBrown, PolyAngle
from camchar.calib.formats import FORMATS_FOR_MODEL, read_model, write_model
from camchar.calib.formats.imagecal import (
    fit_polyangle, format_imagecal, imagecal_from_models, parse_imagecal, read_imagecal,
)
from camchar.errors import InputError, OutputExistsError

STUDY = files("camchar.pose") / "data" / "yellow_dot_first_order.imagecal.txt"


def test_study_example_round_trips_verbatim():
    text = STUDY.read_text()
    cal = read_imagecal(STUDY)
    assert format_imagecal(cal) == text
    assert len(cal.header) == 10 and all(h.startswith("#") for h in cal.header)
    assert "-0.0" in text.splitlines()[12]


def test_study_example_meaning():
    cal = read_imagecal(STUDY)
    assert len(cal.cameras) == 2
    for cam in cal.cameras:
        assert cam.n_terms == 10 and cam.origin == (383.5, 287.5) and cam.image_size == (768, 576)
        assert cam.az_coeffs[0] == 2.2e-3 and cam.az_coeffs[1] == 0.0
        assert cam.el_coeffs[1] == 2.3e-3 and cam.el_coeffs[0] == 0.0
        # 10 px right of the origin: azimuth +22 mrad; 10 px up (row - 10): inclination +23 mrad
        np.testing.assert_allclose(cam.angles(np.array([[393.5, 287.5], [383.5, 277.5]])), [[0.022, 0], [0, 0.023]],
                                   atol=1e-15)
    assert np.signbit(cal.cameras[1].el_coeffs[0])  # the file's -0.0 is kept


def test_polyangle_write_read_exact(tmp_path):
    rng = np.random.default_rng(3)
    deg = PolyAngle((640, 480), np.ones(14), np.ones(14)).exponents.sum(axis=1)
    scale = 1e-3 / 320.0 ** (deg - 1)  # angles of a lens (under a radian), every digit random
    cams = [PolyAngle((640, 480), rng.normal(size=14) * scale, rng.normal(size=14) * scale, origin=(320.25, 239.0))
            for _ in range(3)]
    p = tmp_path / "three.imagecal.txt"
    write_model(p, cams, "imagecal")
    back = read_imagecal(p, image_size=(640, 480)).cameras
    assert len(back) == 3
    for a, b in zip(cams, back):
        np.testing.assert_array_equal(a.params, b.params)
        assert a.origin == b.origin
    with pytest.raises(OutputExistsError):
        write_model(p, cams, "imagecal")
    write_model(p, cams, "imagecal", force=True)


def test_direction_signs_are_normalised_on_write():
    cam = PolyAngle((768, 576), [2e-3, 1e-4, 3e-7], [1e-5, 2.1e-3, -2e-7], col_sign=-1, row_sign=1)
    back = parse_imagecal(format_imagecal(imagecal_from_models(cam))).cameras[0]
    px = np.array([[10.0, 20.0], [700.0, 500.0], [383.5, 100.0]])
    np.testing.assert_allclose(back.angles(px), cam.angles(px), atol=1e-15)


def test_central_model_fit_error_in_header_and_returned(tmp_path):
    cam = PinholeBrown((768, 576), fx=1000.0, fy=1000.0, cx=383.5, cy=287.5, k1=-0.1)
    assert "imagecal" in FORMATS_FOR_MODEL(cam)
    info1 = write_model(tmp_path / "o1.imagecal.txt", cam, "imagecal", order=1)
    info3 = write_model(tmp_path / "o3.imagecal.txt", cam, "imagecal", order=3)
    e1, e3 = info1["approximation"][0], info3["approximation"][0]
    assert e3["max_px"] < e1["max_px"] / 10 and e3["max_px"] < 1.0
    text = (tmp_path / "o3.imagecal.txt").read_text()
    assert f"{e3['max_px']:.3g} px" in text and "mrad" in text
    assert sum(ln.startswith("#") for ln in text.splitlines()) == 10
    poly = read_model(tmp_path / "o3.imagecal.txt")
    # the file's polynomial reproduces the model's rays to the stated error
    px = cam.pixel_grid(32)
    ang = np.arccos(np.clip(np.sum(poly.unproject(px) * cam.unproject(px), axis=1), -1, 1))
    assert ang.max() * 1e3 <= e3["max_mrad"] * 1.01 + 1e-9


def test_fit_of_an_exact_polynomial_is_exact():
    truth = PolyAngle((768, 576), [2.2e-3, 0, 1e-7, 0, 2e-7, -1e-9, 0, -1e-9, 0],
                      [0, 2.3e-3, 0, 1e-7, 0, 0, -1e-9, 0, -1e-9])

    class Wrapped(PinholeBrown):  # a non-PolyAngle model with the polynomial's rays
        def unproject(self, pixels):
            return truth.unproject(pixels)

        def _project(self, pts, params):
            return truth._project(pts, truth.params)

    w = Wrapped((768, 576), fx=1, fy=1, cx=0, cy=0)
    poly, err = fit_polyangle(w, order=3)
    np.testing.assert_allclose(poly.params, truth.params, rtol=1e-6, atol=1e-15)
    assert err["max_mrad"] < 1e-6


@pytest.mark.parametrize(
    "text, line, msg",
    [
        ("# c\n  1 2\n 10 20\n 0.0 1e-3\n 2e-3\n", 5, "needs 2 values"),
        ("# c\n  1 2\n 10 20\n 0.0 1e-3\n 2e-3 abc\n", 5, "not a number"),
        ("# c\n  1 3\n 10 20\n 0.0 1e-3\n 2e-3 0\n", 5, "3 coefficient lines, found 2"),
        ("# c\n  2 2\n 10 20\n 0.0 1e-3\n 2e-3 0\n", 3, "origin line needs 4"),
        ("# c\n  x 2\n", 2, "integers"),
        ("# c\n  1 1\n 10 20\n# late\n 0 1\n", 4, "comment line after"),
    ],
)
def test_bad_files_name_file_and_line(tmp_path, text, line, msg):
    p = tmp_path / "bad.imagecal.txt"
    p.write_text(text)
    with pytest.raises(InputError, match=msg) as e:
        read_imagecal(p)
    assert e.value.line == line and e.value.path == str(p)


def test_image_size_kept_through_the_header(tmp_path):
    cam = PinholeBrown((800, 600), fx=900.0, fy=900.0, cx=420.0, cy=280.0)
    write_model(tmp_path / "c.imagecal.txt", cam, "imagecal")
    poly = read_model(tmp_path / "c.imagecal.txt")
    assert poly.image_size == (800, 600)
    np.testing.assert_allclose(poly.origin, (420.0, 280.0), atol=1e-9)


def test_every_order_from_one_design_is_its_own_least_squares_fit():
    """The orders export tries share one design (monomials and Gram matrix); each must equal
    the plain least-squares fit of that order's monomials alone (numpy.linalg.lstsq)."""
    from camchar.calib.formats.imagecal import grid_rays
    from camchar.calib.polyangle import angles_from_rays, monomial_exponents, monomials, n_monomials

    lens = PinholeBrown((1000, 750), fx=430.0, fy=431.0, cx=501.0, cy=372.0, k1=-0.25, k2=0.07, p1=1e-4, k3=-0.01)
    px, rays, _ = grid_rays(lens, 10.0)
    origin = lens.project(np.array([0.0, 0.0, 1.0]))
    uv = np.stack([px[:, 0] - origin[0], -(px[:, 1] - origin[1])], axis=-1)
    for order in (9, 3, 5, 7, 1):  # the highest first: the lower ones then come from its design
        poly, err = fit_polyangle(lens, order=order, step_px=10.0)
        ex = monomial_exponents(n_monomials(order))
        scale = 500.0  # offsets / half the image width: monomials of order 9 stay well-conditioned
        ref = np.linalg.lstsq(monomials(uv / scale, ex), angles_from_rays(rays), rcond=None)[0]
        ref /= (scale ** ex.sum(axis=1))[:, None]
        np.testing.assert_allclose(poly.az_coeffs, ref[:, 0], rtol=1e-7, atol=1e-17)
        np.testing.assert_allclose(poly.el_coeffs, ref[:, 1], rtol=1e-7, atol=1e-17)
        assert err["order"] == order and err["n_samples"] == len(px)
