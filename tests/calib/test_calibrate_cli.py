"""``camchar calibrate`` through the CLI runner: CSV and detections inputs, outputs, bad input."""

import json

import numpy as np
import pytest
from synthcal import BOARD, make_data
from typer.testing import CliRunner

from camchar.calib import PinholeBrown
from camchar.cli import app
from camchar.detect import Detection, DetectionSet, save_detections

CAM = PinholeBrown((640, 480), fx=480.0, fy=482.0, cx=321.0, cy=238.0, k1=-0.2, k2=0.05)
runner = CliRunner()


def _csv(path, data, image_size=True, nan_line=None):
    lines = ["# image_size: 640 480"] if image_size else []
    lines.append("view,point,x_m,y_m,z_m,col,row")
    for v, p, o, q in zip(data.view, data.point, data.object_points, data.pixels):
        lines.append(f"v{v},{p},{o[0]},{o[1]},{o[2]},{q[0]},{q[1]}")
    if nan_line is not None:
        parts = lines[nan_line - 1].split(",")
        parts[5] = "nan"
        lines[nan_line - 1] = ",".join(parts)
    path.write_text("\n".join(lines) + "\n")
    return path


def _detections(path, data, board=BOARD, sizes=None):
    views = []
    for v, m in data.views():
        size = data.image_size if sizes is None else sizes[v]
        views.append(Detection(f"img{v:02d}.png", "found", image_size=size, ids=data.point[m],
                               pixels=data.pixels[m], object_points=data.object_points[m]))
    views.append(Detection("blurry.png", "not-found", reason="no board found"))
    save_detections(path, DetectionSet(board, views))
    return path


@pytest.fixture(scope="module")
def data():
    return make_data(CAM, 8, 0.2, seed=21)[0]


def test_cli_on_csv_writes_calibration_and_model_files(tmp_path, data):
    src = _csv(tmp_path / "pts.csv", data)
    out = tmp_path / "out"
    r = runner.invoke(app, ["calibrate", str(src), "--out", str(out), "--models", "heikkila,poly3", "--no-cv"])
    assert r.exit_code == 0, r.output
    d = json.loads((out / "calibration.json").read_text())
    assert d["schema"] == "camchar.calibration/1" and d["image_size"] == [640, 480]
    assert set(d["models"]) == {"heikkila", "poly3"}
    h = d["models"]["heikkila"]
    for key in ("model", "param_names", "params", "param_std", "correlation", "rms_per_coordinate_px",
                "rms_per_point_px", "per_view_rms_px", "residuals", "outliers", "warnings", "fov_deg",
                "files", "fit_time_s", "extra"):
        assert key in h, key
    assert h["param_std"][h["param_names"].index("k3")] is None  # held fixed
    assert abs(h["params"][0] - 480.0) < 5 * h["param_std"][0]
    assert h["rms_per_coordinate_px"] == pytest.approx(0.2, rel=0.2)
    assert d["models"]["poly3"]["rms_angle_rad"] > 0
    assert d["recommended"]["model"] in d["models"]
    for name, m in d["models"].items():
        for fn in m["files"].values():
            assert (out / fn).is_file()
    assert (out / "poly3.imagecal.txt").is_file() and (out / "heikkila.poly1.imagecal.txt").is_file()
    ap = h["imagecal_approximation"]
    assert ap[0]["order"] in (3, 5, 7, 9) and ap[1]["order"] == 1 and ap[0]["rms_px"] < ap[1]["rms_px"]
    # the lowest order that holds the model to the target over the covered image
    assert ap[0]["covered_rms_px"] <= ap[0]["target_px"] or ap[0]["order"] == 9
    assert f"imagecal approximation heikkila: order {ap[0]['order']} max" in r.output
    # no overwrite without --force, then --force works
    r2 = runner.invoke(app, ["calibrate", str(src), "--out", str(out), "--models", "heikkila", "--no-cv"])
    assert r2.exit_code == 2 and "--force" in r2.output
    r3 = runner.invoke(app, ["calibrate", str(src), "--out", str(out), "--models", "heikkila", "--no-cv", "--force"])
    assert r3.exit_code == 0, r3.output


def test_a_folder_holding_other_files_is_never_replaced(tmp_path, data):
    # the results folder is replaced whole: one holding a file camchar did not write is refused,
    # --force or not, before anything is computed
    src = _csv(tmp_path / "pts.csv", data)
    out = tmp_path / "out"
    out.mkdir()
    (out / "poly3.imagecal.txt").write_text("mine\n")
    for extra in ([], ["--force"]):
        r = runner.invoke(app, ["calibrate", str(src), "--out", str(out), "--models", "heikkila,poly3", "--no-cv",
                                *extra])
        assert r.exit_code == 2, r.output
        assert "poly3.imagecal.txt" in r.output and "did not write" in r.output and len(r.output.splitlines()) == 1
    assert sorted(p.name for p in out.iterdir()) == ["poly3.imagecal.txt"]
    assert (out / "poly3.imagecal.txt").read_text() == "mine\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "pts.csv"]  # no lock or staging left


def _listed(out):
    """The files calibration.json names (and itself, and the run marker)."""
    d = json.loads((out / "calibration.json").read_text())
    return {"calibration.json", ".camchar-run.json"} | {fn for m in d["models"].values() for fn in m["files"].values()}


def test_force_replaces_the_folder_whole(tmp_path, data):
    # a --force run with fewer models leaves none of the old run's files; a user's file added to
    # a results folder makes it theirs (refused); an empty folder, or one of camchar's before run
    # markers (calibration.json, no marker), is taken
    src = _csv(tmp_path / "pts.csv", data)
    out = tmp_path / "out"
    args = ["calibrate", str(src), "--out", str(out), "--no-cv"]
    assert runner.invoke(app, [*args, "--models", "heikkila,poly3"]).exit_code == 0
    assert (out / "poly3.imagecal.txt").is_file() and {p.name for p in out.iterdir()} == _listed(out)
    r = runner.invoke(app, [*args, "--models", "heikkila", "--force"])
    assert r.exit_code == 0, r.output
    assert {p.name for p in out.iterdir()} == _listed(out) and not (out / "poly3.imagecal.txt").exists()
    (out / "notes.txt").write_text("mine")
    r = runner.invoke(app, [*args, "--models", "heikkila", "--force"])
    assert r.exit_code == 2 and "notes.txt" in r.output, r.output
    (out / "notes.txt").unlink()
    (out / ".camchar-run.json").unlink()  # as written before run markers
    r = runner.invoke(app, [*args, "--models", "poly3", "--force"])
    assert r.exit_code == 0, r.output
    assert {p.name for p in out.iterdir()} == _listed(out) == {"calibration.json", ".camchar-run.json",
                                                               "poly3.imagecal.txt"}
    empty = tmp_path / "empty"
    empty.mkdir()
    r = runner.invoke(app, ["calibrate", str(src), "--out", str(empty), "--no-cv", "--models", "heikkila"])
    assert r.exit_code == 0 and (empty / "calibration.json").is_file(), r.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty", "out", "pts.csv"]


@pytest.mark.parametrize("value", ["0", "-3"])
def test_workers_below_one_is_a_usage_error(tmp_path, data, value):
    src = _csv(tmp_path / "pts.csv", data)
    r = runner.invoke(app, ["calibrate", str(src), "--out", str(tmp_path / "o"), "--workers", value])
    assert r.exit_code == 2 and r.output == f"error: --workers must be at least 1, got {value}\n", r.output
    assert not (tmp_path / "o").exists()


def test_a_run_that_fails_midway_leaves_nothing(tmp_path, data, monkeypatch):
    # model files are written as each model is fitted: a later failure must take them back
    import camchar.calib.calibrate as cc

    real = cc.finish_fit

    def failing(name, *a, **k):
        if name == "poly3":
            raise RuntimeError("simulated crash in a fit")
        return real(name, *a, **k)

    monkeypatch.setattr(cc, "finish_fit", failing)
    src = _csv(tmp_path / "pts.csv", data)
    out = tmp_path / "out"
    r = runner.invoke(app, ["calibrate", str(src), "--out", str(out), "--models", "heikkila,poly3", "--no-cv",
                            "--workers", "1"])
    assert r.exit_code != 0 and "simulated crash" in (r.output + repr(r.exception))
    assert not out.exists()


def test_cli_on_detections_json_reports_rejected_view(tmp_path, data):
    src = _detections(tmp_path / "det.json", data)
    out = tmp_path / "o"
    r = runner.invoke(app, ["calibrate", str(src), "--out", str(out), "--models", "heikkila,opencv5",
                            "--no-cv", "--json", "--cols", "9", "--rows", "6", "--spacing", "0.026"])
    assert r.exit_code == 1, r.output  # partial: one view had no board
    s = json.loads(r.stdout)
    assert s["data"]["rejected"] == [{"image": "blurry.png", "reason": "no board found"}]
    d = json.loads((out / "calibration.json").read_text())
    assert d["board"]["cols"] == 9 and d["data"]["n_views_total"] == 9 and d["data"]["n_views_used"] == 8
    assert (out / "detections.json").is_file()
    rows = {r["model"]: r for r in d["comparison"]}
    assert rows["opencv5"]["fx"] == pytest.approx(rows["heikkila"]["fx"], rel=0.01)


def _fails(args, tmp_path, *words):
    out = tmp_path / "never"
    r = runner.invoke(app, ["calibrate", *args, "--out", str(out), "--no-cv"])
    assert r.exit_code == 2, r.output
    for w in words:
        assert w in r.output, r.output
    assert not out.exists()  # nothing written


def test_bad_inputs_exit_2_and_write_nothing(tmp_path, data):
    _fails([str(_csv(tmp_path / "nan.csv", data, nan_line=7))], tmp_path, "nan.csv:7:", "finite")
    _fails([str(_csv(tmp_path / "nosize.csv", data, image_size=False))], tmp_path, "image size")
    few = data.subset_views(np.array([0, 1]))
    _fails([str(_csv(tmp_path / "few.csv", few))], tmp_path, "at least 3")
    det = _detections(tmp_path / "d.json", data)
    _fails([str(det), "--cols", "7", "--rows", "6", "--spacing", "0.026"], tmp_path, "9x6", "7x6")
    sizes = [(640, 480)] * 4 + [(480, 640)] * 4
    mixed = _detections(tmp_path / "mixed.json", data, sizes=sizes)
    _fails([str(mixed)], tmp_path, "different image sizes", "480x640", "majority")
    _fails([str(tmp_path / "nope.csv")], tmp_path, "nope.csv")
    (tmp_path / "bad.csv").write_text("view,point,x_m,y_m,z_m,col,row\na,0,0,0,0,1,oops\n")
    _fails([str(tmp_path / "bad.csv"), "--image-size", "640x480"], tmp_path, "bad.csv:2:", "not a number")
    _fails([str(_csv(tmp_path / "m.csv", data)), "--models", "heikkila,nosuch"], tmp_path, "nosuch")


def test_minority_of_rotated_views_is_left_out_with_exit_1(tmp_path, data):
    sizes = [(640, 480)] * 7 + [(480, 640)]
    src = _detections(tmp_path / "mixed.json", data, sizes=sizes)
    out = tmp_path / "o"
    r = runner.invoke(app, ["calibrate", str(src), "--out", str(out), "--models", "heikkila", "--no-cv", "--json"])
    assert r.exit_code == 1, r.output
    rej = {x["image"]: x["reason"] for x in json.loads(r.stdout)["data"]["rejected"]}
    assert rej["img07.png"].startswith("wrong-size") and "480x640" in rej["img07.png"]
    d = json.loads((out / "calibration.json").read_text())
    assert d["data"]["n_views_used"] == 7 and d["image_size"] == [640, 480]


def test_degenerate_geometry_is_reported(tmp_path):
    # the same view eight times: duplicates are dropped, leaving one view
    d, _ = make_data(CAM, 1, 0.0, seed=1)
    from camchar.calib.bundle import CalibData

    rep = CalibData(d.image_size, np.repeat(np.arange(4), d.n_points), np.tile(d.point, 4),
                    np.tile(d.object_points, (4, 1)), np.tile(d.pixels, (4, 1)), [f"v{i}" for i in range(4)])
    _fails([str(_csv(tmp_path / "dup.csv", rep))], tmp_path, "duplicate of v0")
