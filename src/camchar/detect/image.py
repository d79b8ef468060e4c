"""Image helpers shared by the detectors."""

from __future__ import annotations

import cv2
import numpy as np

from camchar.errors import InputError

__all__ = ["to_gray"]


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
        scale = 255.0 if np.nanmax(img) <= 1.0 else 1.0
        return np.clip(np.nan_to_num(img) * scale + 0.5, 0, 255).astype(np.uint8)
    return np.clip(img, 0, 255).astype(np.uint8)
