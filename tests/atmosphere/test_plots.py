"""Visibility figures (matplotlib Figure objects, no pyplot) and the writer of visibility.json."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from camchar.atmosphere.outputs import save_figure, write_visibility
from camchar.atmosphere.plots import visibility_figures
from camchar.errors import OutputExistsError

RANGES = [1.0, 10.0, 100.0, 1000.0]


def _report():
    return {
        "schema": "camchar.visibility/1",
        "inputs": {"altitude_km": 2.0},
        "curves": {
            "snr_vs_range": {"range_m": RANGES, "threshold": 6.0,
                             "snr": {"red": [900.0, 90.0, 9.0, 0.0], "blue": [500.0, 50.0, 5.0, 0.5]}},
            "range_vs_background": {"luminance_cd_m2": [1e-3, 1.0, 1e3],
                                    "max_range_m": {"red": [900.0, 300.0, 0.0]}},
            "extinction_vs_altitude": {"altitude_km": [0.0, 5.0, 11.0], "total_km": {"red": [0.17, 0.0122, 0.00685]}},
            "transmittance_vs_range": {"range_m": RANGES, "transmittance": {"red": [1.0, 0.998, 0.98, 0.83]}},
        },
        "plots": {},
    }


def test_figures_draw_the_report_curves():
    figs = visibility_figures(_report())
    assert list(figs) == ["extinction_vs_altitude", "transmittance_vs_range", "snr_vs_range", "range_vs_background"]
    snr = figs["snr_vs_range"].axes[0]
    lines = {ln.get_label(): ln for ln in snr.get_lines()}
    assert set(lines) == {"red", "blue", "threshold 6"}
    np.testing.assert_array_equal(lines["red"].get_xdata(), RANGES)
    # zero SNR is floored at 1e-3 so that the log axis can show it
    np.testing.assert_array_equal(lines["red"].get_ydata(), [900.0, 90.0, 9.0, 1e-3])
    np.testing.assert_array_equal(lines["threshold 6"].get_ydata(), [6.0, 6.0])
    ext = figs["extinction_vs_altitude"].axes[0].get_lines()[0]
    np.testing.assert_array_equal(ext.get_xdata(), [0.17, 0.0122, 0.00685])  # extinction on x, altitude on y
    assert figs["transmittance_vs_range"].axes[0].get_title() == "Horizontal path at 2 km"
    assert figs["range_vs_background"].axes[0].get_xscale() == "log"


def test_write_visibility_files_and_no_overwrite(tmp_path):
    out = tmp_path / "vis"
    rep = write_visibility(out, _report())
    assert rep["plots"] == {s: f"{s}.png" for s in visibility_figures(_report())}
    on_disk = json.loads((out / "visibility.json").read_text())
    assert on_disk["plots"] == rep["plots"] and on_disk["curves"]["snr_vs_range"]["threshold"] == 6.0
    for name in rep["plots"].values():
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert (out / name.replace(".png", ".pdf")).read_bytes()[:5] == b"%PDF-"
    with pytest.raises(OutputExistsError):
        write_visibility(out, _report())
    assert write_visibility(out, _report(), force=True)["plots"] == rep["plots"]
    assert not list(out.glob(".*.tmp"))  # atomic writes leave no temporary files


def test_plotting_leaves_the_callers_backend_and_pyplot_alone(tmp_path):
    # a fresh interpreter: a notebook user's backend must survive, and pyplot is never imported
    code = f"""
import sys, matplotlib
matplotlib.use("svg")
sys.path.insert(0, {str(Path(__file__).parent)!r})
from test_plots import _report
from camchar.atmosphere.outputs import write_visibility
from camchar.colour.plots import plot_rg_scatter
import numpy as np
write_visibility({str(tmp_path / "v")!r}, _report())
px = np.array([[0.9, 0.1, 0.1], [0.8, 0.2, 0.1]]), np.array([[0.3, 0.3, 0.3], [0.2, 0.3, 0.4]])
files = plot_rg_scatter({{"eyecam": px}}, {str(tmp_path / "rg")!r}, formats=("png",))
print(matplotlib.get_backend(), "matplotlib.pyplot" in sys.modules, len(files))
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.split() == ["svg", "False", "1"], r.stderr


def test_save_figure_formats(tmp_path):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(2, 2))
    fig.subplots().plot([0, 1], [1, 0])
    paths = save_figure(fig, tmp_path / "f", formats=("svg", "png"))
    assert [p.name for p in paths] == ["f.svg", "f.png"]
    assert b"<svg" in paths[0].read_bytes()[:400]
