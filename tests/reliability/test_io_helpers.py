"""The shared edge helpers: numbers, text and CSV reading, output checks, file modes, image headers."""

from __future__ import annotations

import os
import stat

import cv2
import numpy as np
import pytest

from camchar.detect.image import DEFAULT_MAX_PIXELS, check_header, header_size, read_image
from camchar.errors import InputError, OutputExistsError
from camchar.io import atomic
from camchar.io.csvfile import parse_csv, read_csv
from camchar.io.numbers import check_int, check_number, parse_number
from camchar.io.textfile import read_text
from reliability_inputs import png_header_only, write_valid_inputs


@pytest.mark.parametrize("text, msg", [("nan", "not a finite"), ("inf", "not a finite"), ("-inf", "not a finite"),
                                       ("1e300", "out of range"), ("abc", "not a number"), ("", "not a number")])
def test_parse_number_refuses(text, msg):
    with pytest.raises(InputError, match=msg) as e:
        parse_number(text, "fx", "cam.yaml", 4)
    assert e.value.path == "cam.yaml" and e.value.line == 4 and "fx" in str(e.value)


def test_check_number_bounds_and_types():
    assert check_number(np.float32(2.5), "x") == 2.5
    for bad in (None, True, "1", [1.0]):
        with pytest.raises(InputError, match="must be a number"):
            check_number(bad, "x")
    with pytest.raises(InputError, match=r"--snr must be > 0, got 0"):
        check_number(0.0, "--snr", low=0, low_open=True)
    with pytest.raises(InputError, match=r"must be <= 1"):
        check_number(1.5, "x", high=1)
    assert check_int(3.0, "n") == 3
    with pytest.raises(InputError, match="whole number"):
        check_int(2.5, "n")


def test_read_text_bom_binary_folder_missing(tmp_path):
    p = tmp_path / "a.csv"
    p.write_bytes(b"\xef\xbb\xbfview,point\n")
    assert read_text(p) == "view,point\n"
    p.write_bytes(b"ab\x00cd")
    with pytest.raises(InputError, match="NUL byte at byte 2"):
        read_text(p)
    p.write_bytes(b"ok\n\xff\xfe")
    with pytest.raises(InputError, match="not UTF-8") as e:
        read_text(p)
    assert e.value.line == 2
    with pytest.raises(InputError, match="is a folder"):
        read_text(tmp_path)
    with pytest.raises(InputError, match="no such file"):
        read_text(tmp_path / "none.csv")


def test_csv_reader_lines_and_errors(tmp_path):
    t = parse_csv("\ufeff# c\n\nlabel,x_m\nA,1\n\n# later\nB,2\n", "m.csv", required=("label",))
    assert t.header == ["label", "x_m"] and [n for n, _ in t.rows] == [4, 7] and t.comments == ["# c", "# later"]
    with pytest.raises(InputError, match="header lacks x_m") as e:
        parse_csv("label\nA\n", "m.csv", required=("label", "x_m"))
    assert e.value.line == 1
    with pytest.raises(InputError, match="twice"):
        parse_csv("a,a\n1,2\n", "m.csv")
    with pytest.raises(InputError, match="no data rows"):
        parse_csv("a,b\n", "m.csv")
    with pytest.raises(InputError, match="3 fields") as e:
        parse_csv("a,b\n1,2\n1,2,3\n", "m.csv")
    assert e.value.line == 3
    p = tmp_path / "x.csv"
    p.write_bytes(b"\xef\xbb\xbfa,b\r\n1,2\r\n")
    assert read_csv(p, ("a", "b")).rows == [(2, {"a": "1", "b": "2"})]


def test_bom_files_read_like_plain_ones(tmp_path):
    """A spreadsheet's byte-order mark: the header no longer "lacks all columns"."""
    from camchar.calib.inputs import read_control_points
    from camchar.colour.manifest import read_manifest
    from camchar.colour.tables import read_table

    f = write_valid_inputs(tmp_path / "v")
    for kind, read in (("points", read_control_points), ("table", read_table), ("manifest", read_manifest)):
        bom = tmp_path / f"bom-{f[kind].name}"
        bom.write_bytes(b"\xef\xbb\xbf" + f[kind].read_bytes())
        a, b = read(f[kind]), read(bom)
        if kind == "points":
            np.testing.assert_array_equal(a.pixels, b.pixels)
        else:
            assert a == b


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_outputs_honour_the_umask(tmp_path, umask, mode):
    old = os.umask(umask)
    try:
        p = atomic.atomic_write_text(tmp_path / "out.txt", "x")
        plain = tmp_path / "plain.txt"
        with open(plain, "w") as f:
            f.write("x")
    finally:
        os.umask(old)
    assert stat.S_IMODE(p.stat().st_mode) == mode == stat.S_IMODE(plain.stat().st_mode)


def test_check_writable_folders_files_permissions(tmp_path, monkeypatch):
    (tmp_path / "f").write_text("x")
    with pytest.raises(InputError, match="is a folder"):
        atomic.check_writable(tmp_path)
    with pytest.raises(InputError, match="is a file, not a folder") as e:
        atomic.check_writable(tmp_path / "f" / "deeper" / "out.json")
    assert e.value.path == str(tmp_path / "f")
    with pytest.raises(OutputExistsError):
        atomic.check_writable(tmp_path / "f")
    atomic.check_writable(tmp_path / "new" / "sub" / "out.json")  # made later, from tmp_path
    # A read-only folder (simulated: the tests may run as root, for whom permissions do not apply)
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, m: False if str(p) == str(tmp_path) else real(p, m))
    with pytest.raises(InputError, match="permission denied") as e:
        atomic.check_writable(tmp_path / "out.json")
    assert e.value.path == str(tmp_path)


def test_atomic_write_names_the_target_not_the_temporary_file(tmp_path, monkeypatch):
    def denied(src, dst):
        raise PermissionError(13, "Permission denied", src)

    monkeypatch.setattr(os, "replace", denied)
    with pytest.raises(InputError) as e:
        atomic.atomic_write_text(tmp_path / "out.json", "{}")
    assert e.value.path == str(tmp_path / "out.json") and ".tmp" not in str(e.value)
    assert list(tmp_path.iterdir()) == []  # the temporary file is gone


@pytest.mark.parametrize("ext", [".png", ".jpg", ".tif", ".bmp", ".pgm", ".ppm", ".webp"])
def test_header_size_matches_the_decoder(ext):
    img = np.random.default_rng(0).integers(0, 255, (37, 53, 1 if ext == ".pgm" else 3), dtype=np.uint8)
    ok, buf = cv2.imencode(ext, img)
    assert ok and header_size(buf.tobytes()) == (53, 37)


def test_header_size_lossless_and_extended_webp():
    img = np.zeros((21, 34, 4), np.uint8)
    img[..., 3] = 128  # alpha: an extended (VP8X) or lossless (VP8L) WebP
    for params in ([cv2.IMWRITE_WEBP_QUALITY, 101], []):
        ok, buf = cv2.imencode(".webp", img, params)
        assert header_size(buf.tobytes()) == (34, 21)


def test_decompression_bomb_is_refused_before_decoding(tmp_path):
    p = tmp_path / "bomb.png"
    p.write_bytes(png_header_only(30000, 30000))
    img, reason = read_image(p)
    assert img is None and "30000 x 30000" in reason and "--max-pixels" in reason
    assert check_header(png_header_only(100, 100), max_pixels=DEFAULT_MAX_PIXELS) == ""
    ok, buf = cv2.imencode(".png", np.zeros((40, 50), np.uint8))
    p.write_bytes(buf.tobytes())
    assert read_image(p)[0].shape == (40, 50)
    assert read_image(p, max_pixels=1999)[0] is None


def test_batch_reports_a_bomb_and_goes_on(tmp_path):
    from camchar.detect.batch import detect_images
    from camchar.targets import Board
    from reliability_inputs import chessboard_image

    cv2.imwrite(str(tmp_path / "a.png"), chessboard_image())
    (tmp_path / "b.png").write_bytes(png_header_only(100000, 100000))
    s = detect_images([tmp_path], Board("chessboard", 9, 6, 0.026), workers=1)
    assert [v.status for v in s.views] == ["found", "unreadable"]
    assert "100000 x 100000" in s.views[1].reason
    s = detect_images([tmp_path / "a.png"], Board("chessboard", 9, 6, 0.026), workers=1,
                      options={"max_pixels": 100})
    assert s.views[0].status == "unreadable"


def test_cli_default_pixel_limit_is_the_library_one():
    from camchar.cli.detect import MAX_PIXELS

    assert MAX_PIXELS == DEFAULT_MAX_PIXELS


def test_detect_checks_the_output_folder_before_detecting(tmp_path, monkeypatch):
    """A read-only output folder is reported at once, not after every image was searched."""
    from typer.testing import CliRunner

    from camchar.cli import app
    from reliability_inputs import chessboard_image

    cv2.imwrite(str(tmp_path / "a.png"), chessboard_image())
    ro = tmp_path / "ro"
    ro.mkdir()
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, m: False if str(p) == str(ro) else real(p, m))
    calls = []
    import camchar.detect.batch as batch

    monkeypatch.setattr(batch, "detect_one", lambda *a, **k: calls.append(a))
    r = CliRunner().invoke(app, ["detect", str(tmp_path / "a.png"), "--cols", "9", "--rows", "6",
                                 "--out", str(ro / "det.json"), "--workers", "1"])
    assert r.exit_code == 2 and "permission denied" in r.output and str(ro) in r.output
    assert calls == [] and list(ro.iterdir()) == []


def test_colour_image_reader_checks_the_header_too(tmp_path):
    from camchar.colour.images import read_image as read_colour

    p = tmp_path / "bomb.png"
    p.write_bytes(png_header_only(30000, 30000))
    with pytest.raises(InputError, match="30000 x 30000") as e:
        read_colour(p)
    assert e.value.path == str(p)


def test_one_error_path_for_os_errors(capsys):
    import typer

    from camchar.cli.common import handle_errors

    @handle_errors
    def command():
        raise IsADirectoryError(21, "Is a directory", "/data/out")

    with pytest.raises(typer.Exit) as e:
        command()
    err = capsys.readouterr().err
    assert e.value.exit_code == 2 and "/data/out: is a folder, not a file" in err and "IsADirectory" not in err


def test_numpy_warnings_silenced_camchar_warnings_kept():
    import warnings

    from camchar.cli.common import handle_errors

    @handle_errors
    def command():
        np.log(np.array([-1.0, 0.0]))
        np.mean(np.array([]))
        warnings.warn("camchar: the board is nearly fronto-parallel", UserWarning)

    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        command()
    assert [str(w.message) for w in seen] == ["camchar: the board is nearly fronto-parallel"]
