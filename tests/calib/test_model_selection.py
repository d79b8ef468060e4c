"""The model set follows the data: a wide lens gets the wide models, invalid models are not
recommended, outliers are decided by the data, gross blunders are dropped (truth: synthetic
data of a lens outside the pinhole family, and the real fisheye sets)."""

import numpy as np
import pytest
from synthcal import BOARD, make_data, wide_poses

from camchar.calib import OpenCVFisheye, PinholeBrown
from camchar.calib.bundle import synthetic_data
from camchar.calib.calibrate import DEFAULT_MODELS, calibrate, lens_is_wide
from camchar.calib.diagnostics import projection_diff
from camchar.calib.heikkila1997 import calibrate_heikkila1997

WEBCAM = PinholeBrown((640, 480), fx=600.0, fy=600.0, cx=321.0, cy=238.0, k1=-0.06, k2=0.02)
#: about 146 degrees diagonal, Kannala-Brandt (OpenCV fisheye) lens
FISH = OpenCVFisheye((1000, 750), fx=480.0, fy=480.0, cx=502.0, cy=371.0, k1=0.02, k2=-0.005)


@pytest.fixture(scope="module")
def fish_data():
    return synthetic_data(FISH, BOARD, wide_poses(24, seed=2, max_angle_deg=65), noise_px=0.1, seed=5)


def test_an_ordinary_lens_adds_nothing_and_drops_almost_nothing():
    data, _ = make_data(WEBCAM, n_views=12, noise_px=0.2, seed=3)
    res = calibrate(data, cross_validate=False)
    sel = res.data_summary["model_selection"]
    assert sel["auto"] and not sel["wide"] and sel["added"] == []
    assert list(res.fits) == list(DEFAULT_MODELS)
    assert res.data_summary["screening_model"] == "heikkila"
    assert res.data_summary["n_outliers"] <= 0.001 * data.n_points


def test_lens_is_wide_sees_the_fisheye_and_not_the_webcam(fish_data):
    data, _ = make_data(WEBCAM, n_views=8, noise_px=0.2, seed=1)
    assert not lens_is_wide(calibrate_heikkila1997(data))[0]
    wide, why = lens_is_wide(calibrate_heikkila1997(fish_data))
    assert wide and "deg" in why


@pytest.mark.slow
def test_a_fisheye_gets_the_wide_models_and_a_valid_recommendation(fish_data):
    res = calibrate(fish_data, workers=2)
    sel = res.data_summary["model_selection"]
    assert sel["wide"] and {"fisheye", "poly5", "poly7"} <= set(sel["added"])
    assert res.data_summary["screening_model"] == "fisheye"
    # Gaussian noise only: (almost) nothing is an outlier when the screening model holds the lens
    assert res.data_summary["n_outliers"] <= 0.001 * fish_data.n_points
    rec = res.recommended["model"]
    assert res.fits[rec].extra["validity"]["valid"]
    best = min(f.cv_rms_px for f in res.fits.values() if f.extra["validity"]["valid"])
    assert res.fits[rec].cv_rms_px <= 1.05 * best
    # the recommendation holds the true lens over the covered image (a rotation fitted, as mrcal's diff)
    d = projection_diff(res.fits[rec].model, FISH, observed=fish_data.pixels)
    assert d["rms_observed_px"] < 0.25
    assert np.isfinite(res.fits[rec].model.field_of_view_deg()["diagonal"])
    # the polynomial order chosen is the lowest within the tolerance of the best
    po = sel["poly_order"]
    scores = {int(k): v for k, v in po["score_px"].items()}
    assert po["chosen"] == min(o for o, v in scores.items() if v <= 1.03 * min(scores.values()))
    # a pinhole-distortion model of this lens is not recommended, and says why
    for name in ("heikkila", "opencv5"):
        fr = res.fits[name]
        assert name != rec
        assert not fr.extra["validity"]["valid"] or fr.cv_rms_px > 1.5 * best


@pytest.mark.slow
def test_outliers_do_not_depend_on_the_models_requested(fish_data):
    a = calibrate(fish_data, ["heikkila"], cross_validate=False)
    b = calibrate(fish_data, ["heikkila", "fisheye", "mrcal-opencv8"], cross_validate=False)
    key = [(o["view"], o["point"]) for o in a.fits["heikkila"].outliers]
    assert key == [(o["view"], o["point"]) for o in b.fits["heikkila"].outliers]
    assert a.data_summary["screening_model"] == b.data_summary["screening_model"] == "fisheye"
    assert a.data_summary["model_selection"]["added"] == []  # --models given: nothing added


def test_gross_blunders_are_outliers_not_failures():
    data, _ = make_data(WEBCAM, n_views=10, noise_px=0.2, seed=7)
    px = data.pixels.copy()
    px[5] = [5000.0, -3000.0]  # outside the image
    px[200] += [150.0, -90.0]  # inside the image, far off
    px[300] = [np.nan, 12.0]
    data.pixels = px
    res = calibrate(data, ["heikkila", "opencv5"], cross_validate=False)
    dropped = {(o["view"], o["point"]) for o in res.fits["heikkila"].outliers}
    for i in (5, 200, 300):
        assert (data.view_names[data.view[i]], int(data.point[i])) in dropped
    assert len(dropped) <= 4
    fx = res.fits["heikkila"].model.params[0]
    assert fx == pytest.approx(600.0, rel=0.005)


def test_a_follow_up_order_starts_from_the_order_below(fish_data, monkeypatch):
    """fit_rounds seeds poly(N+2) with poly(N)'s fit, so the higher order (a superset of the
    lower) never ends worse than the lower one; started from the screening fit instead, it
    can stop in a poorer minimum (seen on the real GoPro set: poly9 at 58x poly7's cost)."""
    import camchar.calib.calibrate as C

    prep = C.prepare(fish_data, ["poly3"], cross_validate=False, auto=False)
    rounds = iter([["poly5"], []])
    monkeypatch.setattr(C, "follow_up_models", lambda prep, outcomes: next(rounds))
    got = C.fit_rounds(prep, lambda names: [C.fit_model(prep, n) for n in names])
    assert list(got) == ["poly3", "poly5"]
    seed_model, _ = prep.seeds["poly5"]
    assert seed_model is got["poly3"][0].model
    seeded, lower = got["poly5"][0].extra["solver"], got["poly3"][0].extra["solver"]
    plain = C._fitter("poly5")(prep.heik.data, (prep.scr.model, prep.scr.rt_cam_board), prep.opts).extra["solver"]
    assert seeded["status"] == 1
    assert seeded["cost"] < lower["cost"]
    assert seeded["cost"] <= plain["cost"] * (1 + 1e-6)
