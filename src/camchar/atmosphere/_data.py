"""Loading the package's data files (CSV/YAML with a ``#`` provenance header)."""

from __future__ import annotations

import csv
import io
from functools import lru_cache
from importlib import resources

import numpy as np


__all__ = ["read_text", "read_table", "provenance"]


def read_text(name: str) -> str:
    """Text of ``camchar/atmosphere/data/<name>``."""
    return resources.files("camchar.atmosphere").joinpath("data", name).read_text("utf-8")


def provenance(name: str) -> dict[str, str]:
    """The ``# key: value`` header lines of a data file."""
    out = {}
    for line in read_text(name).splitlines():
        if not line.startswith("#"):
            break
        key, _, value = line[1:].partition(":")
        out[key.strip()] = value.strip()
    return out


@lru_cache(maxsize=None)
def read_table(name: str) -> tuple[tuple[str, ...], tuple[tuple[str, ...], ...]]:
    """Column names and rows (strings) of a CSV data file, header comments skipped."""
    lines = [ln for ln in read_text(name).splitlines() if ln and not ln.startswith("#")]
    rows = list(csv.reader(io.StringIO("\n".join(lines))))
    return tuple(rows[0]), tuple(tuple(r) for r in rows[1:])


def numeric_table(name: str) -> tuple[tuple[str, ...], np.ndarray]:
    """Column names and a float array (empty cells -> NaN)."""
    cols, rows = read_table(name)
    arr = np.array([[float(v) if v.strip() else np.nan for v in r] for r in rows], dtype=float)
    return cols, arr
