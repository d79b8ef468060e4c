"""Experiment 2 end to end: regions -> statistics, tables, colour, separability, plots, colour.json.

SYNOPSIS
--------
::

    from camchar.synth.led_scene import write_experiment2
    from camchar.colour.analyse import analyse
    write_experiment2("demo/eyecam", camera="eyecam", seed=0)
    result = analyse("demo/eyecam", "out/eyecam")      # also writes out/eyecam/colour.json
    print(result["separability"]["eyecam"]["recommended"]["verdict"])

``colour.json`` (schema ``camchar.colour/1``) -- what the report reads::

    {
      "schema": "camchar.colour/1",
      "created": "2026-12-12T20:30:00Z",
      "source": "demo/eyecam/manifest.csv",       # manifest used (or written by auto-finding)
      "manifest_written": "out/manifest_auto.csv" | null,
      "assumptions": {"colour_space": "...sRGB...", "median": "GIMP 2 ...", "saturated_level_8bit": 250},
      "regions": [                                 # one per measured region
        {"image": "eyecam-0000.png", "camera": "eyecam", "distance_m": 0.15, "lighting": "room",
         "label": "top", "kind": "led" | "sample", "rect": [x, y, w, h],
         "channels": {"R": {"mean", "sigma", "median", "count", "min", "max",
                            "saturated_fraction", "median_numpy", "mad", "p05", "p25", "p75", "p95"},
                      "G": {...}, "B": {...}},
         "average_sum_rgb": {"mean", "sigma", "median"},
         "colour": {"n", "mean_rgb_scaled", "rg": [r, g], "xy": [x, y], "dominant_nm", "purity"},
         "saturation": {"top_level", "saturated_fraction": {R,G,B}, "clipped_fraction": {R,G,B},
                        "all_clipped_fraction", "any_clipped_fraction",
                        "core": {colour as above}, "rim": {colour as above}}}   # LEDs only
      ],
      "tables": {                                  # rows in the --from-table long format
        "led_rows": [{"camera", "image", "distance_m", "lighting", "led", "channel",
                      "mean", "sigma", "median"}, ...],   # channel R, G, B and avg
        "av_led":   [...],                         # led == "Av.LED", one per image and channel
        "summary":  [...],                         # led == "summary", one per camera and channel
        "samples":  [...],                         # non-emitting colour samples
        "files": ["out/table.csv", "out/table.md", "out/samples.csv"]
      },
      "led_model": {"led", "model", "peak_nm", "fwhm_nm", "ohno_width_nm", "xy",
                    "dominant_nm_model", "purity_model", "dominant_nm_datasheet"},
      "chromaticity": {"<camera>": {"n_regions", "rg_mean", "xy_mean", "dominant_nm", "purity",
                                    "vs_model": "..."}},   # dominant_nm / purity of xy_mean
      "separability": {"<camera>": {                # background = LED rings + 3000 random pixels
                                                  # per image away from LEDs (all of a camera's images)
                                    "features": [{"feature", "auc", "dprime", "threshold",
                                                  "direction", "tpr", "fpr", "n_led",
                                                  "n_background", "led_mean", "background_mean",
                                                  "roc": {"fpr": [...], "tpr": [...]}}],
                                    "recommended": {"feature", "direction", "threshold" (Youden), "auc",
                                                    "dprime", "tpr", "fpr", "verdict",
                                                    "operating_point": {"threshold", "tpr", "fpr",
                                                                        "max_fpr": 1e-4},
                                                    "detector_threshold"},   # what detect uses
                                    "detector_file": "out/detector-eyecam.json"}},
      "saturation": {"<camera>": {"all_clipped_fraction_mean", "core_purity_mean",
                                  "rim_purity_mean", "core_rg_mean", "rim_rg_mean", "verdict"}},
      "plots": ["out/channels_vs_distance.png", "out/channels_vs_distance.pdf", ...],
      "rejected": [{"image", "label" (optional), "reason"}]
    }

Feature thresholds are on RGB scaled to [0, 1] by the white level. Distances in metres.

References
----------
- Cranfield University MSc thesis (2008, College of Aeronautics), Experiment 2 (RGB response to a red LED):
  the GIMP procedure and the table layout reproduced here.
"""

from __future__ import annotations

import datetime as _dt
from collections import defaultdict
from pathlib import Path

import numpy as np

from camchar.colour.blobs import blob_rect, find_leds, Detector, save_detector
from camchar.colour.chromaticity import dominant_wavelength, led_colour
from camchar.colour.features import FEATURES, led_and_ring_pixels
from camchar.colour.images import read_image
from camchar.colour.manifest import Region, read_manifest, write_manifest
from camchar.colour.saturation import colour_of_pixels, saturation_diagnostics
from camchar.colour.separability import operating_point, recommend_feature, separability
from camchar.colour.stats import region_statistics
from camchar.colour.tables import Row, aggregate_rows, table_csv, table_markdown, with_led_avg
from camchar.errors import InputError

__all__ = ["SCHEMA", "IMAGE_SUFFIXES", "analyse", "auto_regions", "resolve_manifest"]

SCHEMA = "camchar.colour/1"
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".ppm", ".pgm")
ASSUMPTIONS = {
    "colour_space": ("camera values are treated as sRGB (IEC 61966-2-1: sRGB primaries, D65 white, "
                     "sRGB transfer function); they are decoded to linear RGB before conversion to CIE XYZ/xy. "
                     "rg chromaticity is computed on the recorded values."),
    "median": "GIMP 2: first level whose cumulative count exceeds half the pixels",
    "sigma": "population standard deviation (divides by N), as GIMP",
    "saturated_level_8bit": 250,
    "feature_scale": "RGB scaled to [0, 1] by the white level (255 or 65535)",
}


def auto_regions(images: list[Path], camera: str = "unknown", min_area_px: int = 3) -> tuple[list[Region], list[dict]]:
    """Regions from automatic LED finding (for review): two LEDs are labelled top/bottom."""
    regions, rejected = [], []
    for p in images:
        try:
            img = read_image(p)
        except InputError as e:
            rejected.append({"image": p.name, "reason": e.message})
            continue
        blobs = find_leds(img, min_area_px=min_area_px)
        if not blobs:
            rejected.append({"image": p.name, "reason": "no LED found"})
        labels = ["top", "bottom"] if len(blobs) == 2 else [f"led{i + 1}" for i in range(len(blobs))]
        for lab, b in zip(labels, blobs):
            x, y, w, h = blob_rect(b, img.shape)
            regions.append(Region(p.name, camera, None, "", lab, x, y, w, h, "led"))
    return regions, rejected


def resolve_manifest(source: str | Path, out_dir: Path | None, auto: bool = False, force: bool = False):
    """The regions to measure, the folder their image paths are relative to, and notes."""
    source = Path(source)
    if source.is_file():
        return read_manifest(source), source.parent, str(source), None, []
    if not source.is_dir():
        raise InputError("neither a manifest file nor a folder of images", source)
    if not auto:
        for name in ("manifest.csv", "manifest.yaml", "manifest.yml"):
            if (source / name).is_file():
                return read_manifest(source / name), source, str(source / name), None, []
    images = sorted(p for p in source.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
    if not images:
        raise InputError("folder holds no manifest and no images", source)
    regions, rejected = auto_regions(images, camera=source.name)
    written = None
    if out_dir is not None and regions:
        written = out_dir / "manifest_auto.csv"
        write_manifest(written, regions, force=force, comments=[
            f"written by camchar colour from automatic LED finding in {source}",
            "review: fill in camera, distance_m and lighting, correct labels and rectangles"])
        written = str(written)
    if not regions:
        raise InputError("automatic LED finding found no LED in any image", source)
    return regions, source, str(source), written, rejected


def _global_background(img, rects, n: int = 3000, seed: int = 0) -> np.ndarray:
    """Scaled RGB of up to ``n`` random pixels away from every LED region (3 sizes clear)."""
    from camchar.colour.features import rect_mask, scaled_rgb

    keep = np.ones(img.shape[:2], bool)
    for x, y, w, h in rects:
        g = 3 * max(w, h) + 3
        keep &= ~rect_mask(img.shape, (x - g, y - g, w + 2 * g, h + 2 * g))
    idx = np.flatnonzero(keep)
    if idx.size > n:
        idx = np.random.default_rng(seed).choice(idx, n, replace=False)
    return scaled_rgb(img).reshape(-1, 3)[idx]


def _row(reg: Region, ch: str, s) -> Row:
    return Row(reg.camera, Path(reg.image).stem, reg.distance_m, reg.lighting, reg.label, ch,
               float(s.mean), float(s.sigma), float(s.median))


def _camera_chromaticity(recs: list[dict], model: dict) -> dict:
    cols = [r["colour"] for r in recs if r.get("colour", {}).get("n")]
    if not cols or "xy" not in cols[0]:
        return {"n_regions": len(cols)}
    rg = np.mean([c["rg"] for c in cols], axis=0)
    xy = np.mean([c["xy"] for c in cols if "xy" in c], axis=0)
    dom, pur = dominant_wavelength(xy)  # of the mean colour: wavelengths of mixed hues do not average
    return {
        "n_regions": len(cols), "rg_mean": rg.tolist(), "xy_mean": xy.tolist(), "dominant_nm": dom,
        "purity": pur,
        "vs_model": (f"recorded xy ({xy[0]:.3f}, {xy[1]:.3f}), dominant {dom:.0f} nm"
                     f"{' (negative: a purple; minus the complementary wavelength)' if dom < 0 else ''}, "
                     f"purity {pur:.2f}; the LED model gives xy ({model['xy'][0]:.3f}, "
                     f"{model['xy'][1]:.3f}), dominant {model['dominant_nm_model']:.0f} nm, purity "
                     f"{model['purity_model']:.2f} (datasheet {model['dominant_nm_datasheet']:.0f} nm). "
                     "Under the sRGB assumption no recorded colour can be purer than the sRGB gamut allows "
                     "(red primary xy 0.64, 0.33, purity about 0.9); a dominant wavelength means little at "
                     "low purity."),
    }


def _camera_saturation(recs: list[dict], camera: str) -> dict:
    sats = [r["saturation"] for r in recs if "saturation" in r]
    if not sats:
        return {}
    allc = float(np.mean([s["all_clipped_fraction"] for s in sats]))
    core = [s["core"] for s in sats if s.get("core", {}).get("n") and "purity" in s["core"]]
    rim = [s["rim"] for s in sats if s.get("rim", {}).get("n") and "purity" in s["rim"]]
    out = {"all_clipped_fraction_mean": allc,
           "core_purity_mean": float(np.mean([c["purity"] for c in core])) if core else None,
           "rim_purity_mean": float(np.mean([c["purity"] for c in rim])) if rim else None,
           "core_rg_mean": np.mean([c["rg"] for c in core], axis=0).tolist() if core else None,
           "rim_rg_mean": np.mean([c["rg"] for c in rim], axis=0).tolist() if rim else None}
    if out["core_rg_mean"] is not None:
        r_core = out["core_rg_mean"][0]
        looks = "white (r near 1/3)" if r_core < 0.37 else "red"
        rim_txt = (f"; its unclipped rim has r = {out['rim_rg_mean'][0]:.3f}, purity {out['rim_purity_mean']:.2f}"
                   if out["rim_rg_mean"] is not None else "")
        out["verdict"] = (f"on {camera}, {100 * allc:.0f} % of LED pixels are clipped in all channels; the LED core "
                          f"records as {looks}: r = {r_core:.3f}, purity {out['core_purity_mean']:.2f}{rim_txt}")
    return out


def _measure(regions, base: Path, rejected: list, progress=None):
    """Statistics of every region, image by image: ``(records, led_rows, sample_rows, pix)``;
    ``pix[camera]`` holds the LED, ring and global-background pixels for separability."""
    by_image: dict[str, list[Region]] = defaultdict(list)
    for r in regions:
        by_image[r.image].append(r)
    records, led_rows, sample_rows = [], [], []
    pix = defaultdict(lambda: {"led": [], "ring": [], "global": []})
    items = list(by_image.items())
    it = progress(items, total=len(items), description="measuring") if progress else items
    for image_name, regs in it:
        path = base / image_name
        try:
            img = read_image(path)
        except InputError as e:
            rejected.append({"image": image_name, "reason": e.message})
            continue
        rgb = img.shape[2] == 3
        if rgb:
            pix[regs[0].camera]["global"].append(_global_background(img, [r.rect for r in regs if r.kind == "led"],
                                                                    seed=len(pix[regs[0].camera]["global"])))
        for reg in regs:
            try:
                st = region_statistics(img, reg.rect, where=image_name)
            except InputError as e:
                rejected.append({"image": image_name, "label": reg.label, "reason": e.message})
                continue
            rec = {**reg.to_dict(), "rect": list(reg.rect), "channels": st.to_dict(),
                   "average_sum_rgb": st.average_sum_rgb}
            for k in ("x", "y", "w", "h"):
                rec.pop(k)
            rows = [_row(reg, c, s) for c, s in st.items()]
            if rgb:
                ledpx, ringpx = led_and_ring_pixels(img, reg.rect, [o.rect for o in regs if o is not reg])
                rec["colour"] = colour_of_pixels(ledpx)
                if reg.kind == "led":
                    rec["saturation"] = saturation_diagnostics(img, reg.rect)
                    if ringpx.size:
                        pix[reg.camera]["led"].append(ledpx)
                        pix[reg.camera]["ring"].append(ringpx)
            (led_rows if reg.kind == "led" else sample_rows).extend(rows)
            records.append(rec)
    return records, led_rows, sample_rows, pix


def _camera_detector(c: str, records: list, pix: dict, out: Path | None) -> dict:
    """Separability of the LED pixels from the background for camera ``c``, the recommended
    feature and the detector written for it (``out/detector-<c>.json``)."""
    ledpx = np.concatenate(pix[c]["led"])
    ringpx = np.concatenate(pix[c]["ring"] + pix[c]["global"])
    res = [separability(fn(ledpx), fn(ringpx), name) for name, fn in FEATURES.items()]
    rec = recommend_feature(res, c)
    fn = FEATURES[rec["feature"]]
    op = operating_point(fn(ledpx), fn(ringpx), rec["direction"], max_fpr=1e-4)
    rec["operating_point"] = op
    # The detector sees whole images: use the stricter of Youden's and the low-FPR threshold
    # unless that would keep fewer than half the LED pixels.
    stricter = max(rec["threshold"], op["threshold"]) if rec["direction"] == ">" else \
        min(rec["threshold"], op["threshold"])
    det_thr = stricter if op["tpr"] >= 0.5 else rec["threshold"]
    rec["detector_threshold"] = det_thr
    if det_thr != rec["threshold"]:
        rec["verdict"] += (f"; on whole images use {rec['feature']} {rec['direction']} {det_thr:.3g} "
                           f"(TPR {op['tpr']:.3f} at FPR {op['fpr']:.1e} <= {op['max_fpr']:.0e})")
    areas = [r["rect"][2] * r["rect"][3] for r in records if r["camera"] == c and r["kind"] == "led"]
    det = Detector(rec["feature"], det_thr, rec["direction"], camera=c,
                   min_area_px=max(3, int(0.3 * min(areas))), max_area_px=int(20 * max(areas)) + 50,
                   evidence={k: rec[k] for k in ("auc", "dprime", "tpr", "fpr")} | {
                       "youden_threshold": rec["threshold"], "operating_point": op,
                       "n_led": res[0].n_led, "n_background": res[0].n_background,
                       "n_ring": int(sum(len(v) for v in pix[c]["ring"])), "verdict": rec["verdict"]})
    one = {"features": [s.to_dict() for s in res], "recommended": rec, "detector": det.to_dict()}
    if out is not None:
        f = out / f"detector-{c}.json"
        save_detector(f, det, force=True)
        one["detector_file"] = str(f)
    return one


def _write_outputs(out: Path, src, led_rows, led_rows_avg, aggs, sample_rows, pix, sepa, plots, plot_formats):
    """The tables (CSV, Markdown) and the plots in ``out``: ``(table files, plot files)``."""
    from camchar.io.atomic import atomic_write_text

    hdr = [f"camchar colour analysis of {src}", "led == Av.LED: mean of the image's LED rows; "
           "led == summary: mean of the camera's Av.LED rows; channel avg: average sum RGB"]
    atomic_write_text(out / "table.csv", table_csv(led_rows_avg + aggs, hdr))
    atomic_write_text(out / "table.md", "# Experiment 2 table (mean, sigma, median)\n\n"
                      + table_markdown(led_rows_avg + aggs, decimals=1, wide=True))
    files = [str(out / "table.csv"), str(out / "table.md")]
    if sample_rows:
        atomic_write_text(out / "samples.csv", table_csv(with_led_avg(sample_rows), ["colour samples"]))
        files.append(str(out / "samples.csv"))
    plot_files = []
    if plots:
        from camchar.colour import plots as P

        plot_files += P.plot_channels_vs_distance(led_rows, out / "channels_vs_distance", plot_formats)
        if pix:
            plot_files += P.plot_rg_scatter({c: (np.concatenate(v["led"]), np.concatenate(v["ring"] + v["global"]))
                                             for c, v in pix.items() if v["led"]}, out / "rg_scatter", plot_formats)
        if sepa:
            plot_files += P.plot_roc(sepa, out / "roc", plot_formats)
    return files, plot_files


def analyse(source: str | Path, out_dir: str | Path | None = None, force: bool = False, auto: bool = False,
            plots: bool = True, plot_formats=("png", "pdf"), led: str = "kingbright-l53src-dw",
            progress=None) -> dict:
    """Measure every region, build the study's tables, and go beyond them (see module docstring).

    Parameters
    ----------
    source : str or Path
        A manifest (CSV/YAML) or a folder with ``manifest.csv`` or only images (then LEDs are
        found automatically and ``manifest_auto.csv`` is written for review).
    out_dir : str or Path, optional
        Where ``colour.json``, tables, detectors and plots go (nothing written when None).
    force : bool
        Overwrite an existing ``colour.json``.
    auto : bool
        Find LEDs automatically even when the folder has a manifest.
    plots : bool
        Draw the plots (needs ``out_dir``).
    progress : callable, optional
        ``progress(iterable, total=, description=)`` wrapper for the image loop.

    Returns
    -------
    dict
        The ``camchar.colour/1`` document.
    """
    from camchar.io.atomic import atomic_write_json, check_writable

    out = None if out_dir is None else Path(out_dir)
    if out is not None:
        check_writable(out / "colour.json", force)
        out.mkdir(parents=True, exist_ok=True)
    regions, base, src, written, rejected = resolve_manifest(source, out, auto, force)
    records, led_rows, sample_rows, pix = _measure(regions, base, rejected, progress)
    if not records:
        raise InputError("no region could be measured", src)

    led_rows_avg = with_led_avg(led_rows)
    aggs = aggregate_rows(led_rows)
    tables = {
        "led_rows": [r.to_dict() for r in led_rows_avg],
        "av_led": [r.to_dict() for r in aggs if r.led == "Av.LED"],
        "summary": [r.to_dict() for r in aggs if r.led == "summary"],
        "samples": [r.to_dict() for r in with_led_avg(sample_rows)],
        "files": [],
    }
    model = led_colour(led)
    cams = sorted({r["camera"] for r in records})
    chroma = {c: _camera_chromaticity([r for r in records if r["camera"] == c and r["kind"] == "led"], model)
              for c in cams}
    sepa, satn = {}, {}
    for c in cams:
        satn[c] = _camera_saturation([r for r in records if r["camera"] == c], c)
        if not pix[c]["led"]:
            continue
        sepa[c] = _camera_detector(c, records, pix, out)

    files, plot_files = ([], []) if out is None else _write_outputs(out, src, led_rows, led_rows_avg, aggs,
                                                                     sample_rows, pix, sepa, plots, plot_formats)
    tables["files"] = files
    doc = {
        "schema": SCHEMA,
        "created": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "source": src, "manifest_written": written, "assumptions": ASSUMPTIONS,
        "regions": records, "tables": tables, "led_model": model, "chromaticity": chroma,
        "separability": sepa, "saturation": satn, "plots": plot_files, "rejected": rejected,
    }
    if out is not None:
        atomic_write_json(out / "colour.json", doc, force=True)
    return doc
