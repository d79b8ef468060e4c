"""The bad-input catalogue: every command refuses bad input with one line naming the file or option.

Each case breaks one valid input (see :mod:`reliability_inputs`) or passes one bad option
value and checks what a careful user's test checked:

* the exit code (2 for a fatal input error, 1 for a batch with some inputs rejected);
* that the message names the file (or the option);
* that the output holds no traceback, no exception class name and no NumPy warning;
* that nothing in the working folder was written or changed (except, for a partial batch,
  the outputs it is meant to write).

Most cases run through ``typer.testing.CliRunner`` on ``camchar.cli.app``; a few go through a
real subprocess of the ``camchar`` console script to check the entry point too.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import pytest
from typer.testing import CliRunner

from reliability_inputs import detections_dict, png_header_only, valid_paths, write_valid_inputs

RAW = re.compile(r"Traceback|\b[A-Z][A-Za-z]*(Error|Exception|Warning)\b(?!:? *\d)|RuntimeWarning|cv2\.error|"
                 r"SystemError|KeyError|TypeError|IndexError|ZeroDivision|UnicodeDecode|NotADirectory|IsADirectory|"
                 r"PermissionError|\.tmp\b")
IS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0


@dataclass
class Case:
    """One bad input: ``make(dir, files) -> argv``; ``names``: text the message must contain."""

    id: str
    make: Callable[[Path, dict], list[str]]
    names: str | Callable[[Path], str]
    code: int = 2
    writes: tuple[str, ...] = ()      # outputs a partial batch writes (relative to the folder)
    root_ok: bool = True              # False: the case needs a non-root user (permissions)


def _edit(kind: str, old: str, new: str, name: str | None = None):
    """A case maker: a copy of the valid ``kind`` file with ``old`` replaced by ``new``."""
    def make(d: Path, f: dict) -> Path:
        text = f[kind].read_text()
        assert old in text, (kind, old)
        p = d / (name or ("bad-" + f[kind].name))
        p.write_text(text.replace(old, new, 1))
        return p
    return make


def _bytes(name: str, data: bytes):
    def make(d: Path, f: dict) -> Path:
        p = d / name
        p.write_bytes(data)
        return p
    return make


def _json(name: str, change: Callable[[dict], None]):
    def make(d: Path, f: dict) -> Path:
        doc = detections_dict()
        change(doc)
        p = d / name
        p.write_text(json.dumps(doc))
        return p
    return make


def _set(path: list, value):
    def change(doc):
        o = doc
        for k in path[:-1]:
            o = o[k]
        if value is _DELETE:
            del o[path[-1]]
        else:
            o[path[-1]] = value
    return change


_DELETE = object()
BIN = bytes(range(256)) * 8
BOMB = png_header_only(30000, 30000)
HUGE = png_header_only(100000, 100000)

# --------------------------------------------------------------------------- command builders
def convert(maker, to="json", out="out.json"):
    return lambda d, f: ["convert", str(maker(d, f)), "--to", to, "-o", str(d / out)]


def pose_cal(maker):
    return lambda d, f: ["pose", "-c", str(maker(d, f)), "--avi1", str(f["avi1"])]


def pose_avi1(maker):
    return lambda d, f: ["pose", "-c", str(f["imagecal"]), "--avi1", str(maker(d, f))]


def pose_csv(which, maker):
    def make(d, f):
        args = {"markers": f["markers"], "pixels": f["pixels"], "truth": f["truth"]}
        args[which] = maker(d, f)
        return ["pose", "-c", str(f["imagecal"]), "--markers", str(args["markers"]), "--pixels", str(args["pixels"]),
                "--truth", str(args["truth"])]
    return make


def pose_images(maker):
    return lambda d, f: ["pose", "-c", str(f["imagecal"]), "--markers", str(f["markers"]), "--images", str(maker(d, f))]


def calibrate(maker):
    return lambda d, f: ["calibrate", str(maker(d, f)), "--out", str(d / "cal"), "--models", "heikkila"]


def table(maker):
    return lambda d, f: ["colour", "--from-table", str(maker(d, f))]


def argv(*a):
    return lambda d, f: [x(d, f) if callable(x) else x for x in a]


def file_(kind):
    return lambda d, f: str(f[kind])


def path_(name):
    return lambda d, f: str(d / name)


IFOV = ["ifov", "--square", "0.026", "--pixels-x", "74", "--pixels-y", "78", "--distance", "0.15"]


def ifov(option, value):
    a = list(IFOV)
    if option in a:
        a[a.index(option) + 1] = value
    else:
        a += [option, value]
    return lambda d, f: list(a)


def led(cmd, *extra):
    base = ["led", cmd, "--altitude-km", "1"] + (["--range-m", "300"] if cmd == "choose" else [])
    def make(d, f):
        a = list(base)
        for k in range(0, len(extra), 2):
            if extra[k] in a:
                a[a.index(extra[k]) + 1] = extra[k + 1]
            else:
                a += [extra[k], extra[k + 1](d, f) if callable(extra[k + 1]) else extra[k + 1]]
        return a
    return make


def detect(*extra, inputs=("image",)):
    def make(d, f):
        a = ["detect"] + [str(f[i]) if i in f else str(d / i) for i in inputs]
        a += ["--cols", "9", "--rows", "6", "--spacing", "0.026", "--workers", "1"]
        for k in range(0, len(extra), 2):
            v = extra[k + 1](d, f) if callable(extra[k + 1]) else extra[k + 1]
            if extra[k] in a:
                a[a.index(extra[k]) + 1] = v
            else:
                a += [extra[k], v]
        return a
    return make


def _bomb_folder(name, data, n_good=2):
    def make(d, f):
        sub = d / "shots"
        sub.mkdir(exist_ok=True)
        for k in range(n_good):
            (sub / f"good{k}.png").write_bytes(f["image"].read_bytes())
        (sub / name).write_bytes(data)
        return sub
    return make


def detect_folder(maker, *extra, out="dets.json"):
    def make(d, f):
        return ["detect", str(maker(d, f)), "--cols", "9", "--rows", "6", "--spacing", "0.026", "--workers", "1",
                "--out", str(d / out)] + list(extra)
    return make


def _readonly(name):
    def make(d, f):
        p = d / name
        p.mkdir()
        p.chmod(0o555)
        return p
    return make


def _regular(name):
    def make(d, f):
        p = d / name
        p.write_text("I am a file\n")
        return p
    return make


def _folder(name):
    def make(d, f):
        p = d / name
        p.mkdir(exist_ok=True)
        return p
    return make


def with_prep(prep, make):
    """Run ``prep(d, f)`` (e.g. make a read-only folder) before ``make``."""
    def m(d, f):
        prep(d, f)
        return make(d, f)
    return m


def _yaml_edit(old, new):
    return _edit("opencv", old, new)


def _ros_edit(old, new):
    return _edit("ros", old, new)


def _table_rows(transform):
    def make(d, f):
        lines = f["table"].read_text().splitlines()
        body_start = next(i for i, ln in enumerate(lines) if ln.startswith("camera,"))
        lines = transform(lines, body_start)
        p = d / "bad-table.csv"
        p.write_text("\n".join(lines) + "\n")
        return p
    return make


def _set_field(col, value, row=1):
    def transform(lines, h):
        header = lines[h].split(",")
        cells = lines[h + row].split(",")
        cells[header.index(col)] = value
        lines[h + row] = ",".join(cells)
        return lines
    return transform


def _scale_points(factor):
    def make(d, f):
        out = []
        for ln in f["points"].read_text().splitlines():
            c = ln.split(",")
            if len(c) == 7 and c[0] != "view":
                c[2:] = [repr(float(v) * factor) for v in c[2:]]
            out.append(",".join(c))
        p = d / "scaled.csv"
        p.write_text("\n".join(out) + "\n")
        return p
    return make


def _header_only(kind, keep):
    def make(d, f):
        lines = f[kind].read_text().splitlines()
        p = d / f"header-only-{f[kind].name}"
        p.write_text("\n".join(lines[:keep]) + "\n")
        return p
    return make


def at(name):
    """The message must name this path of the case's folder (not merely contain a short word)."""
    return lambda d: str(d / name)


def _truncate(kind, frac):
    def make(d, f):
        b = f[kind].read_bytes()
        p = d / f"trunc-{f[kind].name}"
        p.write_bytes(b[: int(len(b) * frac)])
        return p
    return make


# ------------------------------------------------------------------------------- the catalogue
IMAGECAL_1E300 = _edit("imagecal", "2.2E-3", "1e300")
CASES: list[Case] = [
    # ---- synth
    Case("synth-views-0", argv("synth", "calib", "--out", path_("s"), "--views", "0"), "--views"),
    Case("synth-views-negative", argv("synth", "calib", "--out", path_("s"), "--views", "-3"), "--views"),
    Case("synth-spacing-nan", argv("synth", "calib", "--out", path_("s"), "--spacing", "nan", "--views", "1"),
         "--spacing"),
    Case("synth-cols-1", argv("synth", "calib", "--out", path_("s"), "--cols", "1", "--views", "1"), "--cols"),
    Case("synth-out-is-file", with_prep(_regular("s"), argv("synth", "calib", "--out", path_("s"), "--views", "1")),
         at("s")),
    Case("synth-noise-nan", argv("synth", "calib", "--out", path_("s"), "--noise-dn", "nan", "--views", "1"),
         "--noise-dn"),
    # ---- detect
    Case("detect-bomb-30000", detect_folder(_bomb_folder("bomb.png", BOMB)), "bomb.png", code=1, writes=("dets.json",)),
    Case("detect-bomb-100000", detect_folder(_bomb_folder("huge.png", HUGE)), "huge.png", code=1,
         writes=("dets.json",)),
    Case("detect-bomb-alone", with_prep(_bytes("bomb.png", BOMB), detect(inputs=("bomb.png",))), "bomb.png"),
    Case("detect-bomb-jpeg-header", detect_folder(_bomb_folder(
        "big.jpg", b"\xff\xd8\xff\xc0\x00\x11\x08\x75\x30\x75\x30\x03\x01\x22\x00\x02\x11\x01\x03\x11\x01"
        + b"\x00" * 64 + b"\xff\xd9")), "big.jpg", code=1, writes=("dets.json",)),
    Case("detect-bomb-bmp-header", detect_folder(_bomb_folder(
        "big.bmp", b"BM" + (0).to_bytes(4, "little") + b"\0\0\0\0" + (54).to_bytes(4, "little")
        + (40).to_bytes(4, "little") + (40000).to_bytes(4, "little", signed=True)
        + (40000).to_bytes(4, "little", signed=True) + b"\x01\x00\x18\x00" + b"\0" * 24 + b"\0" * 64)),
        "big.bmp", code=1, writes=("dets.json",)),
    Case("detect-bomb-pgm-header", detect_folder(_bomb_folder("big.pgm", b"P5\n40000 40000\n255\n" + b"\0" * 64)),
         "big.pgm", code=1, writes=("dets.json",)),
    Case("detect-max-pixels-small", detect_folder(_bomb_folder("x.png", b"", n_good=1), "--max-pixels", "1000"),
         "max-pixels"),
    Case("detect-max-pixels-0", detect("--max-pixels", "0"), "--max-pixels"),
    Case("detect-workers-negative", detect("--workers", "-1"), "--workers"),
    Case("detect-workers-0", detect("--workers", "0"), "--workers"),
    Case("detect-spacing-nan", detect("--spacing", "nan"), "--spacing"),
    Case("detect-spacing-negative", detect("--spacing", "-0.02"), "--spacing"),
    Case("detect-cols-0", detect("--cols", "0"), "--cols"),
    Case("detect-image-size-0", detect("--image-size", "0x0"), "--image-size"),
    Case("detect-image-size-text", detect("--image-size", "big"), "--image-size"),
    Case("detect-every-0", detect("--every", "0", "--video", lambda d, f: str(f["image"])), "--every"),
    Case("detect-missing-input", detect(inputs=("nothing-here.png",)), "nothing-here.png"),
    Case("detect-empty-folder", lambda d, f: ["detect", str(_folder("empty")(d, f)), "--cols", "9", "--rows", "6"],
         at("empty")),
    Case("detect-out-is-folder", detect("--out", lambda d, f: str(_folder("outdir")(d, f))), at("outdir")),
    Case("detect-out-parent-is-file", detect("--out", lambda d, f: str(_regular("afile")(d, f) / "det.json")),
         at("afile")),
    Case("detect-out-readonly", detect("--out", lambda d, f: str(_readonly("ro")(d, f) / "det.json")), "ro",
         root_ok=False),
    Case("detect-overlays-is-file", detect("--overlays", lambda d, f: str(_regular("ov")(d, f))), at("ov")),
    # ---- convert (model readers)
    Case("convert-opencv-fx-0", convert(_yaml_edit("400.,", "0.,")), "bad-cam.opencv.yaml"),
    Case("convert-opencv-fx-nan", convert(_yaml_edit("400.,", ".nan,")), "bad-cam.opencv.yaml"),
    Case("convert-opencv-truncated", convert(_truncate("opencv", 0.6)), "trunc-cam.opencv.yaml"),
    Case("convert-opencv-binary", convert(_bytes("bin.opencv.yaml", b"%YAML:1.0\n" + BIN)), "bin.opencv.yaml"),
    Case("convert-opencv-malformed", convert(_bytes("mal.opencv.yaml", b"%YAML:1.0\ncamera_matrix: !!opencv-matrix\n"
                                                     b"   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1, 2 ]\n")),
         "mal.opencv.yaml"),
    Case("convert-opencv-width-0", convert(_yaml_edit("image_width: 768", "image_width: 0")), "bad-cam.opencv.yaml"),
    Case("convert-opencv-width-huge", convert(_yaml_edit("image_width: 768", "image_width: 1e12")),
         "bad-cam.opencv.yaml"),
    Case("convert-opencv-dist-1e300", convert(_yaml_edit("-0.29999999999999999", "-3.e+300")), "bad-cam.opencv.yaml"),
    Case("convert-ros-fx-0", convert(_ros_edit("400.0", "0.0")), "bad-cam.ros.yaml"),
    Case("convert-ros-data-text", convert(_ros_edit("400.0", "abc")), "bad-cam.ros.yaml"),
    Case("convert-ros-width-negative", convert(_ros_edit("image_width: 768", "image_width: -768")), "bad-cam.ros.yaml"),
    Case("convert-ros-width-text", convert(_ros_edit("image_width: 768", "image_width: wide")), "bad-cam.ros.yaml"),
    Case("convert-ros-binary", convert(_bytes("bin.ros.yaml", BIN), ), "bin.ros.yaml"),
    Case("convert-ros-inf", convert(_ros_edit("400.0", ".inf")), "bad-cam.ros.yaml"),
    Case("convert-mrcal-garbage", convert(_bytes("g.cameramodel", b"{ 'lensmodel': 'LENSMODEL_OPENCV5', ")),
         "g.cameramodel"),
    Case("convert-mrcal-nan", convert(_edit("mrcal", "400", "nan")), "bad-cam.cameramodel"),
    Case("convert-mrcal-size-0", convert(_edit("mrcal", "768", "0")), "bad-cam.cameramodel"),
    Case("convert-json-fx-text", convert(_edit("json", "400.0", '"abc"'), to="opencv", out="o.yaml"), "bad-cam.json"),
    Case("convert-json-fx-0", convert(_edit("json", "400.0", "0"), to="opencv", out="o.yaml"), "bad-cam.json"),
    Case("convert-json-fx-nan", convert(_edit("json", "400.0", "NaN"), to="opencv", out="o.yaml"), "bad-cam.json"),
    Case("convert-json-no-model", convert(_edit("json", '"model"', '"mode"'), to="opencv", out="o.yaml"),
         "bad-cam.json"),
    Case("convert-json-array", convert(_bytes("arr.json", b"[1, 2, 3]"), to="opencv", out="o.yaml"), "arr.json"),
    Case("convert-json-size-0", convert(_edit("json", "768", "0"), to="opencv", out="o.yaml"), "bad-cam.json"),
    Case("convert-json-binary", convert(_bytes("bin.json", b"{" + BIN), to="opencv", out="o.yaml"), "bin.json"),
    Case("convert-imagecal-1e300", convert(IMAGECAL_1E300), "bad-cam.imagecal.txt"),
    Case("convert-imagecal-binary", convert(_bytes("bin.imagecal.txt", BIN)), "bin.imagecal.txt"),
    Case("convert-imagecal-truncated", convert(_truncate("imagecal", 0.9)), "trunc-cam.imagecal.txt"),
    Case("convert-out-is-folder", lambda d, f: ["convert", str(f["opencv"]), "--to", "json", "-o",
                                                str(_folder("odir")(d, f))], at("odir")),
    Case("convert-out-parent-is-file", lambda d, f: ["convert", str(f["opencv"]), "--to", "json", "-o",
                                                     str(_regular("pf")(d, f) / "x.json")], at("pf")),
    Case("convert-out-readonly", lambda d, f: ["convert", str(f["opencv"]), "--to", "json", "-o",
                                               str(_readonly("ro")(d, f) / "x.json")], at("ro"), root_ok=False),
    # ---- ifov
    Case("ifov-distance-nan", ifov("--distance", "nan"), "--distance"),
    Case("ifov-square-inf", ifov("--square", "inf"), "--square"),
    Case("ifov-distance-negative", ifov("--distance", "-0.15"), "--distance"),
    Case("ifov-square-0", ifov("--square", "0"), "--square"),
    Case("ifov-pixels-x-0", ifov("--pixels-x", "0"), "--pixels-x"),
    Case("ifov-pixels-y-nan", ifov("--pixels-y", "nan"), "--pixels-y"),
    Case("ifov-tape-negative", ifov("--tape-mm", "-2"), "--tape-mm"),
    Case("ifov-pixel-err-inf", ifov("--pixel-err", "inf"), "--pixel-err"),
    Case("ifov-image-not-image", lambda d, f: ["ifov", str(_bytes("notes.png", b"hello")(d, f)), "--square", "0.026",
                                               "--distance", "0.15"], "notes.png"),
    Case("ifov-image-bomb", lambda d, f: ["ifov", str(_bytes("bomb.png", BOMB)(d, f)), "--square", "0.026",
                                          "--distance", "0.15"], "bomb.png"),
    # ---- colour tables and manifests
    Case("colour-table-mean-999", table(_table_rows(_set_field("mean", "999"))), "bad-table.csv"),
    Case("colour-table-mean-negative", table(_table_rows(_set_field("mean", "-5"))), "bad-table.csv"),
    Case("colour-table-distance-negative", table(_table_rows(_set_field("distance_m", "-0.15"))), "bad-table.csv"),
    Case("colour-table-sigma-negative", table(_table_rows(_set_field("sigma", "-1"))), "bad-table.csv"),
    Case("colour-table-mean-inf", table(_table_rows(_set_field("mean", "inf"))), "bad-table.csv"),
    Case("colour-table-duplicate-row", table(_table_rows(lambda ls, h: ls[:h + 2] + [ls[h + 1]] + ls[h + 2:])),
         "bad-table.csv"),
    Case("colour-table-binary", table(_bytes("bin.csv", BIN)), "bin.csv"),
    Case("colour-table-header-only", table(_table_rows(lambda ls, h: ls[:h + 1])), "bad-table.csv"),
    Case("colour-table-missing", table(lambda d, f: d / "none.csv"), "none.csv"),
    Case("colour-table-folder", table(_folder("tdir")), at("tdir")),
    Case("colour-analyse-manifest-binary", lambda d, f: ["colour", "analyse", str(_bytes("m.csv", BIN)(d, f)),
                                                         "--out", str(d / "c")], "m.csv"),
    Case("colour-analyse-distance-negative", lambda d, f: ["colour", "analyse",
                                                           str(_edit("manifest", "0.5", "-0.5")(d, f)),
                                                           "--out", str(d / "c")], "bad-manifest.csv"),
    Case("colour-analyse-distance-nan", lambda d, f: ["colour", "analyse", str(_edit("manifest", "0.5", "nan")(d, f)),
                                                      "--out", str(d / "c")], "bad-manifest.csv"),
    Case("colour-analyse-out-is-file", lambda d, f: ["colour", "analyse", str(f["manifest"]), "--out",
                                                     str(_regular("c")(d, f)), "--no-plots"], at("c")),
    Case("colour-detect-detector-garbage", lambda d, f: ["colour", "detect", str(f["image"]), "--detector",
                                                         str(_bytes("det.json", b"{nope")(d, f))], "det.json"),
    Case("colour-find-min-area-0", lambda d, f: ["colour", "find", str(f["image"]), "--manifest-out", str(d / "m.csv"),
                                                 "--min-area", "0"], "--min-area"),
    # ---- atmosphere
    Case("atmosphere-wavelength-nan", argv("atmosphere", "extinction", "--wavelength-nm", "nan", "--altitude-km", "1"),
         "--wavelength-nm"),
    Case("atmosphere-altitude-inf", argv("atmosphere", "extinction", "--wavelength-nm", "550", "--altitude-km", "inf"),
         "--altitude-km"),
    Case("atmosphere-visibility-0", argv("atmosphere", "extinction", "--wavelength-nm", "550", "--altitude-km", "1",
                                         "--visibility-km", "0"), "--visibility-km"),
    Case("atmosphere-visibility-nan", argv("atmosphere", "extinction", "--wavelength-nm", "550", "--altitude-km", "1",
                                           "--visibility-km", "nan"), "--visibility-km"),
    Case("atmosphere-range-negative", argv("atmosphere", "transmittance", "--wavelength-nm", "550", "--range-m", "-1",
                                           "--altitude-km", "1"), "--range-m"),
    Case("atmosphere-range-nan", argv("atmosphere", "transmittance", "--wavelength-nm", "550", "--range-m", "nan",
                                      "--altitude-km", "1"), "--range-m"),
    Case("atmosphere-slant-nan", argv("atmosphere", "transmittance", "--wavelength-nm", "550", "--range-m", "100",
                                      "--altitude-km", "1", "--slant-to-km", "nan"), "--slant-to-km"),
    # ---- led
    Case("led-choose-snr-nan", led("choose", "--snr", "nan"), "--snr"),
    Case("led-choose-clutter-negative", led("choose", "--clutter-contrast", "-1"), "--clutter-contrast"),
    Case("led-choose-range-nan", led("choose", "--range-m", "nan"), "--range-m"),
    Case("led-choose-altitude-nan", led("choose", "--altitude-km", "nan"), "--altitude-km"),
    Case("led-choose-altitude-200", led("choose", "--altitude-km", "200"), "--altitude-km"),
    Case("led-choose-background-negative", led("choose", "--background-cd-m2", "-1"), "--background-cd-m2"),
    Case("led-choose-visibility-negative", led("choose", "--visibility-km", "-1"), "--visibility-km"),
    Case("led-choose-camera-model-garbage", led("choose", "--camera-model",
                                                lambda d, f: str(_bytes("cm.json", b"{x")(d, f))), "cm.json"),
    Case("led-choose-out-is-file", led("choose", "--out", lambda d, f: str(_regular("vis")(d, f))), at("vis")),
    Case("led-range-altitude-200", led("range", "--altitude-km", "200"), "--altitude-km"),
    Case("led-range-snr-0", led("range", "--snr", "0"), "--snr"),
    Case("led-range-leds-file-garbage", led("range", "--leds-file", lambda d, f: str(_bytes("leds.yaml", BIN)(d, f))),
         "leds.yaml"),
    Case("led-range-leds-file-missing", led("range", "--leds-file", lambda d, f: str(d / "noleds.yaml")),
         "noleds.yaml"),
    # ---- pose
    Case("pose-imagecal-1e300", pose_cal(IMAGECAL_1E300), "bad-cam.imagecal.txt"),
    Case("pose-imagecal-origin-huge", pose_cal(_edit("imagecal", "383.5", "1e300")), "bad-cam.imagecal.txt"),
    Case("pose-avi1-1e300", pose_avi1(_edit("avi1", "-0.67", "1e300")), "bad-pos0000.txt"),
    Case("pose-avi1-nan", pose_avi1(_edit("avi1", "-0.67", "nan")), "bad-pos0000.txt"),
    Case("pose-avi1-binary", pose_avi1(_bytes("bin.txt", BIN)), "bin.txt"),
    Case("pose-avi1-pixel-1e300", pose_avi1(_edit("avi1", "416", "1e300")), "bad-pos0000.txt"),
    Case("pose-sigma-nan", lambda d, f: pose_avi1(lambda d, f: f["avi1"])(d, f) + ["--sigma", "nan"], "--sigma"),
    Case("pose-sigma-negative", lambda d, f: pose_avi1(lambda d, f: f["avi1"])(d, f) + ["--sigma", "-1"], "--sigma"),
    Case("pose-camera-5", lambda d, f: pose_avi1(lambda d, f: f["avi1"])(d, f) + ["--camera", "5"], "cam.imagecal.txt"),
    # an image bomb is refused from its header (read_image), before a 2.7 GB decode
    Case("pose-images-bomb", pose_images(_bomb_folder("bomb.png", BOMB, n_good=0)),
         "bomb.png: the header declares 30000 x 30000"),
    Case("pose-images-bomb-jpeg-header", pose_images(_bomb_folder(
        "big.jpg", b"\xff\xd8\xff\xc0\x00\x11\x08\x75\x30\x75\x30\x03\x01\x22\x00\x02\x11\x01\x03\x11\x01"
        + b"\x00" * 64 + b"\xff\xd9", n_good=0)), "big.jpg: the header declares 30000 x 30000"),
    Case("pose-images-not-image", pose_images(_bomb_folder("notes.png", b"hello", n_good=0)),
         "notes.png: not a decodable image"),
    Case("pose-images-truncated-jpeg", pose_images(_bomb_folder("cut.jpg", b"\xff\xd8\xff\xe0" + b"\0" * 64,
                                                                n_good=0)), "cut.jpg: truncated JPEG"),
    Case("pose-markers-header-only", pose_csv("markers", _header_only("markers", 1)), "header-only-markers.csv"),
    Case("pose-markers-binary", pose_csv("markers", _bytes("m.csv", BIN)), "m.csv"),
    Case("pose-markers-1e300", pose_csv("markers", _edit("markers", "-0.67", "1e300")), "bad-markers.csv"),
    Case("pose-pixels-binary", pose_csv("pixels", _bytes("px.csv", BIN)), "px.csv"),
    Case("pose-truth-missing-column", pose_csv("truth", _edit("truth", "z_m", "zz")), "bad-truth.csv"),
    Case("pose-truth-nan", pose_csv("truth", _edit("truth", "-5.86", "nan")), "bad-truth.csv"),
    Case("pose-out-is-file",
         lambda d, f: pose_avi1(lambda d, f: f["avi1"])(d, f) + ["--out", str(_regular("po")(d, f))],
         "po"),
    Case("pose-calibration-missing", pose_cal(lambda d, f: d / "nocal.txt"), "nocal.txt"),
    # ---- report
    Case("report-missing-folder", argv("report", path_("nores"), "-o", path_("r.pdf")), at("nores")),
    Case("report-out-is-folder", lambda d, f: ["report", str(_folder("res")(d, f)), "-o", str(_folder("pdfdir")(d, f))],
         "pdfdir"),
    # ---- calibrate's input readers
    Case("calibrate-det-no-board", calibrate(_json("d.json", _set(["board"], _DELETE))), "d.json"),
    Case("calibrate-det-board-not-dict", calibrate(_json("d.json", _set(["board"], 5))), "d.json"),
    Case("calibrate-det-cols-text", calibrate(_json("d.json", _set(["board", "cols"], "nine"))), "d.json"),
    Case("calibrate-det-views-not-list", calibrate(_json("d.json", _set(["views"], {"a": 1}))), "d.json"),
    Case("calibrate-det-view-not-dict", calibrate(_json("d.json", _set(["views", 0], 7))), "d.json"),
    Case("calibrate-det-pixels-missing", calibrate(_json("d.json", _set(["views", 0, "pixels"], _DELETE))), "d.json"),
    Case("calibrate-det-pixels-null", calibrate(_json("d.json", _set(["views", 0, "pixels"], None))), "d.json"),
    Case("calibrate-det-pixel-null", calibrate(_json("d.json", _set(["views", 0, "pixels", 3], [None, 2.0]))),
         "d.json"),
    Case("calibrate-det-pixels-text", calibrate(_json("d.json", _set(["views", 0, "pixels"], "abc"))), "d.json"),
    Case("calibrate-det-pixels-ragged", calibrate(_json("d.json", _set(["views", 0, "pixels", 2], [1.0]))), "d.json"),
    Case("calibrate-det-image-size-0", calibrate(_json("d.json", lambda doc: [v.update(image_size=[0, 0])
                                                                             for v in doc["views"]]
                                                       and doc.update(image_size=[0, 0]))), "d.json"),
    Case("calibrate-det-image-size-text", calibrate(_json("d.json", _set(["views", 0, "image_size"], "big"))),
         "d.json"),
    Case("calibrate-det-pixels-1e300", calibrate(_json("d.json", _set(["views", 0, "pixels", 0], [1e300, 1.0]))),
         "d.json"),
    Case("calibrate-det-status-unknown", calibrate(_json("d.json", _set(["views", 0, "status"], "great"))), "d.json"),
    Case("calibrate-det-ids-float", calibrate(_json("d.json", _set(["views", 0, "ids", 0], 0.5))), "d.json"),
    Case("calibrate-det-binary", calibrate(_bytes("d.json", BIN)), "d.json"),
    Case("calibrate-det-not-object", calibrate(_bytes("d.json", b"[]")), "d.json"),
    Case("calibrate-csv-header-only", calibrate(_header_only("points", 2)), "header-only-points.csv"),
    Case("calibrate-csv-binary", calibrate(_bytes("p.csv", BIN)), "p.csv"),
    Case("calibrate-csv-scaled-1e12", calibrate(_scale_points(1e12)), "scaled.csv"),
    Case("calibrate-csv-image-size-0", calibrate(_edit("points", "# image_size: 768 576", "# image_size: 0 0")),
         "bad-points.csv"),
    Case("calibrate-csv-pixel-outside", calibrate(_edit("points", "# image_size: 768 576", "# image_size: 76 57")),
         "bad-points.csv"),
    Case("calibrate-csv-short-row", calibrate(_edit("points", "v0,0,", "v0,")), "bad-points.csv"),
    Case("calibrate-csv-bom-binary", calibrate(_bytes("bb.csv", b"\xef\xbb\xbf" + BIN)), "bb.csv"),
    Case("calibrate-out-is-file", lambda d, f: ["calibrate", str(f["detections"]), "--out", str(_regular("calf")(d, f)),
                                                "--models", "heikkila"], at("calf")),
    Case("calibrate-det-missing", calibrate(lambda d, f: d / "nodet.json"), "nodet.json"),
    Case("detect-truncated-png-in-batch", detect_folder(_bomb_folder("cut.png", b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR")),
         "cut.png", code=1, writes=("dets.json",)),
    Case("convert-missing-file", convert(lambda d, f: d / "nofile.yaml"), "nofile.yaml"),
    Case("convert-imagecal-camera-count-huge", convert(_edit("imagecal", "  2      10", "  99999999      10")),
         "bad-cam.imagecal.txt"),
]


def _snapshot(d: Path) -> dict:
    out = {}
    for p in sorted(d.rglob("*")):
        try:
            st = p.lstat()
        except OSError:
            continue
        out[str(p.relative_to(d))] = (st.st_size, st.st_mtime_ns, st.st_mode)
    return out


@pytest.fixture(scope="module")
def valid(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("valid")
    write_valid_inputs(d)
    return d


def _setup(tmp_path: Path, valid: Path) -> dict:
    import shutil

    for p in valid.iterdir():
        shutil.copy2(p, tmp_path / p.name)
    return valid_paths(tmp_path)


def _check(case: Case, d: Path, code: int, output: str, before: dict) -> None:
    needle = case.names(d) if callable(case.names) else case.names
    assert code == case.code, f"exit {code}, expected {case.code}: {output}"
    assert needle in output, f"{needle!r} not named in: {output}"
    assert not RAW.search(output), f"raw exception text in: {output}"
    lines = [ln for ln in output.splitlines() if ln.startswith("error:")]
    if case.code == 2:
        assert len(lines) == 1 and "error:" in output, output
        assert len(lines[0]) < 400, output
    after = _snapshot(d)
    for k in case.writes:
        after.pop(k, None)
    assert after == before, f"files changed: {set(after.items()) ^ set(before.items())}"


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input(case: Case, tmp_path: Path, valid: Path, monkeypatch):
    if IS_ROOT and not case.root_ok:
        pytest.skip("permissions do not apply to root")
    from camchar.cli import app
    from camchar.cli.common import state

    files_ = _setup(tmp_path, valid)
    args = case.make(tmp_path, files_)
    before = _snapshot(tmp_path)
    monkeypatch.setattr(state, "quiet", False)
    monkeypatch.setattr(state, "verbose", False)
    result = CliRunner().invoke(app, [str(a) for a in args])
    output = result.output
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        pytest.fail(f"raised {type(result.exception).__name__}: {result.exception}")
    _check(case, tmp_path, result.exit_code, output, before)


SUBPROCESS = ["detect-bomb-100000", "convert-opencv-fx-0", "ifov-distance-nan", "calibrate-det-no-board",
              "pose-imagecal-1e300", "colour-table-binary", "pose-images-bomb"]


@pytest.mark.slow
@pytest.mark.parametrize("name", SUBPROCESS)
def test_bad_input_entry_point(name: str, tmp_path: Path, valid: Path):
    """The same cases through the real ``camchar`` console script (its exit code and streams)."""
    case = next(c for c in CASES if c.id == name)
    exe = Path(sys.executable).with_name("camchar")
    files_ = _setup(tmp_path, valid)
    args = case.make(tmp_path, files_)
    before = _snapshot(tmp_path)
    src = str(Path(__file__).resolve().parents[2] / "src")
    env = dict(os.environ, PYTHONPATH=src + os.pathsep + os.environ.get("PYTHONPATH", ""), COLUMNS="200")
    r = subprocess.run([str(exe)] + [str(a) for a in args], capture_output=True, text=True, env=env, timeout=120)
    _check(case, tmp_path, r.returncode, r.stdout + r.stderr, before)


@pytest.mark.parametrize("kind, args", [
    ("table", ["colour", "--from-table", "{}"]),
    ("markers", ["pose", "-c", "{imagecal}", "--markers", "{}", "--pixels", "{pixels}"]),
])
def test_byte_order_mark_is_accepted(kind, args, tmp_path, valid):
    """A spreadsheet's UTF-8 byte-order mark does not make the header "lack all columns"."""
    from camchar.cli import app

    f = _setup(tmp_path, valid)
    bom = tmp_path / f"bom-{f[kind].name}"
    bom.write_bytes(b"\xef\xbb\xbf" + f[kind].read_bytes())
    argv_ = [a.format(bom, imagecal=f["imagecal"], pixels=f["pixels"]) for a in args]
    r = CliRunner().invoke(app, argv_)
    assert r.exit_code == 0, r.output
    assert not RAW.search(r.output)
