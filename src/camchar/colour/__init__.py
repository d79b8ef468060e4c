"""camchar.colour: the RGB/LED sensitivity analyser (the study's Experiment 2, and beyond).

SYNOPSIS
--------
>>> from camchar.colour import check_table, load_study_table
>>> chk = check_table(load_study_table())          # the study's Yellow-dot table, as printed
>>> [round(r.mean, 1) for r in chk.recomputed if r.led == "summary"][:3]
[228.8, 222.5, 219.4]

Modules
-------
images        reading 8/16-bit grey/RGB images
stats         per-region statistics with GIMP 2's mean, sigma (divide by N) and median rule
manifest      region manifests (CSV/YAML): image, camera, distance_m, lighting, label, x, y, w, h
tables        per-LED rows, Av.LED, camera summary; CSV/Markdown; ``--from-table`` checks
chromaticity  rg, CIE xy (sRGB assumed), dominant wavelength; Ohno (2005) LED model; LED specs
features      per-pixel LED features; LED and background-ring pixel sets
separability  ROC, AUC, d-prime, best threshold; the recommended detector
blobs         automatic LED finding and the per-camera detector (subpixel centroids)
saturation    clipping and its effect on hue
plots         channels vs distance, rg scatter, ROC (matplotlib Agg)
analyse       the whole pipeline; writes ``colour.json`` (schema ``camchar.colour/1``,
              documented in :mod:`camchar.colour.analyse`)

Package data (``colour/data``): ``yellowdot_experiment2.csv`` (the study's table as printed,
with provenance), ``leds.csv`` (Kingbright L-53SRC-DW), ``cameras.yaml`` (colour presets of the
synthetic scene generator :mod:`camchar.synth.led_scene`).

References
----------
- GIMP, ``app/core/gimphistogram.c`` (histogram statistics).
- IEC 61966-2-1:1999 (sRGB).
- Ohno, Y. (2005). Spectral design considerations for white LED color rendering.
  Optical Engineering, 44(11), 111302.
- CIE 015:2004 Colorimetry (dominant wavelength, purity).
- Hanley, J. A. and McNeil, B. J. (1982). Radiology, 143(1), 29-36 (ROC area).
"""

from camchar.colour.analyse import SCHEMA, analyse
from camchar.colour.blobs import Blob, Detector, detect_leds, find_leds, load_detector, save_detector
from camchar.colour.chromaticity import (
    dominant_wavelength, led_colour, led_spec, ohno_width_from_fwhm, rg_chromaticity, sd_led, spectrum_xy,
    srgb_to_xy,
)
from camchar.colour.images import read_image, write_image
from camchar.colour.manifest import Region, read_manifest, write_manifest
from camchar.colour.separability import recommend_feature, separability
from camchar.colour.stats import channel_statistics, gimp_median, region_statistics
from camchar.colour.tables import Row, aggregate_rows, check_table, load_study_table, read_table, table_markdown

__all__ = [
    "SCHEMA", "analyse", "Blob", "Detector", "detect_leds", "find_leds", "load_detector", "save_detector",
    "dominant_wavelength", "led_colour", "led_spec", "ohno_width_from_fwhm", "rg_chromaticity", "sd_led",
    "spectrum_xy", "srgb_to_xy", "read_image", "write_image", "Region", "read_manifest", "write_manifest",
    "recommend_feature", "separability", "channel_statistics", "gimp_median", "region_statistics", "Row",
    "aggregate_rows", "check_table", "load_study_table", "read_table", "table_markdown",
]
