"""Real photos: camchar's OpenCV-model fit against cv2.calibrateCamera run directly on the same corners."""

import numpy as np
import pytest

from camchar.calib.calibrate import calibrate
from camchar.calib.inputs import from_detections
from camchar.detect import Detection, DetectionSet
from camchar.targets import Board


def _detect_sb(folder, pattern, cols, rows):
    import cv2

    views = []
    for p in sorted(folder.glob(pattern)):
        img = cv2.imread(str(p), cv2.IMREAD_GRAYSCALE)
        ok, corners = cv2.findChessboardCornersSB(img, (cols, rows))
        if not ok:
            views.append(Detection(p.name, "not-found", reason="findChessboardCornersSB failed"))
            continue
        b = Board("chessboard", cols, rows, 0.03)
        views.append(Detection(p.name, "found", image_size=(img.shape[1], img.shape[0]), ids=np.arange(cols * rows),
                               pixels=corners.reshape(-1, 2), object_points=b.object_points()))
    return DetectionSet(Board("chessboard", cols, rows, 0.03), views)


@pytest.mark.slow
@pytest.mark.real
def test_opencv_stereo_left_matches_direct_opencv(real_data):
    import cv2

    folder = real_data("opencv-stereo-9x6")
    dets = _detect_sb(folder, "left*.jpg", 9, 6)
    data, rejected = from_detections(dets, str(folder))
    assert data.n_views >= 12
    res = calibrate(data, ["heikkila", "opencv5", "poly3"], rejected=rejected, cross_validate=False)
    ours = res.fits["opencv5"]
    # OpenCV directly on the very points camchar's fit used (after its outlier screening)
    used = ours.data
    obj = [used.object_points[m].astype(np.float32) for _, m in used.views()]
    img = [used.pixels[m].astype(np.float32) for _, m in used.views()]
    rms, K, D, _, _ = cv2.calibrateCamera(obj, img, used.image_size, None, None)
    np.testing.assert_allclose(ours.model.params[:4], [K[0, 0], K[1, 1], K[0, 2], K[1, 2]], rtol=1e-3)
    np.testing.assert_allclose(ours.model.params[4:], np.ravel(D)[:5], atol=1e-3)
    assert ours.rms_per_point_px == pytest.approx(rms, rel=1e-3)  # OpenCV's RMS is per point
    assert len(ours.outliers) < 0.1 * data.n_points
    sd = ours.param_std
    assert np.all(sd[:4] > 0) and np.all(sd[:4] < 5)
    assert ours.rms_per_point_px < 0.5
    assert res.fits["heikkila"].model.params[0] == pytest.approx(ours.model.params[0], rel=0.01)


# --- camchar's own detection on more sets, OpenCV run directly on the same screened points ---------
def _cv_lists(d, dtype=np.float32):
    obj = [d.object_points[m].astype(dtype).reshape(-1, 1, 3) for _, m in d.views()]
    img = [d.pixels[m].astype(dtype).reshape(-1, 1, 2) for _, m in d.views()]
    return obj, img


def _camchar(paths, board, models):
    from camchar.detect import detect_images

    dets = detect_images(paths, board, workers=2)
    data, rejected = from_detections(dets, "real")
    return calibrate(data, models, rejected=rejected, cross_validate=False, n_views_total=len(dets.views))


def _same_as_direct_opencv5(fr, rtol=1e-3):
    import cv2

    obj, img = _cv_lists(fr.data)
    rms, K, D, _, _ = cv2.calibrateCamera(obj, img, fr.data.image_size, None, None)
    np.testing.assert_allclose(fr.model.params[:4], [K[0, 0], K[1, 1], K[0, 2], K[1, 2]], rtol=rtol)
    assert fr.rms_per_point_px == pytest.approx(rms, rel=1e-3)
    return rms


@pytest.mark.slow
@pytest.mark.real
def test_bouguet_subset_opencv5_matches_direct_opencv(real_data):
    folder = real_data("bouguet-calib-example")
    paths = sorted(folder.glob("*.tif"))[::2]  # 10 of 20 views
    res = _camchar(paths, Board("chessboard", 13, 12, 0.030), ["heikkila", "opencv5"])
    assert res.data_summary["n_views_used"] == 10
    rms = _same_as_direct_opencv5(res.fits["opencv5"])
    assert rms < 0.3
    assert res.fits["heikkila"].model.params[0] == pytest.approx(res.fits["opencv5"].model.params[0], rel=0.005)


@pytest.mark.slow
@pytest.mark.real
def test_rosi_charuco_partial_views_match_direct_opencv(real_data):
    folder = real_data("rosi-industrial-calibration") / "charuco_5x7" / "images"
    board = Board("charuco", 4, 6, 0.036195, marker_size_m=0.018256)
    res = _camchar(sorted(folder.glob("*.png")), board, ["heikkila", "opencv5"])
    fr = res.fits["opencv5"]
    counts = np.bincount(fr.data.view)
    assert fr.data.n_views >= 12 and counts.min() < board.n_points  # partial views are used
    _same_as_direct_opencv5(fr)
    assert any("corners" in r["reason"] for r in res.data_summary["rejected"])  # the view with too few


@pytest.mark.slow
@pytest.mark.real
def test_rosi_circle_grid_gets_the_ellipse_correction_and_matches_opencv(real_data):
    folder = real_data("rosi-industrial-calibration") / "mcircle_10x10" / "images"
    res = _camchar(sorted(folder.glob("*.png")), Board("dots", 10, 10, 0.0254), ["heikkila", "opencv5", "poly1"])
    cb = res.fits["heikkila"].extra["circle_bias"]
    assert cb is not None and cb["mean_px"] > 0
    _same_as_direct_opencv5(res.fits["opencv5"])  # on the bias-corrected centres camchar used
    # the first-order angle model keeps its scale: on raw angle residuals it slid to an angle
    # per pixel of 8e-8 rad with the boards 3 km away (the control below)
    heik, p1 = res.fits["heikkila"], res.fits["poly1"]
    assert p1.extra["solver"]["status"] == 1 and p1.extra["validity"]["valid"]
    assert 0.5 < p1.model.central_ifov()[0] * heik.model.params[0] < 1.5
    assert 0.5 < np.median(p1.rt_cam_board[:, 5]) / np.median(heik.rt_cam_board[:, 5]) < 2
    from camchar.calib.polyangle import PolyAngle

    data = p1.data
    raw_ifov = PolyAngle.central_ifov
    try:
        PolyAngle.central_ifov = lambda self: (1.0, np.zeros(self.params.size))
        raw = calibrate(data, ["poly1"], cross_validate=False).fits["poly1"]
    finally:
        PolyAngle.central_ifov = raw_ifov
    assert abs(raw.model.params[0]) * heik.model.params[0] < 0.01 or not raw.extra["validity"]["valid"]
    assert p1.rms_per_point_px < raw.rms_per_point_px


@pytest.mark.slow
@pytest.mark.real
def test_ocamcalib_fish2_fisheye_matches_direct_opencv_and_drops_the_duplicate(real_data):
    import cv2

    folder = real_data("ocamcalib-fisheye") / "fish_2"
    names = ["Fisheye2_1", "Fisheye2_16", "Fisheye2_2", "Fisheye2_4", "Fisheye2_6", "Fisheye2_8", "Fisheye2_10",
             "Fisheye2_12", "Fisheye2_14"]
    res = _camchar([folder / f"{n}.jpg" for n in names], Board("chessboard", 8, 6, 0.117), ["heikkila", "fisheye"])
    assert res.data_summary["screening_model"] == "fisheye"
    dup = [r for r in res.data_summary["rejected"] if r["image"].endswith("Fisheye2_16.jpg")]
    assert dup and "duplicate of" in dup[0]["reason"]
    fr = res.fits["fisheye"]
    obj, img = _cv_lists(fr.data, np.float64)
    w, h = fr.data.image_size
    K0 = np.array([[w / 3.5, 0, w / 2], [0, w / 3.5, h / 2], [0, 0, 1.0]])  # a generic guess, not camchar's
    rms, K, D, _, _ = cv2.fisheye.calibrate(
        obj, img, (w, h), K0, np.zeros((4, 1)),
        flags=(cv2.fisheye.CALIB_USE_INTRINSIC_GUESS | cv2.fisheye.CALIB_RECOMPUTE_EXTRINSIC
               | cv2.fisheye.CALIB_FIX_SKEW),
        criteria=(cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 200, 1e-12))
    np.testing.assert_allclose(fr.model.params[:4], [K[0, 0], K[1, 1], K[0, 2], K[1, 2]], rtol=1e-3)
    assert fr.rms_per_point_px == pytest.approx(rms, rel=1e-2)
    assert fr.rms_per_point_px < 0.3 < res.fits["heikkila"].rms_per_point_px  # a pinhole cannot hold it


@pytest.mark.slow
@pytest.mark.real
def test_lo3_portraits_mixed_in_are_left_out_with_exit_1(real_data, tmp_path):
    import json

    from typer.testing import CliRunner

    from camchar.cli import app

    folder = real_data("lo3-iphone-12x12") / "calibration"
    pick = ["IMG_0191", "IMG_0193", "IMG_0195", "IMG_0197", "IMG_0200", "IMG_0204"]  # 0200, 0204 are portrait
    imgs = tmp_path / "imgs"
    imgs.mkdir()
    for n in pick:
        (imgs / f"{n}.jpg").symlink_to(folder / f"{n}.jpg")
    out = tmp_path / "cal"
    r = CliRunner().invoke(app, ["calibrate", str(imgs), "--pattern", "chessboard", "--cols", "12", "--rows", "12",
                                 "--spacing", "1", "--out", str(out), "--models", "heikkila,opencv5", "--no-cv"])
    assert r.exit_code == 1, r.output
    d = json.loads((out / "calibration.json").read_text())
    assert d["image_size"] == [1600, 1200] and d["data"]["n_views_used"] == 4
    rej = {p["image"].rsplit("/", 1)[-1]: p["reason"] for p in d["data"]["rejected"]}
    assert set(rej) == {"IMG_0200.jpg", "IMG_0204.jpg"} and all("wrong-size" in v for v in rej.values())
