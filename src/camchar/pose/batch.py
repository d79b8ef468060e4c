"""Pose fits over many images: one table, with measured positions and differences when known.

Examples
--------
>>> from camchar.pose import load_study_experiment3
>>> s = load_study_experiment3()
>>> obs = {k: s.observations[k] for k in ("17jul-0009", "17jul-0013")}
>>> rows = pose_table(fit_poses(s.model, obs, truth=s.truth), s.truth)
>>> [(r["image"], round(r["X"], 2), round(r["dX"], 2)) for r in rows]
[('17jul-0009', -5.28, 0.58), ('17jul-0013', -5.49, 0.37)]
"""

from __future__ import annotations

import csv
import io
from typing import Iterable

import numpy as np

from camchar.calib.model import CameraModel
from camchar.pose.fit import PARAM_NAMES, PoseResult, fit_pose
from camchar.pose.observations import Observation, check_in_image

__all__ = ["fit_poses", "pose_table", "table_csv", "TABLE_COLUMNS"]

TABLE_COLUMNS = (
    ["image"] + [c for n in PARAM_NAMES for c in (n, f"sd_{n}")]
    + ["chi2", "rms_px", "iterations", "start", "ambiguous", "X_true", "Y_true", "Z_true", "dX", "dY", "dZ", "warnings"]
)


def fit_poses(model: CameraModel, observations: dict[str, Observation] | Iterable[Observation], truth=None,
              sigma_rad: float = 0.004, progress=None) -> dict[str, PoseResult]:
    """Fit every observation; ``truth`` (image -> (3,)) positions also serve as starts."""
    obs = observations if isinstance(observations, dict) else {o.image: o for o in observations}
    items = list(obs.items())
    it = progress(items, total=len(items), description="pose") if progress else items
    out = {}
    for name, o in it:
        check_in_image(model, o)
        start = None if truth is None else truth.get(name)
        out[name] = fit_pose(model, o.xyz, o.pixels, sigma_rad=sigma_rad, start_xyz=start, labels=o.labels,
                             source=o.path or name)
    return out


def pose_table(results: dict[str, PoseResult], truth=None) -> list[dict]:
    """Rows of :data:`TABLE_COLUMNS` (angles in degrees; truth and differences when known)."""
    rows = []
    for name, r in results.items():
        row = {"image": name}
        for k, n in enumerate(PARAM_NAMES):
            f = np.degrees if k >= 3 else (lambda v: v)
            row[n] = float(f(r.params[k]))
            row[f"sd_{n}"] = float(f(r.std[k]))
        row.update(chi2=r.chi2, rms_px=r.rms_px, iterations=r.iterations, start=r.start, ambiguous=r.ambiguous)
        t = None if truth is None else truth.get(name)
        for k, ax in enumerate("XYZ"):
            row[f"{ax}_true"] = float(t[k]) if t is not None else float("nan")
            row[f"d{ax}"] = float(r.params[k] - t[k]) if t is not None else float("nan")
        row["warnings"] = "; ".join(r.warnings)
        rows.append(row)
    return rows


def table_csv(rows: list[dict]) -> str:
    """CSV text of :func:`pose_table` rows."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=TABLE_COLUMNS, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    return buf.getvalue()
