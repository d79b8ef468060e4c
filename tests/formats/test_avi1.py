"""AVI1 position-calibration files: verbatim round trip of the study's data, writer, bad input."""

from importlib.resources import files

import numpy as np
import pytest

from camchar.calib.formats.avi1 import Avi1File, format_avi1, parse_avi1, read_avi1, write_avi1
from camchar.errors import InputError

STUDY = files("camchar.pose") / "data" / "avi1_17jul_0000.txt"


def test_study_file_round_trips_verbatim():
    f = read_avi1(STUDY)
    assert format_avi1(f) == STUDY.read_text()
    assert f.labels == ["A", "B", "C", "D"]
    np.testing.assert_array_equal(f.xyz[3], [-0.12, -0.76, -0.02])
    np.testing.assert_array_equal(f.pixels[3], [332, 288])


def test_new_file_layout_and_comments_without_percent(tmp_path):
    f = Avi1File(["LED_top", "B"], np.array([[-0.67, 0.0, -0.13], [1.5, 2.0, 3.0]]), np.array([[416.0, 210.5], [1, 2]]),
                 comments=["% made by a test"])
    p = write_avi1(tmp_path / "x.txt", f)
    lines = p.read_text().splitlines()
    assert len(lines) == 12 and lines[9] == "2"
    assert lines[10] == "LED_top -0.67 0.0 -0.13 416 210.5"
    # comments without '%' are accepted (exactly 9 lines)
    text = "\n".join(["free text"] * 9 + lines[9:])
    g = parse_avi1(text)
    np.testing.assert_array_equal(g.pixels, f.pixels)


def _body():
    return ["4", "A -0.67 0.0 -0.13 416 210", "B -0.12 0.76 -0.02 498 230", "C -0.67 0.0 0.07 416 236",
            "D -0.12 -0.76 -0.02 332 238"]


@pytest.mark.parametrize(
    "lines, line, msg",
    [
        (["%"] * 8 + _body(), 9, "found 8 comment line"),
        (["%"] * 10 + _body(), 10, "found 10 comment lines"),
        (["%"] * 9 + ["four"] + _body()[1:], 10, "number of points"),
        (["%"] * 9 + _body()[:2] + ["B -0.12 0.76 x 498 230"] + _body()[3:], 12, "z of point 'B' is not a number"),
        (["%"] * 9 + _body()[:3] + ["C -0.67 0.0 416 236"] + _body()[4:], 13, "needs 6 fields"),
        (["%"] * 9 + ["5"] + _body()[1:], 14, "says 5 points, found 4"),
        (["%"] * 9 + _body()[:1] + ["A_label_much_too_long_ -0.67 0.0 -0.13 416 210"] + _body()[2:],
         11, "longer than 19"),
    ],
)
def test_malformed_files(tmp_path, lines, line, msg):
    p = tmp_path / "pos.txt"
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=msg) as e:
        read_avi1(p)
    assert e.value.line == line and e.value.path == str(p)
    assert str(e.value).startswith(f"{p}:{line}: ")
