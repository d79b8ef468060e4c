"""Property: the LED table's margin, feasibility and maximum range tell one story.

For one datasheet unit, the same camera, exposure rule and beam: ``margin >= 1`` (intensity
ratio from the closed-form requirement) iff ``max_range_m >= range_m`` (bisection on
:func:`detect`) iff ``feasible``. Regression for ``camchar led choose --altitude-km 1
--range-m 50 --background overcast``, where L-53SRC-DW was marked feasible with margin 0.87
and a maximum range of 46.5 m.
"""

import pytest
from hypothesis import given, settings, strategies as st

from camchar.atmosphere.led import load_leds
from camchar.atmosphere.observer import get_background, get_camera
from camchar.atmosphere.visibility import CANDIDATES, choose_led, detect, required_intensity

LEDS = load_leds()


def _agree(req, range_m):
    if abs(req.margin - 1.0) < 1e-6:  # at the bisection's resolution either answer is right
        return
    assert (req.margin >= 1) == (req.max_range_m >= range_m) == req.feasible, req
    if req.feasible:
        assert req.achievable


@settings(max_examples=150, deadline=None)
@given(led=st.sampled_from(CANDIDATES), camera=st.sampled_from(["eyecam", "machine-vision"]),
       altitude_km=st.floats(0.0, 15.0), log_range=st.floats(0.0, 3.5),
       log_bg=st.floats(-3.0, 4.5), snr=st.floats(3.0, 12.0), clutter=st.floats(0.0, 0.2),
       visibility_km=st.one_of(st.none(), st.floats(2.0, 50.0)))
def test_margin_iff_max_range_covers_mission(led, camera, altitude_km, log_range, log_bg, snr, clutter,
                                             visibility_km):
    range_m = 10.0 ** log_range
    req = required_intensity(LEDS[led], range_m, altitude_km, get_camera(camera),
                             get_background(luminance_cd_m2=10.0 ** log_bg), visibility_km,
                             snr_threshold=snr, clutter_contrast=clutter)
    _agree(req, range_m)


def test_reported_case_l53src_overcast():
    table, rec = choose_led(1.0, 50.0, get_camera("eyecam"), get_background("overcast"))
    row = next(r for r in table if r["led"] == "L-53SRC-DW")
    assert row["margin"] == pytest.approx(0.866, abs=0.01)
    assert row["max_range_m"] == pytest.approx(46.5, abs=0.2)
    assert not row["feasible"] and row["achievable"]  # needs about 2 units, not one
    assert not detect(LEDS["L-53SRC-DW"], 50.0, 1.0, get_camera("eyecam"), get_background("overcast")).detected
    assert "about 2 units" in rec
    for r in table:
        assert (r["margin"] >= 1) == (r["max_range_m"] >= 50.0) == r["feasible"]
