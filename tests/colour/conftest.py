"""Synthetic Experiment-2 sets shared by the colour tests (rendered once per session)."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def exp2_sets(tmp_path_factory):
    """{camera: folder} of synthetic Experiment-2 sets for both camera presets, seed 7."""
    from camchar.synth.led_scene import write_experiment2

    root = tmp_path_factory.mktemp("exp2")
    out = {}
    for cam in ("eyecam", "consumer"):
        write_experiment2(root / cam, camera=cam, seed=7)
        out[cam] = root / cam
    return out


@pytest.fixture(scope="session")
def exp2_analysed(exp2_sets, tmp_path_factory):
    """{camera: colour.json document} from analysing each set (plots only for the eyecam)."""
    from camchar.colour.analyse import analyse

    root = tmp_path_factory.mktemp("exp2out")
    return {cam: analyse(d, root / cam, plots=(cam == "eyecam"), plot_formats=("png", "svg"))
            for cam, d in exp2_sets.items()}
