"""calibration.json read back through camchar.calib.result.load_calibration: what the writer
wrote comes back typed; older files (without later keys) load; broken files are refused naming
the file."""

from __future__ import annotations

import json

import numpy as np
import pytest

from camchar.calib import PinholeBrown
from camchar.calib.bundle import CalibData
from camchar.calib.result import CalibrationResult, FitResult, load_calibration
from camchar.errors import InputError
from camchar.targets import Board


@pytest.fixture
def written(tmp_path):
    """A CalibrationResult with one fit written by the real writer."""
    cam = PinholeBrown((320, 240), fx=160.0, fy=161.0, cx=159.5, cy=119.5, k1=-0.2)
    board = Board("chessboard", 4, 3, 0.03)
    obj = board.object_points()
    n = len(obj)
    rng = np.random.default_rng(3)
    pix = rng.uniform(20, 200, (2 * n, 2))
    data = CalibData((320, 240), np.repeat([0, 1], n), np.tile(np.arange(n), 2), np.vstack([obj, obj]), pix,
                     ["a.png", "b.png"])
    k = len(cam.param_names)
    res_px = rng.normal(0, 0.1, (2 * n, 2))
    rt = np.array([[0.1, -0.2, 0.05, -0.1, -0.07, 0.6], [-0.2, 0.1, 0.1, -0.1, -0.05, 0.7]])
    fit = FitResult("heikkila", cam, rt, data, "pixel", np.array([True] * (k - 1) + [False]),
                    res_px, None, np.diag(np.arange(1, k + 1) * 1e-4), 0.01,
                    outliers=[{"view": "b.png", "point": 3, "residual_px": 2.5, "reason": "far"}],
                    warnings=["a warning"], cv_rms_px=0.2, cv_folds=2, files={"imagecal": "h.imagecal.txt"},
                    imagecal_approximation=[{"order": 3, "file": "h.imagecal.txt", "n_samples": 10, "max_px": 0.5,
                                             "rms_px": 0.1, "max_mrad": 1.0, "rms_mrad": 0.2}])
    r = CalibrationResult((320, 240), board, {"source": "x", "n_views_total": 3, "n_views_used": 2,
                                              "rejected": [{"image": "c.png", "reason": "no board"}]},
                          {"heikkila": fit}, recommended={"model": "heikkila", "reason": "only one"},
                          model_diff=[{"a": "heikkila", "b": "x", "max_px": 1.5}], warnings=["w"])
    p = r.save(tmp_path / "calibration.json")
    return p, fit


def test_what_the_writer_wrote_comes_back_typed(written):
    p, fit = written
    c = load_calibration(p)
    f = c.recommended_fit
    assert c.image_size == (320, 240) and c.board.cols == 4 and c.data.n_views_used == 2
    assert f.name == "heikkila" and f.lens_model == "pinhole-brown"
    assert np.allclose(f.camera.params, fit.model.params) and np.allclose(f.params, fit.model.params)
    assert np.isnan(f.param_std[-1]) and f.fixed == (fit.model.param_names[-1],)
    assert np.isclose(f.param_std[0], np.sqrt(1e-4))
    assert f.rms_per_point_px == pytest.approx(fit.rms_per_point_px)
    assert f.outliers[0].view == "b.png" and f.outliers[0].point == 3
    assert f.imagecal_approximation[0].max_px == 0.5 and f.files["imagecal"] == "h.imagecal.txt"
    assert f.residuals.observed_px.shape == (len(fit.residual_px), 2)
    assert c.diff("x", "heikkila").max_px == 1.5 and c.warnings == ("w",)
    assert np.array_equal(f.rt_cam_board, fit.rt_cam_board)
    with pytest.raises(ValueError):
        f.params[0] = 1.0  # read-only


def test_older_files_and_unknown_keys_load(written, tmp_path):
    p, _ = written
    d = json.loads(p.read_text())
    m = d["models"]["heikkila"]
    for k in ("imagecal_approximation", "cv_rms_px", "files", "rt_cam_board", "residuals", "correlation"):
        m.pop(k)
    m["a_key_added_later"] = {"x": 1}
    d["another_new_key"] = [1, 2]
    q = tmp_path / "old.json"
    q.write_text(json.dumps(d))
    f = load_calibration(q).models["heikkila"]
    assert f.imagecal_approximation is None and f.cv_rms_px is None and f.residuals is None and f.files == {}
    assert f.rt_cam_board is None


def test_files_written_before_the_rename_keep_their_poses(written, tmp_path):
    """Files written before ``rt_cam_board`` stored the same (V, 6) array under ``poses``."""
    p, fit = written
    d = json.loads(p.read_text())
    m = d["models"]["heikkila"]
    assert "poses" not in m
    m["poses"] = m.pop("rt_cam_board")
    q = tmp_path / "old.json"
    q.write_text(json.dumps(d))
    assert np.array_equal(load_calibration(q).models["heikkila"].rt_cam_board, fit.rt_cam_board)


@pytest.mark.parametrize("edit, words", [
    (lambda d: d.pop("models"), "models"),
    (lambda d: d.update(image_size="big"), "image_size"),
    (lambda d: d["models"]["heikkila"]["model"].update(model="no-such-lens"), "no-such-lens"),
    (lambda d: d["models"]["heikkila"].update(rms_per_point_px="small"), "rms_per_point_px"),
    (lambda d: d["models"]["heikkila"].update(params=[1.0]), "differ in length"),
    (lambda d: d["models"]["heikkila"].update(rt_cam_board=[[0.0, 1.0]]), "rt_cam_board"),
    (lambda d: d["models"]["heikkila"].update(poses=[[0.0, 1.0]], rt_cam_board=None), "poses"),
])
def test_incomplete_or_corrupt_files_are_refused_naming_the_file(written, tmp_path, edit, words):
    p, _ = written
    d = json.loads(p.read_text())
    edit(d)
    q = tmp_path / "broken.json"
    q.write_text(json.dumps(d))
    with pytest.raises(InputError) as e:
        load_calibration(q)
    assert e.value.path == str(q) and words in str(e.value)


def test_residuals_encoded_ahead_write_the_same_file(written, tmp_path):
    # a fit's per-point arrays encoded in its worker (encode_residuals) give the same text as
    # the writer's encoding of the plain record (non-finite values included)
    from camchar.io.atomic import dumps_json

    p, fit = written
    fit.residual_px[0, 0] = np.nan
    r = CalibrationResult((320, 240), None, {}, {"heikkila": fit})
    fit.encode_residuals()
    ahead = r.save(tmp_path / "ahead.json").read_text()
    plain = dumps_json(r.to_dict())  # the plain lists through the writer's own encoder
    assert isinstance(r.to_dict()["models"]["heikkila"]["residuals"]["view"], list)
    strip = lambda t: "\n".join(s for s in t.splitlines() if '"created"' not in s)  # noqa: E731
    assert strip(plain) == strip(ahead)
    rec = json.loads(ahead)["models"]["heikkila"]["residuals"]
    assert rec["view"] == fit.data.view.tolist() and rec["residual_px"][0][0] is None  # null in JSON
