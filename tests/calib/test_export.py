"""camchar.calib.export.export_models: every model in every format, read back; approximation recorded."""


import numpy as np
import pytest
from synthcal import make_data

from camchar.calib import PinholeBrown, PolyAngle
from camchar.calib.calibrate import calibrate
from camchar.calib.export import export_models
from camchar.calib.formats import read_model
from camchar.calib.formats.imagecal import fit_polyangle, read_imagecal
from camchar.calib.result import load_calibration
from camchar.errors import OutputExistsError

CAM = PinholeBrown((640, 480), fx=480.0, fy=482.0, cx=321.0, cy=238.0, k1=-0.2, k2=0.05)


@pytest.fixture(scope="module")
def result():
    data, _ = make_data(CAM, 8, 0.2, seed=5)
    return calibrate(data, ["heikkila", "poly1", "poly3", "opencv5"], cross_validate=False)


def test_export_writes_all_formats_and_records_the_approximation(tmp_path, result):
    files = export_models(result, tmp_path / "out")
    out = tmp_path / "out"
    assert set(files["heikkila"]) == {"imagecal", "imagecal_poly1", "opencv", "mrcal", "ros"}
    assert set(files["poly3"]) == {"imagecal"} and set(files["poly1"]) == {"imagecal"}
    for name, fs in files.items():
        for fn in fs.values():
            assert (out / fn).is_file(), fn
    # OpenCV and mrcal files reproduce the fitted model's projections
    h = result.fits["heikkila"].model
    pts = np.array([[0.1, -0.05, 0.5], [-0.2, 0.15, 0.6], [0.0, 0.0, 1.0]])
    for fmt in ("opencv", "mrcal", "ros"):
        back = read_model(out / files["heikkila"][fmt])
        np.testing.assert_allclose(back.project(pts), h.project(pts), atol=1e-6)
    # the poly fits are written exactly
    p3 = read_imagecal(out / "poly3.imagecal.txt").cameras[0]
    np.testing.assert_allclose(p3.params, result.fits["poly3"].model.params, rtol=1e-9, atol=1e-15)
    # the central model's approximations: the lowest order that holds it to the target over the
    # covered image, and order 1; errors equal to an independent fit's
    approx = result.fits["heikkila"].imagecal_approximation
    n = approx[0]["order"]
    for lower in range(3, n, 2):  # every lower order misses the target over the covered image
        assert fit_polyangle(h, lower, step_px=8.0, covered=result.fits["heikkila"].data.pixels)[1][
            "covered_rms_px"] > approx[0]["target_px"]
    assert approx[0]["covered_rms_px"] <= approx[0]["target_px"]
    ap = {a["order"]: a for a in approx}
    assert set(ap) == {1, n} and ap[n]["file"] == "heikkila.imagecal.txt"
    ap[3] = ap[n]
    _, err3 = fit_polyangle(h, n, step_px=8.0)
    _, err1 = fit_polyangle(h, 1, step_px=8.0)
    assert err3["max_px"] == pytest.approx(fit_polyangle(h, n, step_px=4.0)[1]["max_px"], rel=0.1)
    assert ap[3]["max_px"] == pytest.approx(err3["max_px"], rel=1e-9)
    assert ap[1]["rms_mrad"] == pytest.approx(err1["rms_mrad"], rel=1e-9)
    assert ap[1]["max_px"] > 5 * ap[3]["max_px"]  # the first order cannot hold k1 = -0.2
    c1 = read_imagecal(out / "heikkila.poly1.imagecal.txt")
    assert isinstance(c1.cameras[0], PolyAngle) and c1.cameras[0].n_terms == 2
    assert f"{ap[1]['max_px']:.3g} px" in (out / "heikkila.poly1.imagecal.txt").read_text()
    # calibration.json carries it
    result.save(out / "calibration.json", force=True)
    d = load_calibration(out / "calibration.json")
    assert d.models["heikkila"].imagecal_approximation[0].order == n
    assert d.models["poly3"].imagecal_approximation is None
    assert d.models["opencv5"].files["imagecal_poly1"] == "opencv5.poly1.imagecal.txt"


def test_export_refuses_to_overwrite_and_writes_nothing(tmp_path, result):
    out = tmp_path / "o"
    out.mkdir()
    (out / "opencv5.ros.yaml").write_text("keep")
    with pytest.raises(OutputExistsError):
        export_models(result, out)
    assert sorted(p.name for p in out.iterdir()) == ["opencv5.ros.yaml"]
    files = export_models(result, out, force=True, formats=["ros"])
    assert (out / "opencv5.ros.yaml").read_text() != "keep"
    assert files["poly3"] == {} and set(files["heikkila"]) == {"ros"}
