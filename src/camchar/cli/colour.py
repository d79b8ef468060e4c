"""``camchar colour``: the RGB/LED sensitivity analyser (the study's Experiment 2).

    camchar colour --from-table TABLE.csv [--json]      recompute aggregates, flag slips
    camchar colour --from-table study                   the study's Yellow-dot table (package data)
    camchar colour analyse DIR_OR_MANIFEST --out OUTDIR writes OUTDIR/colour.json, tables, plots
    camchar colour find IMAGES... --manifest-out M.csv  automatic LED finding, manifest for review
    camchar colour detect IMAGES... --detector DET.json apply a per-camera LED detector
    camchar colour synth --camera eyecam --out DIR      synthetic Experiment-2 images
"""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from camchar.cli.common import EXIT_PARTIAL, handle_errors, info, print_json, progress

colour_app = typer.Typer(
    help="RGB/LED sensitivity analysis (Experiment 2): statistics tables, chromaticity, LED detector.",
    invoke_without_command=True, no_args_is_help=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)


@colour_app.callback(invoke_without_command=True)
@handle_errors
def colour_main(
    ctx: typer.Context,
    from_table: Optional[str] = typer.Option(
        None, "--from-table", metavar="FILE.csv",
        help="Per-LED rows typed from a paper (camera,image,distance_m,lighting,led,channel,mean,sigma,median): "
             "recompute Av.LED and summary rows and flag printed aggregates that disagree. "
             "'study' = the study's Yellow-dot table shipped with camchar."),
    json_out: bool = typer.Option(False, "--json", help="Print the recomputed rows and flags as JSON."),
) -> None:
    """Without a subcommand: check a typed table (--from-table)."""
    if ctx.invoked_subcommand is not None:
        return
    if from_table is None:
        typer.echo(ctx.get_help())
        raise typer.Exit(0)
    from camchar.colour.tables import check_table, load_study_table, read_table, table_markdown

    rows = load_study_table() if from_table == "study" else read_table(Path(from_table))
    chk = check_table(rows)
    if json_out:
        print_json({"schema": "camchar.colour-table-check/1", "source": from_table, **chk.to_dict()})
        return
    info(table_markdown(chk.recomputed, decimals=2, wide=True).rstrip())
    index = {(r.camera, r.image if r.led != "summary" else "all", r.led, r.channel): r for r in chk.recomputed}
    bad = {(f.camera, f.image, f.led, f.channel) for f in chk.flags if f.kind == "aggregate-mismatch"}
    info(f"{len(chk.rows)} LED rows, {len(chk.recomputed)} aggregates recomputed, "
         f"{len(chk.printed)} printed aggregates checked, {len(chk.flags)} flag(s)")
    for p in chk.printed:
        q = index.get((p.camera, p.image if p.led != "summary" else "all", p.led, p.channel))
        if q is None:
            continue
        verdict = "DIFFERS" if (p.camera, p.image, p.led, p.channel) in bad else "agrees within rounding"
        info(f"  printed {p.led} {p.image} {p.channel} {p.mean:g} / {p.sigma:g} / {p.median:g}   recomputed "
             f"{q.mean:.2f} / {q.sigma:.2f} / {q.median:.2f}   {verdict}")
    for f in chk.flags:
        where = f"line {f.line}: " if f.line else ""
        info(f"  {f.kind}: {where}{f.camera} {f.image} {f.led} {f.channel}: {f.message}", )


def _check_out_folder(out: Path) -> None:
    """``--out`` must be a folder this process can write into (made when missing)."""
    from camchar.errors import InputError
    from camchar.io.atomic import check_folder_writable

    if out.exists() and not out.is_dir():
        raise InputError("--out must be a folder; this is a file", out)
    check_folder_writable(out)


@colour_app.command("analyse")
@handle_errors
def analyse_cmd(
    source: Path = typer.Argument(..., help="A manifest (CSV/YAML) or a folder of images (with manifest.csv, "
                                            "or LEDs are found automatically)."),
    out: Path = typer.Option(..., "--out", "-o", help="Output folder for colour.json, tables, detectors, plots."),
    force: bool = typer.Option(False, "--force", help="Overwrite existing results."),
    auto: bool = typer.Option(False, "--auto", help="Find LEDs automatically even if a manifest exists."),
    no_plots: bool = typer.Option(False, "--no-plots", help="Skip the plots."),
    formats: str = typer.Option("png,pdf", "--formats", help="Plot formats, comma separated (png, pdf, svg)."),
    json_out: bool = typer.Option(False, "--json", help="Print colour.json to stdout too."),
) -> None:
    """Measure every region and write OUTDIR/colour.json (schema camchar.colour/1), tables and plots."""
    from camchar.colour.analyse import analyse
    from camchar.colour.manifest import read_manifest

    _check_out_folder(out)
    manifest = source if source.is_file() else source / "manifest.csv"
    if manifest.is_file() and not (auto and source.is_dir()):
        read_manifest(manifest)  # a bad manifest is reported before the output folder is made
    fmts = tuple(f.strip() for f in formats.split(",") if f.strip())
    bad = [f for f in fmts if f not in ("png", "pdf", "svg")]
    if bad:
        from camchar.errors import InputError

        raise InputError(f"--formats: unknown plot format(s) {', '.join(bad)}; choose from png, pdf, svg")
    doc = analyse(source, out, force=force, auto=auto, plots=not no_plots, plot_formats=fmts, progress=progress)
    if json_out:
        print_json(doc)
    else:
        info(f"{len(doc['regions'])} regions measured -> {out / 'colour.json'}")
        if doc["manifest_written"]:
            info(f"automatic regions written for review: {doc['manifest_written']}")
        for r in doc["tables"]["summary"]:
            if r["channel"] != "avg":
                info(f"  {r['camera']} summary {r['channel']}: mean {r['mean']:.1f}, sigma {r['sigma']:.1f}, "
                     f"median {r['median']:.1f}")
        for cam, s in doc["separability"].items():
            info(f"  {s['recommended']['verdict']}")
        for cam, s in doc["saturation"].items():
            if s.get("verdict"):
                info(f"  {s['verdict']}")
        for r in doc["rejected"]:
            info(f"  rejected {r['image']}{' ' + r['label'] if r.get('label') else ''}: {r['reason']}")
    if doc["rejected"]:
        raise typer.Exit(EXIT_PARTIAL)


@colour_app.command("find")
@handle_errors
def find_cmd(
    images: List[Path] = typer.Argument(..., help="Image files."),
    manifest_out: Path = typer.Option(..., "--manifest-out", help="Manifest CSV to write for review."),
    camera: str = typer.Option("unknown", "--camera", help="Camera name for the manifest."),
    min_area: int = typer.Option(3, "--min-area", help="Smallest LED in pixels."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing manifest."),
) -> None:
    """Find bright compact blobs (LEDs) and write a region manifest for review."""
    from camchar.colour.analyse import auto_regions
    from camchar.colour.manifest import write_manifest
    from camchar.io.atomic import check_writable

    from camchar.io.numbers import check_int

    check_int(min_area, "--min-area", low=1)
    check_writable(manifest_out, force)
    regions, rejected = auto_regions(list(images), camera=camera, min_area_px=min_area)
    # Paths relative to the manifest's folder, as the manifest format requires.
    base = manifest_out.resolve().parent
    from camchar.colour.manifest import Region

    src = {p.name: p for p in images}
    fixed = []
    for r in regions:
        p = src[r.image].resolve()
        try:
            rel = str(p.relative_to(base))
        except ValueError:
            rel = str(p)
        fixed.append(Region(rel, r.camera, r.distance_m, r.lighting, r.label, r.x, r.y, r.w, r.h, r.kind))
    if fixed:
        write_manifest(manifest_out, fixed, force=force, comments=[
            "written by camchar colour find; fill in distance_m and lighting, check labels and rectangles"])
    info(f"{len(fixed)} LED region(s) in {len(images)} image(s) -> {manifest_out}")
    for r in rejected:
        info(f"  {r['image']}: {r['reason']}")
    if rejected:
        raise typer.Exit(EXIT_PARTIAL)


@colour_app.command("detect")
@handle_errors
def detect_cmd(
    images: List[Path] = typer.Argument(..., help="Image files."),
    detector: Path = typer.Option(..., "--detector", help="Detector JSON written by `camchar colour analyse`."),
    json_out: bool = typer.Option(False, "--json", help="Print the LEDs found as JSON."),
) -> None:
    """Apply a per-camera LED detector: threshold, connected components, subpixel centroids, size filter."""
    from camchar.colour.blobs import detect_leds, load_detector
    from camchar.colour.images import read_image
    from camchar.errors import InputError

    det = load_detector(detector)
    results, bad = [], []
    for p in progress(images, total=len(images), description="detecting"):
        try:
            img = read_image(p)
        except InputError as e:
            bad.append({"image": str(p), "reason": e.message})
            continue
        blobs = detect_leds(img, det)
        results.append({"image": str(p), "leds": [b.to_dict() for b in blobs]})
    if json_out:
        print_json({"schema": "camchar.colour-detections/1", "detector": det.to_dict(), "images": results,
                    "rejected": bad})
    else:
        info(f"detector: {det.feature} {det.direction} {det.threshold:.3g}, "
             f"area {det.min_area_px}-{det.max_area_px} px")
        for r in results:
            pts = ", ".join(f"({b['col']:.2f}, {b['row']:.2f})" for b in r["leds"][:8])
            more = f" ... (+{len(r['leds']) - 8})" if len(r["leds"]) > 8 else ""
            info(f"  {r['image']}: {len(r['leds'])} LED(s) {pts}{more}")
        for r in bad:
            info(f"  rejected {r['image']}: {r['reason']}")
    if bad:
        raise typer.Exit(EXIT_PARTIAL)


@colour_app.command("synth")
@handle_errors
def synth_cmd(
    camera: str = typer.Option("eyecam", "--camera", help="Camera preset: eyecam or consumer."),
    out: Path = typer.Option(..., "--out", "-o", help="Output folder for images, manifest.csv and truth.json."),
    seed: int = typer.Option(0, "--seed", help="Random seed (noise, LED jitter)."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing set."),
) -> None:
    """Render synthetic Experiment-2 images (two red LEDs at 0.15-2.3 m, room light and dark, a red folder)."""
    from camchar.synth.led_scene import write_experiment2

    _check_out_folder(out)
    truth = write_experiment2(out, camera=camera, seed=seed, force=force)
    info(f"{len(truth['images'])} images of camera preset {camera!r} -> {out} (manifest.csv, truth.json)")


def register(app: typer.Typer) -> None:
    """Add ``camchar colour`` to the main app."""
    app.add_typer(colour_app, name="colour")
