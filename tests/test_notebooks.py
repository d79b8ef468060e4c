"""Every notebook in notebooks/ is stored without outputs and runs top to bottom.

Each notebook also prints a few results that show it did its job; those strings are checked.
A new notebook must be added to ``EXPECTED`` (the first test fails until it is).
"""

from __future__ import annotations

from pathlib import Path

import pytest

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"

#: notebook -> strings its outputs must contain
EXPECTED = {
    "calibrate_eyecam.ipynb": ["poly3", "RMS"],
    "experiment2.ipynb": ["find the LED by brightness", "recomputed (228.81, 2.45, 229.83)"],
    "led_choice.ipynb": ["detected=True", "detected=False", "Use "],
    "pose_experiment3.ipynb": ["square-on n=19", "mean dX"],
}


def _read(name):
    nbformat = pytest.importorskip("nbformat")
    return nbformat.read(NOTEBOOKS / name, as_version=4)


def test_every_notebook_is_checked():
    assert sorted(p.name for p in NOTEBOOKS.glob("*.ipynb")) == sorted(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_notebook_is_stored_without_outputs(name):
    nb = _read(name)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code, f"{name} has no code"
    assert all(not c.get("outputs") and c.get("execution_count") is None for c in code), f"store {name} without outputs"


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_notebook_runs(name, tmp_path):
    nbclient = pytest.importorskip("nbclient")
    nb = _read(name)
    # run in a scratch folder: whatever a notebook writes stays out of the checkout
    nbclient.NotebookClient(nb, timeout=180, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}}).execute()
    text = "\n".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []))
    for s in EXPECTED[name]:
        assert s in text, f"{name}: expected {s!r} in its output"
