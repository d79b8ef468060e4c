"""Mfitvid's text layout of the curvature, covariance and correlation matrices: writer and parser.

Layout (Mfitvid "modelfit" v 1.10, Hobbs 2003; the example is the fit of image 17 July 0013 in
the Cranfield University MSc thesis, 2008, College of Aeronautics)::

    # Curvature and covariance matrices from modelfit, v 1.10
    # Calculated on Tue Aug 05 18:38:26 2008
    # Source file is spycamimage17JLY13dat.txt
    # SVD routines have deleted 0 (fit), 0 (error bounds) eigenvectors
    # Curvature matrix (alpha):
      6   6
      1.077940e+002 -1.273632e+002 ...
    # Covariance matrix (covar):
      6   6
      ...
    vector of covariance eigenvalues
      0.046283  0.023172 ...
    # Correlation matrix (corr):
      6   6
      ...

Numbers are written as Mfitvid's C runtime did (three-digit exponents, ``1.077940e+002``); the
parser accepts two or three digits.

References
----------
- Hobbs, S. E. (2003). Cranfield College of Aeronautics Report 208 (Mfitvid).
- Cranfield University MSc thesis (2008, College of Aeronautics): the example output above.

Examples
--------
>>> import numpy as np
>>> a = np.diag([107.794, 2.0, 3.0])
>>> text = format_mfitvid_matrices(a, np.linalg.inv(a), source="x.txt", when="Tue Aug 05 18:38:26 2008")
>>> print(text.splitlines()[6])
  1.077940e+002  0.000000e+000  0.000000e+000
>>> m = parse_mfitvid_matrices(text)
>>> bool(np.allclose(m["alpha"], a, rtol=1e-6)), m["source"], m["deleted"]
(True, 'x.txt', (0, 0))
"""

from __future__ import annotations

import datetime as _dt
import re

import numpy as np

from camchar.errors import InputError

__all__ = ["format_mfitvid_matrices", "parse_mfitvid_matrices", "fmt_e3"]


def fmt_e3(x: float) -> str:
    """``% .6e`` with a three-digit exponent, as Mfitvid printed (``-1.273632e+002``)."""
    s = f"{x: .6e}"
    mant, exp = s.split("e")
    return f"{mant}e{exp[0]}{int(exp[1:]):03d}"


def _matrix(lines, M):
    M = np.asarray(M, dtype=float)
    lines.append(f"{M.shape[0]:3d}{M.shape[1]:4d}")
    for row in M:
        lines.append(" " + " ".join(fmt_e3(v) for v in row))


def format_mfitvid_matrices(alpha, covar, corr=None, source: str = "", when: str | None = None,
                            deleted: tuple[int, int] = (0, 0), version: str = "camchar") -> str:
    """Mfitvid-layout text of the curvature (``alpha``), covariance and correlation matrices."""
    alpha = np.asarray(alpha, dtype=float)
    covar = np.asarray(covar, dtype=float)
    if corr is None:
        s = np.sqrt(np.clip(np.diag(covar), 0, None))
        with np.errstate(divide="ignore", invalid="ignore"):
            corr = covar / np.outer(s, s)
    when = when or _dt.datetime.now().strftime("%a %b %d %H:%M:%S %Y")
    lines = [
        f"# Curvature and covariance matrices from modelfit, v 1.10 (layout; written by {version})",
        f"# Calculated on {when}",
        f"# Source file is {source}",
        f"# SVD routines have deleted {deleted[0]} (fit), {deleted[1]} (error bounds) eigenvectors",
        "# Curvature matrix (alpha):",
    ]
    _matrix(lines, alpha)
    lines.append("# Covariance matrix (covar):")
    _matrix(lines, covar)
    lines.append("vector of covariance eigenvalues")
    ev = np.linalg.eigvalsh((covar + covar.T) / 2)[::-1]
    lines.append("".join(f"{v:10.6f}" for v in ev))
    lines.append("# Correlation matrix (corr):")
    _matrix(lines, corr)
    return "\n".join(lines) + "\n"


_SECTIONS = {"curvature": "alpha", "covariance": "covar", "correlation": "corr"}


def parse_mfitvid_matrices(text: str, path=None) -> dict:
    """Parse Mfitvid-layout matrices: ``alpha``, ``covar``, ``corr`` (ndarrays), ``eigenvalues``,
    ``source``, ``calculated``, ``deleted`` (fit, error bounds)."""
    lines = text.splitlines()
    out: dict = {"source": None, "calculated": None, "deleted": None, "eigenvalues": None}
    i = 0
    while i < len(lines):
        ln = lines[i].strip()
        low = ln.lower()
        if low.startswith("#"):
            m = re.search(r"source file is\s*(.*)$", ln, re.I)
            if m:
                out["source"] = m.group(1).strip()
            m = re.search(r"calculated on\s*(.*)$", ln, re.I)
            if m:
                out["calculated"] = m.group(1).strip()
            m = re.search(r"deleted\s+(\d+)\s*\(fit\),\s*(\d+)", ln, re.I)
            if m:
                out["deleted"] = (int(m.group(1)), int(m.group(2)))
            key = next((v for k, v in _SECTIONS.items() if k + " matrix" in low), None)
            if key:
                if i + 1 >= len(lines):
                    raise InputError(f"{key} matrix: missing size line", path, i + 1)
                try:
                    r, c = (int(t) for t in lines[i + 1].split())
                except ValueError:
                    raise InputError(f"{key} matrix: expected a size line 'rows cols', got {lines[i + 1]!r}",
                                     path, i + 2) from None
                rows = []
                for k in range(r):
                    n = i + 2 + k
                    if n >= len(lines):
                        raise InputError(f"{key} matrix ends after {k} of {r} rows", path, n)
                    try:
                        vals = [float(t) for t in lines[n].split()]
                    except ValueError:
                        raise InputError(f"{key} matrix: non-numeric value in row {k + 1}", path, n + 1) from None
                    if len(vals) != c:
                        raise InputError(f"{key} matrix row {k + 1} has {len(vals)} values, expected {c}", path, n + 1)
                    rows.append(vals)
                out[key] = np.array(rows)
                i += 2 + r
                continue
        elif low.startswith("vector of covariance eigenvalues"):
            try:
                out["eigenvalues"] = np.array([float(t) for t in lines[i + 1].split()])
            except (ValueError, IndexError):
                raise InputError("eigenvalue line is missing or not numeric", path, i + 2) from None
            i += 2
            continue
        i += 1
    for key in ("alpha", "covar", "corr"):
        if key not in out:
            raise InputError(f"no {key} matrix found (Mfitvid layout)", path)
    return out
