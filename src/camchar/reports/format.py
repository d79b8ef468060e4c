"""Number formatting for the report: every digit the report prints is chosen here.

The report prints the numbers of the result files as stored; these functions decide only how
many digits. A missing value (None) prints as an em dash, so a table never shows "None".

Examples
--------
>>> fmt_px(0.21349), fmt_num(512.345678), fmt_std(0.0123456), fmt_deg(91.98569)
('0.213', '512.346', '0.012', '91.99')
>>> fmt_range(1234.567), fmt_range(0.0), fmt_range(1e5), fmt_range(None)
('1235', '0', '>= 1e+05', '—')
>>> fmt(0.12345, "{:.2f}"), fmt(True), fmt("x")
('0.12', '—', '—')
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["DASH", "is_num", "fmt", "fmt_px", "fmt_num", "fmt_std", "fmt_deg", "fmt_mrad", "fmt_range",
           "fmt_pct", "R_MAX_M"]

#: What a missing value prints as.
DASH = "—"
#: ``camchar.atmosphere``'s upper search bracket for a detection range: a range equal to it means "at least".
R_MAX_M = 1e5


def is_num(v) -> bool:
    """A real number (bool excluded)."""
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


def fmt(v, spec: str = "{:.3g}") -> str:
    """``spec.format(v)`` for a finite number; ``DASH`` for anything else (None, text, bool)."""
    if not is_num(v):
        return DASH
    v = float(v)
    if math.isnan(v):
        return DASH
    return spec.format(v) if math.isfinite(v) else str(v)


def fmt_px(v) -> str:
    """Pixel errors: three decimals."""
    return fmt(v, "{:.3f}")


def fmt_num(v) -> str:
    """General numbers: six significant digits."""
    return fmt(v, "{:.6g}")


def fmt_std(v) -> str:
    """Standard deviations: two significant digits."""
    return fmt(v, "{:.2g}")


def fmt_deg(v) -> str:
    """Angles in degrees: two decimals."""
    return fmt(v, "{:.2f}")


def fmt_mrad(v_rad) -> str:
    """An angle given in radians, printed in milliradians with three significant digits."""
    return fmt(None if not is_num(v_rad) else float(v_rad) * 1e3, "{:.3g}")


def fmt_pct(v) -> str:
    """A percentage: one decimal."""
    return fmt(v, "{:.1f}")


def fmt_range(v) -> str:
    """A detection range in metres, four significant digits; the search bracket as ``>=``."""
    if is_num(v) and math.isfinite(float(v)) and float(v) >= R_MAX_M:
        return f">= {R_MAX_M:.0e}"
    return fmt(v, "{:.4g}")
