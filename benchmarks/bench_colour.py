"""Benchmark: LED centroid accuracy and speed of camchar.colour.find_leds against OpenCV.

OpenCV reference: threshold the same brightness map at the same level, then
``cv2.connectedComponentsWithStats`` centroids (binary) and ``cv2.moments`` on the
intensity-weighted component (grey moments). Synthetic Experiment-2 images with known LED
positions (camchar.synth.led_scene), both camera presets. Prints errors in pixels and times.
"""

from __future__ import annotations

import time

import cv2
import numpy as np

from camchar.colour.blobs import find_leds
from camchar.colour.features import scaled_rgb
from camchar.synth.led_scene import experiment2_scenes, render_led_scene


def opencv_centroids(img):
    bright = scaled_rgb(img).mean(axis=2)
    med, mx = np.median(bright), bright.max()
    mask = (bright > med + 0.5 * (mx - med)).astype(np.uint8)
    n, lab, stats, cents = cv2.connectedComponentsWithStats(mask, connectivity=8)
    keep = [i for i in range(1, n) if stats[i, cv2.CC_STAT_AREA] >= 3]
    grey = []
    for i in keep:
        w = np.where(lab == i, np.clip(bright - med, 0, None), 0).astype(np.float32)
        m = cv2.moments(w)
        grey.append((m["m10"] / m["m00"], m["m01"] / m["m00"]))
    return [tuple(cents[i]) for i in keep], grey


def err(points, truth):
    return [min(np.hypot(p[0] - t["col"], p[1] - t["row"]) for p in points) for t in truth["leds"]]


def main():
    rows = []
    for cam in ("eyecam", "consumer"):
        e_cc, e_bin, e_grey, t_cc, t_cv = [], [], [], 0.0, 0.0
        for seed in (21, 22):
            for _, scene in experiment2_scenes(seed)[:6]:
                img, truth = render_led_scene(scene, cam, seed=seed)
                t0 = time.perf_counter()
                blobs = find_leds(img)
                t_cc += time.perf_counter() - t0
                t0 = time.perf_counter()
                binc, greyc = opencv_centroids(img)
                t_cv += time.perf_counter() - t0
                e_cc += err([(b.col, b.row) for b in blobs], truth)
                e_bin += err(binc, truth)
                e_grey += err(greyc, truth)
        rows.append((cam, e_cc, e_bin, e_grey, t_cc, t_cv))
    print(f"{'camera':9s} {'method':22s} {'mean px':>8s} {'max px':>8s}")
    for cam, e_cc, e_bin, e_grey, t_cc, t_cv in rows:
        for name, e in (("camchar find_leds", e_cc), ("OpenCV binary CC", e_bin), ("OpenCV grey moments", e_grey)):
            print(f"{cam:9s} {name:22s} {np.mean(e):8.3f} {np.max(e):8.3f}")
        print(f"{cam:9s} time camchar / OpenCV: {t_cc:.3f} s / {t_cv:.3f} s = {t_cc / t_cv:.1f}x")


if __name__ == "__main__":
    main()
