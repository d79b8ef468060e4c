"""The study's Experiment-2 table: recomputed aggregates, printed summary, slips; table files."""

from __future__ import annotations

import pytest

from camchar.colour.tables import (
    aggregate_rows, check_table, load_study_table, parse_table_csv, read_table, replace_value,
    table_csv, table_markdown, write_table_csv,
)
from camchar.errors import InputError

PRINTED_SUMMARY = {"R": (228.8, 2.5, 229.8), "G": (222.5, 2.8, 222.9), "B": (219.4, 2.3, 219.5)}


def _summary(rows):
    return {r.channel: r for r in aggregate_rows(rows) if r.led == "summary"}


def test_study_table_has_the_printed_rows():
    rows = load_study_table()
    leds = [r for r in rows if not r.is_aggregate]
    assert len(leds) == 36 and {r.image for r in leds} == {"0000", "0001", "0002", "0003", "0004", "0005"}
    printed = {r.channel: (r.mean, r.sigma, r.median) for r in rows if r.led == "summary"}
    assert printed == PRINTED_SUMMARY


def test_recomputed_summary_reproduces_printed_within_rounding():
    s = _summary(load_study_table())
    for ch, (m, sd, med) in PRINTED_SUMMARY.items():
        # Half a unit of the last printed digit (+ float slack): 2.45 prints as 2.5, 2.25 as 2.3.
        assert abs(s[ch].mean - m) <= 0.05 + 1e-9
        assert abs(s[ch].sigma - sd) <= 0.05 + 1e-9
        assert abs(s[ch].median - med) <= 0.05 + 1e-9
    assert s["R"].mean == pytest.approx(2745.7 / 12)   # hand sum of the twelve red means
    chk = check_table(load_study_table())
    assert not [f for f in chk.flags if f.kind == "aggregate-mismatch"]


def test_av_led_is_mean_of_top_and_bottom():
    av = {(r.image, r.channel): r for r in aggregate_rows(load_study_table()) if r.led == "Av.LED"}
    assert av[("0000", "R")].mean == pytest.approx((231.4 + 237.8) / 2)
    assert av[("0000", "R")].sigma == pytest.approx((1.1 + 2.2) / 2)
    assert av[("0005", "B")].median == pytest.approx((224 + 223) / 2)
    assert av[("0000", "avg")].mean == pytest.approx(((231.4 + 237.8) / 2 + (225.1 + 230.7) / 2
                                                      + (220.3 + 227.5) / 2) / 3)


def test_slips_are_flagged():
    flags = check_table(load_study_table()).flags
    kinds = {(f.kind, f.image, f.led, f.channel) for f in flags}
    assert ("median-far-from-mean", "0002", "bottom", "R") in kinds          # 235 vs mean 224.5
    assert ("median-not-integer", "0004", "top", "B") in kinds               # 207.4
    rep = [f for f in flags if f.kind == "repeats-row"]
    assert len(rep) == 1 and {rep[0].image, rep[0].led} == {"0003", "top"}
    assert "0002 bottom" in rep[0].message and "8 of 9" in rep[0].message


def test_the_other_printed_red_mean_would_not_give_the_printed_summary():
    # 0001 bottom red mean appears as 232.7 and as 227.8 in the study; only 232.7 gives 228.8.
    alt = replace_value(load_study_table(), "0001", "bottom", "R", "mean", 227.8)
    assert _summary(alt)["R"].mean == pytest.approx(2740.8 / 12)            # 228.4
    mism = [f for f in check_table(alt).flags if f.kind == "aggregate-mismatch"]
    assert [(f.channel, f.stat) for f in mism] == [("R", "mean")]
    assert mism[0].printed == 228.8 and mism[0].recomputed == pytest.approx(228.4)


def test_printed_av_led_checked():
    text = ("camera,image,distance_m,lighting,led,channel,mean,sigma,median\n"
            "c,1,1.0,room,top,R,200.0,2.0,200\n"
            "c,1,1.0,room,bottom,R,210.0,4.0,210\n"
            "c,1,1.0,room,Av.LED,R,205.0,3.0,207\n")
    chk = check_table(parse_table_csv(text, "t.csv"))
    mism = [f for f in chk.flags if f.kind == "aggregate-mismatch"]
    assert [(f.stat, f.line) for f in mism] == [("median", 4)]


def test_csv_and_markdown_round_trip(tmp_path):
    rows = load_study_table()
    allrows = [r for r in rows if not r.is_aggregate] + aggregate_rows(rows)
    p = write_table_csv(tmp_path / "t.csv", allrows, ["test"])
    back = read_table(p)
    assert [(r.camera, r.image, r.distance_m, r.lighting, r.led, r.channel) for r in back] == \
        [(r.camera, r.image, r.distance_m, r.lighting, r.led, r.channel) for r in allrows]
    assert all(abs(getattr(a, s) - getattr(b, s)) < 1e-6 for a, b in zip(back, allrows)
               for s in ("mean", "sigma", "median"))
    (tmp_path / "t.md").write_text(table_markdown(allrows, decimals=3))
    md = read_table(tmp_path / "t.md")
    assert [(r.image, r.led, r.channel) for r in md] == [(r.image, r.led, r.channel) for r in allrows]
    assert all(abs(a.mean - b.mean) < 5e-4 for a, b in zip(md, allrows))
    assert "average sum RGB" in table_markdown(allrows, wide=True)
    assert table_csv(allrows).count("\n") == len(allrows) + 1


@pytest.mark.parametrize("text, msg, line", [
    ("camera,image,led\n", "header lacks", 1),
    ("camera,image,distance_m,lighting,led,channel,mean,sigma,median\nc,1,1,room,top,X,1,1,1\n", "channel", 2),
    ("camera,image,distance_m,lighting,led,channel,mean,sigma,median\nc,1,1,room,top,R,abc,1,1\n", "mean", 2),
    ("camera,image,distance_m,lighting,led,channel,mean,sigma,median\nc,1,1,room,top,R,1,1\n", "fields", 2),
])
def test_bad_tables(text, msg, line):
    with pytest.raises(InputError, match=msg) as e:
        parse_table_csv(text, "bad.csv")
    assert e.value.line == line and e.value.path == "bad.csv"
