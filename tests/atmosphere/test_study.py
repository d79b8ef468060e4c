"""The study's printed table kept as printed, relabelled and its slips flagged."""

from __future__ import annotations

import pytest

from camchar.atmosphere.study import RELABEL, study_comparison, study_table_as_printed


def test_printed_table_is_kept_as_printed():
    rows = study_table_as_printed()
    red0 = [r for r in rows if r["colour"] == "red" and r["altitude_km"] == 0][0]
    assert red0["aerosol"] == 1.58e-3  # the slip is preserved in the data file
    green5 = [r for r in rows if r["colour"] == "green" and r["altitude_km"] == 5][0]
    assert green5["extinction"] == 2.14e-2


def test_printed_parts_do_not_sum_where_the_slips_are():
    for r in study_table_as_printed():
        s = r["rayleigh"] + r["aerosol"] + r["ozone"]
        slip = (r["colour"], r["altitude_km"]) in {("red", 0.0), ("green", 5.0)}
        assert (abs(s / r["extinction"] - 1) > 0.005) == slip, r


def test_relabelling_follows_physics():
    # Rayleigh ~ lambda^-4: the printed 'blue' has the smallest Rayleigh, so it cannot be 470 nm
    rows = {(r["colour"], r["altitude_km"]): r for r in study_table_as_printed()}
    ray = {c: rows[(c, 0.0)]["rayleigh"] for c in ("blue", "green", "red")}
    order = sorted(ray, key=ray.get)  # ascending Rayleigh = descending wavelength
    assert [RELABEL[c][1] for c in order] == [650, 550, 450]
    assert ray["blue"] / ray["green"] == pytest.approx((450 / 650) ** 4.08, rel=0.03)


def test_comparison_flags_exactly_the_two_slips_and_corrects_them():
    rows = study_comparison()
    flagged = [(r["colour"], r["altitude_km"]) for r in rows if r["flags"]]
    assert sorted(flagged) == [("green", 5.0), ("red", 0.0)]
    for r in rows:
        c = r["corrected"]
        assert c["rayleigh"] + c["aerosol"] + c["ozone"] == pytest.approx(c["extinction"], rel=0.01)
        assert r["notes"][0].startswith("label")


def test_at_the_meant_wavelengths_red_is_attenuated_least_below_18_km():
    rows = study_comparison()
    for h in (0.0, 5.0, 11.0):
        meant = {r["printed_wavelength_nm"]: r["meant"]["extinction"] for r in rows if r["altitude_km"] == h}
        assert meant[660] < meant[568] < meant[470]
