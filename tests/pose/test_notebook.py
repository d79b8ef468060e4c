"""notebooks/pose_experiment3.ipynb runs top to bottom (stored without outputs)."""

from pathlib import Path

import pytest

NB = Path(__file__).resolve().parents[2] / "notebooks" / "pose_experiment3.ipynb"


@pytest.mark.slow
def test_notebook_runs_and_is_stored_clean():
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    nb = nbformat.read(NB, as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), "store the notebook without outputs"
    client = nbclient.NotebookClient(nb, timeout=120, kernel_name="python3", resources={"metadata": {"path": str(NB.parent)}})
    client.execute()
    text = "\n".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs)
    assert "square-on n=19" in text and "mean dX" in text
