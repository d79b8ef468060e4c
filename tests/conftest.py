"""Shared fixtures: where the real photo sets are, and a helper to skip when absent. Under CI the
property tests draw the same examples every run (a run that fails must fail again, with the
same example, for whoever looks at it)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings

settings.register_profile("ci", derandomize=True)
if os.environ.get("CI"):
    settings.load_profile("ci")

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
