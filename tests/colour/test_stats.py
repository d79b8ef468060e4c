"""Region statistics against hand-computed values, including GIMP's median rule."""

from __future__ import annotations

import numpy as np
import pytest

from camchar.colour.images import read_image, write_image
from camchar.colour.stats import MEDIAN_METHODS, channel_statistics, gimp_median, region_statistics
from camchar.errors import InputError


def test_gimp_median_differs_from_numpy_on_even_counts():
    # 4 pixels 10, 10, 20, 20: numpy averages the middle pair (15), GIMP returns the first
    # level whose cumulative count exceeds half: c(10) = 2 is not > 2, c(20) = 4 is.
    v = np.array([10, 10, 20, 20], np.uint8)
    assert float(np.median(v)) == 15.0
    assert gimp_median(v) == 20
    assert MEDIAN_METHODS["NumPy"](v) == 15.0


def test_gimp_median_agrees_with_numpy_on_odd_counts_and_unbalanced_halves():
    assert gimp_median(np.array([3, 1, 2], np.uint8)) == 2
    # 3 of 6 pixels at or below 100, the rest at 101: numpy 100.5, GIMP 101.
    assert gimp_median(np.array([100, 100, 100, 101, 101, 101], np.uint8)) == 101
    # 4 of 6 at or below 100: both 100.
    assert gimp_median(np.array([90, 100, 100, 100, 101, 101], np.uint8)) == 100


def test_crafted_rgb_region_hand_computed():
    img = np.zeros((10, 12, 3), np.uint8)
    # A 2 x 3 rectangle at x=4, y=5 with red levels 200, 200, 210, 220, 250, 255.
    red = np.array([[200, 200, 210], [220, 250, 255]], np.uint8)
    img[5:7, 4:7, 0] = red
    img[5:7, 4:7, 1] = 100
    img[5:7, 4:7, 2] = [[0, 0, 0], [0, 0, 6]]
    s = region_statistics(img, (4, 5, 3, 2))
    vals = red.astype(float).ravel()
    assert s.count == 6
    assert s["R"].mean == pytest.approx(1335 / 6)
    assert s["R"].sigma == pytest.approx(np.sqrt(((vals - 1335 / 6) ** 2).sum() / 6))  # divides by N
    assert s["R"].median == 220            # GIMP: c(210) = 3 is not > 3; c(220) = 4 is
    assert s["R"].median_numpy == 215.0    # numpy averages 210 and 220
    assert (s["R"].min, s["R"].max) == (200, 255)
    assert s["R"].saturated_fraction == pytest.approx(2 / 6)   # 250 and 255 are >= 250
    assert s["G"].sigma == 0.0 and s["G"].median == 100
    assert s["B"].mean == 1.0 and s["B"].median == 0
    assert s["R"].mad == pytest.approx(np.median(np.abs(vals - 215.0)))
    assert s["R"].p25 == pytest.approx(np.percentile(vals, 25))
    assert s.average_sum_rgb["mean"] == pytest.approx((1335 / 6 + 100 + 1) / 3)


def test_sixteen_bit_and_grey():
    img = np.array([[1000, 2000], [64250, 65535]], np.uint16)
    s = region_statistics(img)
    assert list(s) == ["V"]
    assert s["V"].median == 64250
    assert s["V"].saturated_fraction == 0.5       # threshold 250/255 * 65535 = 64250
    assert s["V"].mean == pytest.approx((1000 + 2000 + 64250 + 65535) / 4)


def test_sixteen_bit_file_round_trip(tmp_path):
    img = (np.arange(3 * 4 * 3).reshape(3, 4, 3) * 1000).astype(np.uint16)
    write_image(tmp_path / "a.png", img)
    back = read_image(tmp_path / "a.png")
    assert back.dtype == np.uint16 and np.array_equal(back, img)   # RGB order kept


def test_mask_and_rect_combined():
    img = np.arange(16, dtype=np.uint8).reshape(4, 4)
    mask = img % 2 == 0
    s = region_statistics(img, (0, 0, 2, 2), mask=mask)     # pixels 0, 4 (even ones of 0, 1, 4, 5)
    assert s.count == 2 and s["V"].mean == 2.0


@pytest.mark.parametrize("rect, words", [((8, 0, 4, 4), "outside"), ((-1, 0, 2, 2), "outside"),
                                         ((0, 0, 0, 3), "empty"), ((0, 0, 3, -2), "empty")])
def test_bad_regions(rect, words):
    img = np.zeros((6, 10, 3), np.uint8)
    with pytest.raises(InputError, match=words):
        region_statistics(img, rect, where="x.png")


def test_empty_mask_rejected():
    with pytest.raises(InputError, match="empty"):
        region_statistics(np.zeros((4, 4), np.uint8), mask=np.zeros((4, 4), bool))


def test_unreadable_files_named(tmp_path):
    bad = tmp_path / "broken.png"
    bad.write_bytes(b"not an image at all")
    with pytest.raises(InputError) as e:
        read_image(bad)
    assert "broken.png" in str(e.value)
    with pytest.raises(InputError, match="not found"):
        read_image(tmp_path / "missing.png")


def test_float_images_rejected():
    with pytest.raises(InputError, match="unsupported pixel type"):
        channel_statistics(np.array([0.5, 0.2]))
