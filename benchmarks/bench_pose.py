"""Pose fit figures: speed per image against OpenCV's solvePnP, accuracy on synthetic and study data.

Prints: time per camchar fit (all starts) and per single-start LM refit, beside
cv2.solvePnP(SQPNP) + solvePnPRefineLM on the same normalised points; recovery error without
noise; and the Experiment-3 differences from the tape-measured positions.
"""

from __future__ import annotations

import time

import cv2
import numpy as np

from camchar.pose import fit_pose, load_study_experiment3, synthetic_pixels
from camchar.pose.batch import fit_poses, pose_table


def main() -> None:
    s = load_study_experiment3()
    cam = s.model
    leds = np.array([s.geometry.xyz[k] for k in "ABCD"])
    truth = np.array([-5.6, 0.2, -0.4, 0.03, -0.05, 0.02])
    px = synthetic_pixels(cam, leds, truth)
    n = 30
    t = time.perf_counter()
    for _ in range(n):
        r = fit_pose(cam, leds, px)
    t_full = (time.perf_counter() - t) / n
    t = time.perf_counter()
    for _ in range(n):
        fit_pose(cam, leds, px, starts=[("s", r.params + 0.01)])
    t_one = (time.perf_counter() - t) / n
    rays = cam.unproject(px)
    norm = (rays[:, :2] / rays[:, 2:]).reshape(-1, 1, 2)
    t = time.perf_counter()
    for _ in range(n):
        ok, rv, tv = cv2.solvePnP(leds.reshape(-1, 1, 3), norm, np.eye(3), None, flags=cv2.SOLVEPNP_SQPNP)
        cv2.solvePnPRefineLM(leds.reshape(-1, 1, 3), norm, np.eye(3), None, rv, tv)
    t_cv = (time.perf_counter() - t) / n
    print(f"camchar fit_pose, all starts: {t_full * 1e3:.1f} ms/image; one start: {t_one * 1e3:.2f} ms; "
          f"OpenCV SQPnP+RefineLM: {t_cv * 1e3:.3f} ms (ratio one-start/OpenCV {t_one / t_cv:.0f}x)")
    print(f"noise-free recovery: max |error| position {np.abs(r.params[:3] - truth[:3]).max():.2e} m, "
          f"attitude {np.degrees(np.abs(r.params[3:] - truth[3:])).max():.2e} deg")
    obs = {k: o for k, o in s.observations.items() if k != "17jul-0000"}
    rows = pose_table(fit_poses(cam, obs, truth=s.truth), s.truth)
    for view in ("square-on", "sideways"):
        d = np.array([[r["dX"], r["dY"], r["dZ"]] for r in rows if s.views[r["image"]] == view])
        print(f"Experiment 3 {view} ({len(d)} images): mean dX dY dZ {np.round(d.mean(0), 3)} m, "
              f"max |d| {np.round(np.abs(d).max(0), 3)} m (study: X 0.3-0.55 m short)")


if __name__ == "__main__":
    main()
