"""Reading images for colour measurement: 8/16-bit, grey or RGB, as ``(M, N, C)`` arrays.

OpenCV reads the file (PNG, TIFF, JPEG, ...) unchanged, so 16-bit stays 16-bit; BGR is
turned into RGB and an alpha channel dropped. Anything that is not 8- or 16-bit unsigned is
refused: the GIMP statistics work on integer levels.

Examples
--------
>>> import numpy as np
>>> img = as_channels(np.zeros((4, 5), np.uint8))
>>> img.shape, channel_names(img)
((4, 5, 1), ('V',))
>>> white_level(np.uint16)
65535
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from camchar.errors import InputError

__all__ = ["read_image", "write_image", "as_channels", "channel_names", "white_level", "saturation_level"]


def white_level(dtype) -> int:
    """Largest level of an unsigned integer image type (255 or 65535)."""
    dtype = np.dtype(dtype)
    if dtype not in (np.dtype(np.uint8), np.dtype(np.uint16)):
        raise InputError(f"unsupported pixel type {dtype}; 8- or 16-bit unsigned expected")
    return int(np.iinfo(dtype).max)


def saturation_level(dtype, level_8bit: float = 250.0) -> float:
    """The "saturated" threshold: ``level_8bit`` on the 8-bit scale, scaled for 16-bit.

    >>> saturation_level(np.uint8), round(saturation_level(np.uint16), 1)
    (250.0, 64250.0)
    """
    return float(level_8bit) * white_level(dtype) / 255.0


def as_channels(image: np.ndarray) -> np.ndarray:
    """Return ``image`` as ``(M, N, C)`` with C = 1 (grey) or 3 (RGB); alpha dropped."""
    image = np.asarray(image)
    white_level(image.dtype)
    if image.ndim == 2:
        return image[:, :, None]
    if image.ndim == 3 and image.shape[2] in (1, 3):
        return image
    if image.ndim == 3 and image.shape[2] in (2, 4):
        return image[:, :, : image.shape[2] - 1]
    raise InputError(f"image shape {image.shape} is neither grey (M, N) nor RGB (M, N, 3)")


def channel_names(image: np.ndarray) -> tuple[str, ...]:
    """``("R", "G", "B")`` for colour images, ``("V",)`` for grey."""
    return ("R", "G", "B") if as_channels(image).shape[2] == 3 else ("V",)


def read_image(path: str | Path) -> np.ndarray:
    """Read an 8- or 16-bit image file as ``(M, N, C)`` RGB or grey.

    Parameters
    ----------
    path : str or Path
        Image file.

    Returns
    -------
    image : (M, N, C) ndarray of uint8 or uint16
        C = 3 (RGB order) or 1 (grey).

    Raises
    ------
    InputError
        The file is missing, unreadable or of an unsupported pixel type (the message names it).
    """

    path = Path(path)
    if not path.is_file():
        raise InputError("image file not found", path)
    from camchar.detect.image import read_image as read_checked

    img, reason = read_checked(path)  # the header checked against the pixel limit before decoding
    if img is None and reason != "not a decodable image":
        raise InputError(f"cannot read image: {reason}", path)
    if img is None:
        raise InputError("cannot read image (not an image file or corrupt)", path)
    if img.dtype not in (np.uint8, np.uint16):
        raise InputError(f"unsupported pixel type {img.dtype}; 8- or 16-bit unsigned expected", path)
    if img.ndim == 3 and img.shape[2] >= 3:
        img = img[:, :, 2::-1]  # BGR(A) -> RGB
    return np.ascontiguousarray(as_channels(img))


def write_image(path: str | Path, image: np.ndarray) -> Path:
    """Write an RGB or grey 8/16-bit image (PNG or TIFF keep 16 bits)."""
    import cv2

    from camchar.io.atomic import atomic_write_bytes

    path = Path(path)
    img = as_channels(image)
    img = img[:, :, 0] if img.shape[2] == 1 else img[:, :, ::-1]
    ok, buf = cv2.imencode(path.suffix or ".png", np.ascontiguousarray(img))
    if not ok:
        raise InputError("cannot encode image", path)
    return atomic_write_bytes(path, buf.tobytes())
