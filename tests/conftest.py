"""Shared fixtures: where the real photo sets are, and a helper to skip when absent."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
REAL_DATA = REPO.parent / "shared" / "data" / "real"


def real_set(name: str) -> Path:
    """Path of a real photo set under ../shared/data/real, or skip the test with the reason."""
    p = REAL_DATA / name
    if not p.is_dir():
        pytest.skip(f"real photo set {name!r} not present at {p} (a user's clone has no ../shared)")
    return p


@pytest.fixture
def real_data():
    return real_set
