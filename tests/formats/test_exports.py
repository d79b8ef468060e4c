"""Exports read back by OpenCV and mrcal project exactly like camchar's model (1e-6 px)."""

import importlib

import cv2
import numpy as np
import pytest

from camchar.calib import OpenCVRational, PinholeBrown, PolyAngle
from camchar.calib.formats import FORMATS_FOR_MODEL, read_model, sniff_format, write_model
from camchar.errors import InputError

BROWN = PinholeBrown((768, 576), fx=310.0, fy=305.0, cx=380.2, cy=290.7, k1=-0.28, k2=0.08, p1=1e-3, p2=-5e-4, k3=-0.01)
RATIONAL = OpenCVRational((1280, 960), fx=900.0, fy=901.0, cx=641.0, cy=479.0, k1=0.3, k2=-0.05, p1=2e-4, p2=1e-4,
                          k3=0.01, k4=0.5, k5=-0.02, k6=0.003)


def _points(n=300, seed=0):
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-0.6, 0.6, n), rng.uniform(-0.45, 0.45, n), rng.uniform(0.9, 4.0, n)])


def _read_opencv(path):
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    K = fs.getNode("camera_matrix").mat()
    D = fs.getNode("distortion_coefficients").mat()
    size = (int(fs.getNode("image_width").real()), int(fs.getNode("image_height").real()))
    model = fs.getNode("distortion_model").string()
    fs.release()
    return K, D, size, model


@pytest.mark.parametrize("cam, dm", [(BROWN, "plumb_bob"), (RATIONAL, "rational_polynomial")],
                         ids=["brown", "rational"])
def test_opencv_yaml_projects_like_camchar(tmp_path, cam, dm):
    p = tmp_path / "cam.opencv.yaml"
    write_model(p, cam, "opencv")
    K, D, size, model = _read_opencv(p)
    assert size == cam.image_size and model == dm
    pts = _points()
    ref, _ = cv2.projectPoints(pts, np.zeros(3), np.zeros(3), K, D)
    np.testing.assert_allclose(ref.reshape(-1, 2), cam.project(pts), atol=1e-6)
    assert sniff_format(p) == "opencv" and read_model(p) == cam


@pytest.mark.parametrize("cam", [BROWN, RATIONAL], ids=["brown", "rational"])
def test_mrcal_cameramodel_projects_like_camchar(tmp_path, cam):
    mrcal = pytest.importorskip("mrcal")
    p = tmp_path / "cam.cameramodel"
    write_model(p, cam, "mrcal")
    m = mrcal.cameramodel(str(p))
    assert m.intrinsics()[0] == {"pinhole-brown": "LENSMODEL_OPENCV5", "opencv-rational": "LENSMODEL_OPENCV8"}[cam.name]
    pts = _points(seed=1)
    np.testing.assert_allclose(mrcal.project(pts, *m.intrinsics()), cam.project(pts), atol=1e-6)
    assert read_model(p) == cam


@pytest.mark.parametrize("cam", [BROWN, RATIONAL], ids=["brown", "rational"])
def test_ros_yaml_round_trip_and_projection(tmp_path, cam):
    import yaml

    p = tmp_path / "cam.ros.yaml"
    write_model(p, cam, "ros", camera_name="eyecam")
    d = yaml.safe_load(p.read_text())
    assert d["camera_name"] == "eyecam" and d["image_width"] == cam.image_size[0]
    K = np.array(d["camera_matrix"]["data"]).reshape(3, 3)
    D = np.array(d["distortion_coefficients"]["data"])
    P = np.array(d["projection_matrix"]["data"]).reshape(3, 4)
    np.testing.assert_array_equal(P[:, :3], K)
    np.testing.assert_array_equal(np.array(d["rectification_matrix"]["data"]), np.eye(3).ravel())
    pts = _points(seed=2)
    ref, _ = cv2.projectPoints(pts, np.zeros(3), np.zeros(3), K, D)
    np.testing.assert_allclose(ref.reshape(-1, 2), cam.project(pts), atol=1e-6)
    assert sniff_format(p) == "ros" and read_model(p) == cam


def test_json_round_trip(tmp_path):
    for cam in (BROWN, RATIONAL, PolyAngle.first_order((768, 576), 2.2e-3, 2.3e-3)):
        p = tmp_path / f"{cam.name}.json"
        write_model(p, cam, "json")
        assert sniff_format(p) == "json" and read_model(p) == cam


def test_formats_for_models_and_refusals(tmp_path):
    poly = PolyAngle.first_order((768, 576), 2.2e-3, 2.3e-3)
    assert FORMATS_FOR_MODEL(poly) == ["imagecal", "json"]
    assert FORMATS_FOR_MODEL(BROWN) == ["imagecal", "opencv", "mrcal", "ros", "json"]
    with pytest.raises(InputError, match="cannot be written as opencv"):
        write_model(tmp_path / "x.yaml", poly, "opencv")
    with pytest.raises(InputError, match="unknown format"):
        write_model(tmp_path / "x.yaml", poly, "matlab")
    bad = tmp_path / "bad.opencv.yaml"
    bad.write_text("%YAML:1.0\n---\nimage_width: 10\n")
    with pytest.raises(InputError, match="camera_matrix"):
        read_model(bad)


def _fisheye():
    try:
        return importlib.import_module("camchar.calib.fisheye").OpenCVFisheye
    except (ModuleNotFoundError, AttributeError):
        pytest.skip("camchar.calib.fisheye (OpenCVFisheye) not available yet")


def test_fisheye_exports(tmp_path):
    cls = _fisheye()
    from camchar.calib.model import model_from_dict

    cam = model_from_dict({"model": "opencv-fisheye", "image_size": [768, 576],
                           "params": dict(fx=250.0, fy=251.0, cx=383.0, cy=288.0,
                                          k1=0.05, k2=-0.01, k3=0.002, k4=-1e-4)})
    assert isinstance(cam, cls)
    assert FORMATS_FOR_MODEL(cam) == ["imagecal", "opencv", "ros", "json"]  # mrcal has no such lens model
    p = tmp_path / "fish.opencv.yaml"
    write_model(p, cam, "opencv")
    K, D, size, model = _read_opencv(p)
    assert model == "fisheye"
    pts = _points(seed=3)
    ref, _ = cv2.fisheye.projectPoints(pts.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), K, D.reshape(-1))
    np.testing.assert_allclose(ref.reshape(-1, 2), cam.project(pts), atol=1e-6)
    assert read_model(p) == cam
    q = tmp_path / "fish.ros.yaml"
    write_model(q, cam, "ros")
    assert read_model(q) == cam
    with pytest.raises(InputError, match="mrcal"):
        write_model(tmp_path / "f.cameramodel", cam, "mrcal")


def _mrcal_model():
    try:
        return importlib.import_module("camchar.calib.mrcal_model").MrcalModel
    except (ModuleNotFoundError, AttributeError):
        pytest.skip("camchar.calib.mrcal_model (MrcalModel) not available yet")


def test_mrcal_models_native_and_as_opencv(tmp_path):
    mrcal = pytest.importorskip("mrcal")
    MrcalModel = _mrcal_model()
    lm = "LENSMODEL_SPLINED_STEREOGRAPHIC_order=3_Nx=8_Ny=6_fov_x_deg=100"
    n = mrcal.lensmodel_num_params(lm)
    rng = np.random.default_rng(5)
    spl = MrcalModel((768, 576), lm, np.r_[[300.0, 300.0, 383.5, 287.5], rng.normal(0, 0.01, n - 4)])
    assert FORMATS_FOR_MODEL(spl) == ["imagecal", "mrcal", "json"]
    p = tmp_path / "spl.cameramodel"
    write_model(p, spl, "mrcal")
    back = read_model(p)
    assert back.name == "mrcal" and back.to_dict()["lensmodel"] == lm
    np.testing.assert_allclose(back.params, spl.params, rtol=1e-9)  # mrcal writes 10 significant digits
    pts = _points(seed=4)
    m = mrcal.cameramodel(str(p))
    np.testing.assert_allclose(mrcal.project(pts, *m.intrinsics()), spl.project(pts), atol=1e-6)
    info = write_model(tmp_path / "spl.imagecal.txt", spl, "imagecal", order=3)
    assert info["approximation"][0]["source_model"] == "mrcal"
    # an mrcal OPENCV8 model is also an OpenCV rational model
    o8 = MrcalModel((1280, 960), "LENSMODEL_OPENCV8", RATIONAL.params)
    assert FORMATS_FOR_MODEL(o8) == ["imagecal", "opencv", "mrcal", "ros", "json"]
    y = tmp_path / "o8.opencv.yaml"
    write_model(y, o8, "opencv")
    K, D, size, model = _read_opencv(y)
    ref, _ = cv2.projectPoints(pts, np.zeros(3), np.zeros(3), K, D)
    np.testing.assert_allclose(ref.reshape(-1, 2), o8.project(pts), atol=1e-6)
    write_model(tmp_path / "o8.cameramodel", o8, "mrcal")
    assert read_model(tmp_path / "o8.cameramodel") == RATIONAL
