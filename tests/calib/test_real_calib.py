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
