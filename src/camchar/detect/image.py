"""Reading images for the detectors: the header checked before decoding, then grey conversion.

A decoder allocates what the header declares: an 875 kB PNG that declares 30000 x 30000
pixels takes gigabytes, and beyond OpenCV's own limit (2^30 pixels) ``cv2.imdecode`` fails an
assertion. :func:`header_size` reads width and height from the header of a PNG, JPEG, TIFF,
BMP, PNM or WebP file without decoding (a few bytes; JPEG: the first start-of-frame marker),
and :func:`read_image` refuses an image above ``max_pixels`` (default
:data:`DEFAULT_MAX_PIXELS`) with a reason, so a batch reports it as unreadable and goes on.

References
----------
- PNG (ISO/IEC 15948:2004) section 11.2.2, IHDR; JPEG (ITU-T T.81) section B.2.2, SOFn;
  TIFF 6.0 tags 256/257; BMP BITMAPINFOHEADER; Netpbm PNM; WebP container (RIFF, VP8/VP8L/VP8X).

Examples
--------
>>> import numpy as np, cv2
>>> ok, png = cv2.imencode(".png", np.zeros((48, 64), np.uint8))
>>> header_size(png.tobytes())
(64, 48)
>>> check_header(png.tobytes(), max_pixels=1000)
'the header declares 64 x 48 = 3072 pixels, above the limit of 1000 (camchar detect --max-pixels raises it)'
"""

from __future__ import annotations

import re
import struct
from pathlib import Path

import cv2
import numpy as np

from camchar.errors import InputError

__all__ = ["to_gray", "header_size", "check_header", "read_image", "DEFAULT_MAX_PIXELS"]

#: Default pixel limit: 100 megapixels (a 10000 x 10000 image; 300-1200 MB decoded).
DEFAULT_MAX_PIXELS = 100_000_000


def _png(b: bytes):
    if b[:8] == b"\x89PNG\r\n\x1a\n" and len(b) >= 24 and b[12:16] == b"IHDR":
        return struct.unpack(">II", b[16:24])
    return None


def _jpeg(b: bytes):
    if b[:2] != b"\xff\xd8":
        return None
    i = 2
    while i + 4 <= len(b):
        if b[i] != 0xFF:
            i += 1
            continue
        marker = b[i + 1]
        if marker in (0xD8, 0x01) or 0xD0 <= marker <= 0xD7 or marker == 0xFF:
            i += 1 if marker == 0xFF else 2
            continue
        (seg,) = struct.unpack(">H", b[i + 2:i + 4])
        if 0xC0 <= marker <= 0xCF and marker not in (0xC4, 0xC8, 0xCC):
            if i + 9 > len(b):
                return None
            h, w = struct.unpack(">HH", b[i + 5:i + 9])
            return w, h
        i += 2 + seg
    return None


def _tiff(b: bytes):
    if b[:4] not in (b"II*\x00", b"MM\x00*"):
        return None
    e = "<" if b[:2] == b"II" else ">"
    try:
        (off,) = struct.unpack(e + "I", b[4:8])
        (n,) = struct.unpack(e + "H", b[off:off + 2])
        size = {}
        for k in range(n):
            tag, typ, _, val = struct.unpack(e + "HHI4s", b[off + 2 + 12 * k: off + 14 + 12 * k])
            if tag in (256, 257):
                size[tag] = struct.unpack(e + ("H" if typ == 3 else "I"), val[:2] if typ == 3 else val)[0]
    except struct.error:
        return None
    return (size[256], size[257]) if len(size) == 2 else None


def _bmp(b: bytes):
    if b[:2] != b"BM" or len(b) < 26:
        return None
    (hsize,) = struct.unpack("<I", b[14:18])
    if hsize == 12:
        return struct.unpack("<HH", b[18:22])
    w, h = struct.unpack("<ii", b[18:26])
    return abs(w), abs(h)


_PNM = re.compile(rb"^P[1-6](?:\s+|#[^\n]*\n)+(\d+)(?:\s+|#[^\n]*\n)+(\d+)")


def _pnm(b: bytes):
    m = _PNM.match(b[:512])
    return (int(m.group(1)), int(m.group(2))) if m else None


def _webp(b: bytes):
    if b[:4] != b"RIFF" or b[8:12] != b"WEBP" or len(b) < 30:
        return None
    kind = b[12:16]
    if kind == b"VP8X":
        w = int.from_bytes(b[24:27], "little") + 1
        h = int.from_bytes(b[27:30], "little") + 1
        return w, h
    if kind == b"VP8L":
        v = int.from_bytes(b[21:25], "little")
        return (v & 0x3FFF) + 1, ((v >> 14) & 0x3FFF) + 1
    if kind == b"VP8 ":
        w, h = struct.unpack("<HH", b[26:30])
        return w & 0x3FFF, h & 0x3FFF
    return None


_READERS = {"png": _png, "jpeg": _jpeg, "tiff": _tiff, "bmp": _bmp, "pnm": _pnm, "webp": _webp}


def header_size(data: bytes) -> tuple[int, int] | None:
    """``(width, height)`` declared by an image file's header, or None when not recognised.

    Parameters
    ----------
    data : bytes
        The file's content (only the first bytes are needed, except for JPEG and TIFF, whose
        size may sit further in).
    """
    for read in _READERS.values():
        got = read(data)
        if got is not None:
            return int(got[0]), int(got[1])
    return None


def check_header(data: bytes, max_pixels: int = DEFAULT_MAX_PIXELS) -> str:
    """The reason an image must not be decoded (empty size, above ``max_pixels``), or ``""``."""
    size = header_size(data)
    if size is None:
        return ""
    w, h = size
    if w <= 0 or h <= 0:
        return f"the header declares an empty image ({w} x {h} pixels)"
    if w * h > max_pixels:
        return (f"the header declares {w} x {h} = {w * h} pixels, above the limit of {max_pixels} "
                "(camchar detect --max-pixels raises it)")
    return ""


def read_image(path: str | Path, max_pixels: int = DEFAULT_MAX_PIXELS,
               flags: int = cv2.IMREAD_UNCHANGED) -> tuple[np.ndarray | None, str]:
    """Read an image file as stored; ``(image, "")``, or ``(None, reason)`` when it cannot be used.

    Parameters
    ----------
    path : str or Path
    max_pixels : int
        Largest ``width * height`` decoded (checked in the header first).
    flags : int
        ``cv2.imdecode`` flags (default: as stored).
    """
    try:
        data = Path(path).read_bytes()
    except OSError as e:
        from camchar.io.textfile import os_error_message

        return None, f"cannot read ({os_error_message(e)})"
    if not data:
        return None, "empty file (0 bytes)"
    if data[:2] == b"\xff\xd8" and data.rfind(b"\xff\xd9") == -1:
        return None, "truncated JPEG (no end-of-image marker)"
    reason = check_header(data, max_pixels)
    if reason:
        return None, reason
    try:
        img = cv2.imdecode(np.frombuffer(data, np.uint8), flags)
    except cv2.error as e:
        return None, f"not a decodable image ({str(e).strip().splitlines()[-1].split(') ')[-1]})"
    if img is None or img.size == 0:
        return None, "not a decodable image"
    if img.shape[0] * img.shape[1] > max_pixels:
        return None, (f"image is {img.shape[1]} x {img.shape[0]} pixels, above the limit of {max_pixels} "
                      "(camchar detect --max-pixels raises it)")
    return img, ""


def to_gray(image: np.ndarray) -> np.ndarray:
    """``(H, W)`` uint8 grey version of a grey, BGR or BGRA image (8 or 16 bit, or float 0-1)."""
    img = np.asarray(image)
    if img.ndim == 3 and img.shape[2] == 1:
        img = img[..., 0]
    if img.ndim == 3:
        code = {3: cv2.COLOR_BGR2GRAY, 4: cv2.COLOR_BGRA2GRAY}.get(img.shape[2])
        if code is None:
            raise InputError(f"image has {img.shape[2]} channels; expected 1, 3 or 4")
        img = cv2.cvtColor(img, code)
    if img.ndim != 2:
        raise InputError(f"expected a 2-D image, got shape {img.shape}")
    if img.dtype == np.uint8:
        return img
    if img.dtype == np.uint16:
        return (img / 257.0 + 0.5).astype(np.uint8)
    if np.issubdtype(img.dtype, np.floating):
        finite = img[np.isfinite(img)]
        scale = 255.0 if finite.size and finite.max() <= 1.0 else 1.0
        return np.clip(np.nan_to_num(img) * scale + 0.5, 0, 255).astype(np.uint8)
    return np.clip(img, 0, 255).astype(np.uint8)
