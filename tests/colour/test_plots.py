"""Experiment-2 figures: matplotlib Figure objects drawn from the study's printed rows."""

import numpy as np
import pytest

from camchar.colour.plots import (
    figure_channels_vs_distance, figure_roc, figure_rg_scatter, plot_channels_vs_distance, plot_roc,
)
from camchar.colour.tables import load_study_table


def _line(ax, label):
    return next(ln for ln in ax.get_lines() if ln.get_label() == label)


def test_channels_vs_distance_draws_the_av_led_means():
    fig = figure_channels_vs_distance(load_study_table())
    titles = [ax.get_title() for ax in fig.axes]
    assert titles == ["yellowdot, dark", "yellowdot, room"]
    room = fig.axes[1]
    r = next(c for c in room.containers if c.get_label() == "R").lines[0]  # errorbar: data line first
    # Yellow dot 0000 (0.15 m) and 0001 (0.53 m), room light: Av.LED = mean of the top and bottom rows
    np.testing.assert_allclose(r.get_xdata()[:2], [0.15, 0.53])
    np.testing.assert_allclose(r.get_ydata()[:2], [(231.4 + 237.8) / 2, (222.8 + 232.7) / 2])
    assert figure_channels_vs_distance([]) is None


def test_rg_scatter_points_are_chromaticities():
    led = np.array([[0.6, 0.2, 0.2], [0.5, 0.25, 0.25]])
    ring = np.array([[0.3, 0.3, 0.3]])
    fig = figure_rg_scatter({"green dot": (led, ring), "eyecam": (led, ring)})
    assert [ax.get_title() for ax in fig.axes] == ["eyecam", "green dot"]
    pts = [c.get_offsets() for c in fig.axes[0].collections]
    np.testing.assert_allclose(pts[0], [[1 / 3, 1 / 3]])  # grey ring first
    np.testing.assert_allclose(pts[1], [[0.6, 0.2], [0.5, 0.25]])


def test_roc_and_files(tmp_path):
    sep = {"eyecam": {"features": [{"feature": "brightness", "direction": ">", "threshold": 0.8, "auc": 0.99,
                                    "roc": {"fpr": [0.0, 0.1, 1.0], "tpr": [0.0, 0.9, 1.0]}}]}}
    ax = figure_roc(sep).axes[0]
    ln = _line(ax, "brightness > 0.8 (AUC 0.990)")
    np.testing.assert_array_equal(ln.get_ydata(), [0.0, 0.9, 1.0])
    files = plot_roc(sep, tmp_path / "roc", formats=("png", "svg"))
    assert [f[-3:] for f in files] == ["png", "svg"]
    assert open(files[0], "rb").read(4) == b"\x89PNG"
    assert plot_channels_vs_distance([], tmp_path / "none") == []
    assert not list(tmp_path.glob("none*"))


@pytest.mark.parametrize("n", [1, 3])
def test_one_panel_per_camera(n):
    px = (np.ones((2, 3)) * 0.5, np.ones((2, 3)) * 0.2)
    fig = figure_rg_scatter({f"cam{i}": px for i in range(n)})
    assert len(fig.axes) == n and fig.get_size_inches()[0] == pytest.approx(4.0 * n)
