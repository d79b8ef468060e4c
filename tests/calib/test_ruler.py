"""The study's ruler method: its published numbers exactly, and a synthetic pinhole photo."""

import json

import cv2
import numpy as np
import pytest
from typer.testing import CliRunner

from camchar.calib.ruler import ifov_bounds, ifov_from_counts, measure_centre_square, ruler_ifov
from camchar.cli import app
from camchar.errors import InputError

runner = CliRunner()


@pytest.mark.parametrize(
    "square, px, dist, mrad",
    [(0.026, 74, 0.15, 2.3423), (0.026, 78, 0.15, 2.2222), (0.026, 24, 0.57, 1.9006), (0.026, 25, 0.57, 1.8246),
     (0.026, 76, 0.16, 2.1382), (0.026, 84, 0.16, 1.9345)],
)
def test_study_numbers(square, px, dist, mrad):
    assert round(ifov_from_counts(square, px, dist) * 1e3, 4) == mrad


def test_study_extremes_and_recomputed_percentages():
    r = ruler_ifov(0.026, 74, 78, 0.15, tape_m=0.002, ruler_m=0.0005, pixel_err=2)
    assert [round(v, 4) for v in r["x"]["study_extremes_mrad"]] == [2.2940, 2.3930]
    assert [round(v, 4) for v in r["y"]["study_extremes_mrad"]] == [2.1793, 2.2671]
    # "about +/- 2 %" as the study said, recomputed
    for ax in "xy":
        lo, hi = r[ax]["study_extremes_percent"]
        assert -2.2 < lo < -1.8 and 1.9 < hi < 2.3
    # the study's pairing is not the widest: all 8 combinations span about -5.8 / +6.2 %
    b = ifov_bounds(0.026, 74, 0.15)
    assert round(b["worst_case_mrad"][1], 4) == round(0.0265 / 72 / 0.148 * 1e3, 4)
    assert round(b["worst_case_mrad"][0], 4) == round(0.0255 / 76 / 0.152 * 1e3, 4)
    assert len(b["combinations"]) == 8
    with pytest.raises(InputError):
        ifov_from_counts(0.026, 0, 0.15)


def _pinhole_board_photo(f_px=430.0, distance_m=0.15, square_m=0.026, size=(768, 576), offset_m=(0.004, -0.003)):
    """A 10 x 7-square board square-on at ``distance_m`` through a pinhole of focal ``f_px``."""
    tex_m = 0.00025  # texture pixel size (m)
    nx, ny = 10, 7
    per = int(round(square_m / tex_m))
    tex = np.full(((ny + 2) * per, (nx + 2) * per), 255, np.uint8)
    for i in range(ny):
        for j in range(nx):
            if (i + j) % 2 == 0:
                tex[(i + 1) * per:(i + 2) * per, (j + 1) * per:(j + 2) * per] = 0
    w, h = size
    K = np.array([[f_px, 0, (w - 1) / 2], [0, f_px, (h - 1) / 2], [0, 0, 1]])
    bw, bh = tex.shape[1] * tex_m, tex.shape[0] * tex_m
    T = np.array([[tex_m, 0, -bw / 2 + offset_m[0]], [0, tex_m, -bh / 2 + offset_m[1]], [0, 0, distance_m]])
    # texture pixel centre (u, v) -> metres on the board -> image; corners of texel at +0.5
    S = np.array([[1, 0, 0.5], [0, 1, 0.5], [0, 0, 1]])
    H = K @ T @ S
    return cv2.warpPerspective(tex, H, size, flags=cv2.INTER_LINEAR, borderValue=255)


def test_synthetic_photo_gives_the_pinhole_ifov(tmp_path):
    f = 430.0
    img = _pinhole_board_photo(f_px=f)
    m = measure_centre_square(img)
    expect_px = f * 0.026 / 0.15  # 74.53 px
    # corner localisation ~0.1-0.2 px (the study counted to +/-2 px)
    assert abs(m["width_px"] - expect_px) < 0.3 and abs(m["height_px"] - expect_px) < 0.3
    m2 = measure_centre_square(img, cols=9, rows=6)  # through camchar.detect's chessboard detector
    assert abs(m2["width_px"] - expect_px) < 0.3 and abs(m2["height_px"] - expect_px) < 0.3
    with pytest.raises(InputError, match="chessboard"):
        measure_centre_square(img, cols=12, rows=9)
    p = tmp_path / "board.png"
    cv2.imwrite(str(p), img)
    r = runner.invoke(app, ["ifov", str(p), "--distance", "0.15", "--square", "0.026", "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    for ax in "xy":
        assert abs(d[ax]["ifov_mrad"] / (1e3 / f) - 1) < 4e-3  # 1/f rad per px for a pinhole
    assert "entrance pupil" in d["note"]


def test_cli_counts_and_errors(tmp_path):
    r = runner.invoke(app, ["ifov", "--square", "0.026", "--pixels-x", "74", "--pixels-y", "78", "--distance", "0.15"])
    assert r.exit_code == 0
    assert "2.3423" in r.stdout and "2.2222" in r.stdout and "2.2940" in r.stdout and "2.2671" in r.stdout
    assert "calibrate" in r.stdout and "entrance pupil" in r.stdout
    r = runner.invoke(app, ["ifov", "--square", "0.026", "--distance", "0.15"])
    assert r.exit_code == 2 and "--pixels-x" in r.output
    blank = tmp_path / "blank.png"
    cv2.imwrite(str(blank), np.full((100, 120), 128, np.uint8))
    r = runner.invoke(app, ["ifov", str(blank), "--square", "0.026", "--distance", "0.15"])
    assert r.exit_code == 2 and str(blank) in r.output and "no chessboard" in r.output
