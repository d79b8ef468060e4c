"""Report section 5, colour response, drawn from ``colour.json`` (schema ``camchar.colour/1``).

Everything printed or plotted here is read from the file written by
:func:`camchar.colour.analyse`: the Experiment-2 tables (per LED, Av.LED, camera summary), the
channel means against distance, the recorded chromaticities against the LED model, the
separability of LED and background pixels (ROC curves, the recommended detector) and the
clipping diagnostics. Nothing is re-measured; formatting (digits) is the only change.

References
----------
- 2008 Cranfield University MSc thesis (College of Aeronautics), Experiment 2: table layout
  "mean, sigma, median" per channel, Av.LED and summary rows.
- IEC 61966-2-1:1999 (sRGB primaries, drawn on the xy diagram).
- CIE 015:2004 Colorimetry (the spectral locus of the CIE 1931 2 degree observer, stored in
  ``reports/data/cie1931_locus.csv`` from colour-science's table).

Examples
--------
>>> msm({"mean": 231.44, "sigma": 1.06, "median": 232})
'231.4 / 1.1 / 232.0'
>>> rows = [{"camera": "c", "image": "0000", "distance_m": 0.15, "lighting": "room", "led": "top",
...          "channel": ch, "mean": 200.0, "sigma": 1.0, "median": 200.0} for ch in "RGB"]
>>> experiment2_table(rows, "c")[1]
[['0000', '0.15', 'room', 'top', '200.0 / 1.0 / 200.0', '200.0 / 1.0 / 200.0', '200.0 / 1.0 / 200.0', '—']]
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np

from camchar.reports.format import DASH, fmt

__all__ = ["msm", "experiment2_table", "summary_rows", "led_recommendations", "clipping_warnings",
           "section_colour", "draw_channels_vs_distance", "draw_xy", "draw_roc", "spectral_locus"]

CHANNELS = ("R", "G", "B", "avg")
_CH_COLOUR = {"R": "tab:red", "G": "tab:green", "B": "tab:blue", "avg": "0.3"}
#: sRGB primaries (IEC 61966-2-1), CIE 1931 xy.
SRGB_XY = np.array([[0.64, 0.33], [0.30, 0.60], [0.15, 0.06]])


def msm(row: dict) -> str:
    """``mean / sigma / median`` of one table row, one decimal each (the study's layout)."""
    return f"{fmt(row.get('mean'), '{:.1f}')} / {fmt(row.get('sigma'), '{:.1f}')} / {fmt(row.get('median'), '{:.1f}')}"


def experiment2_table(rows: list[dict], camera: str, av_led: list[dict] = (), summary: list[dict] = ()):
    """Header and rows of one camera's Experiment-2 table from ``colour.json`` ``tables``.

    One line per (image, LED) with a ``mean / sigma / median`` cell per channel; each image's
    Av.LED line follows its LEDs; the camera's summary line closes the table.
    """
    groups: "OrderedDict[tuple, dict]" = OrderedDict()
    extra = [r for r in av_led if r.get("camera") == camera]
    by_image_av: dict[str, list[dict]] = {}
    for r in extra:
        by_image_av.setdefault(str(r.get("image")), []).append(r)
    order: list[tuple] = []
    for r in rows:
        if r.get("camera") != camera:
            continue
        key = (str(r.get("image")), r.get("led"))
        if key not in groups:
            groups[key] = {"meta": r}
            order.append(key)
        groups[key][r.get("channel")] = r
    lines = []
    done_av = set()

    def add(meta, cells_by_ch, led_label):
        d = meta.get("distance_m")
        lines.append([str(meta.get("image")), fmt(d, "{:.2f}"), str(meta.get("lighting") or ""),
                      led_label] + [msm(cells_by_ch[c]) if c in cells_by_ch else DASH for c in CHANNELS])

    for i, key in enumerate(order):
        g = groups[key]
        add(g["meta"], g, str(key[1]))
        nxt = order[i + 1][0] if i + 1 < len(order) else None
        if nxt != key[0] and key[0] in by_image_av and key[0] not in done_av:
            av = {r.get("channel"): r for r in by_image_av[key[0]]}
            add(by_image_av[key[0]][0], av, "Av.LED")
            done_av.add(key[0])
    for r in [s for s in summary if s.get("camera") == camera][:1]:
        cells = {s.get("channel"): s for s in summary if s.get("camera") == camera}
        lines.append(["all", DASH, "", "summary"] + [msm(cells[c]) if c in cells else DASH for c in CHANNELS])
    header = ["image", "dist. m", "light", "LED"] + [f"{c} mean / σ / median" if c != "avg" else
                                                     "avg sum RGB" for c in CHANNELS]
    return header, lines


def summary_rows(summary: list[dict]) -> list[list[str]]:
    """One line per camera: the summary row's ``mean / sigma / median`` per channel."""
    cams = list(OrderedDict.fromkeys(r.get("camera") for r in summary))
    out = []
    for c in cams:
        cells = {r.get("channel"): r for r in summary if r.get("camera") == c}
        out.append([str(c)] + [msm(cells[ch]) if ch in cells else DASH for ch in CHANNELS])
    return out


def led_recommendations(colour: dict) -> dict[str, str]:
    """Camera -> the recommended LED detector sentence (``separability.<camera>.recommended.verdict``)."""
    out = {}
    for cam, s in (colour.get("separability") or {}).items():
        v = ((s or {}).get("recommended") or {}).get("verdict")
        if v:
            out[cam] = str(v)
    return out


def clipping_warnings(colour: dict, threshold: float = 0.5) -> list[str]:
    """Warnings for cameras whose LED pixels are mostly clipped in all channels."""
    out = []
    for cam, s in (colour.get("saturation") or {}).items():
        f = (s or {}).get("all_clipped_fraction_mean")
        if isinstance(f, (int, float)) and f >= threshold:
            out.append(f"clipped LEDs on {cam}: {100 * f:.0f} % of LED pixels are clipped in all channels, "
                       "so their colour is not measured (use a shorter exposure or a neutral-density filter)")
    return out


# --- figures ------------------------------------------------------------------------------
def draw_channels_vs_distance(ax, av_led: list[dict], camera: str) -> None:
    """Av.LED channel means (error bars: sigma) against distance; open markers: darkness."""
    for ch in ("R", "G", "B"):
        rs = sorted((r for r in av_led if r.get("camera") == camera and r.get("channel") == ch
                     and r.get("distance_m") is not None), key=lambda r: r["distance_m"])
        for light, mk in (("room", "o"), ("dark", "s")):
            sel = [r for r in rs if (r.get("lighting") or "room") == light] if light == "dark" else \
                  [r for r in rs if (r.get("lighting") or "room") != "dark"]
            if not sel:
                continue
            d = np.array([r["distance_m"] for r in sel], float)
            m = np.array([r["mean"] for r in sel], float)
            s = np.array([r["sigma"] for r in sel], float)
            ax.errorbar(d, m, yerr=s, fmt=mk + ("-" if light != "dark" else ""), ms=3.5, lw=0.8, capsize=2,
                        color=_CH_COLOUR[ch], mfc=_CH_COLOUR[ch] if light != "dark" else "white",
                        label=f"{ch} ({light})")
    ax.set_xlabel("distance (m)")
    ax.set_ylabel("Av.LED mean (DN)")
    ax.set_ylim(0, 262)
    ax.axhline(255, color="0.5", lw=0.5, ls=":")
    ax.set_title(f"{camera}: RGB of the LED vs distance")
    ax.legend(frameon=False, ncol=2, fontsize=5.5, loc="lower left")


def spectral_locus() -> np.ndarray:
    """``(N, 2)`` CIE 1931 xy of the spectral locus, 380-700 nm (package data ``cie1931_locus.csv``).

    Examples
    --------
    >>> loc = spectral_locus()
    >>> loc.shape, bool(loc[:, 0].argmax() == len(loc) - 1)
    ((65, 2), True)
    """
    from importlib.resources import files

    text = files("camchar.reports").joinpath("data/cie1931_locus.csv").read_text(encoding="utf-8")
    rows = [ln.split(",") for ln in text.splitlines() if ln and not ln.startswith("#")][1:]
    return np.array([[float(r[1]), float(r[2])] for r in rows])


def draw_xy(ax, colour_doc: dict) -> None:
    """CIE 1931 xy: spectral locus, sRGB gamut, LED model, each LED region and camera means."""
    loc = spectral_locus()
    ax.plot(*np.vstack([loc, loc[:1]]).T, color="0.5", lw=0.6)
    ax.fill(*SRGB_XY.T, facecolor="none", edgecolor="0.3", lw=0.6, ls="--", label="sRGB gamut")
    m = colour_doc.get("led_model") or {}
    if m.get("xy"):
        ax.plot(*m["xy"], "*", ms=8, color="darkred", label=f"LED model ({m.get('dominant_nm_model', 0):.0f} nm)")
    cams = sorted((colour_doc.get("chromaticity") or {}).keys())
    marks = dict(zip(cams, ["o", "^", "s", "D", "v"]))
    for k, cam in enumerate(cams):
        pts = np.array([r["colour"]["xy"] for r in colour_doc.get("regions", [])
                        if r.get("camera") == cam and r.get("kind") == "led" and (r.get("colour") or {}).get("xy")],
                       float).reshape(-1, 2)
        c = f"C{k}"
        if len(pts):
            ax.scatter(*pts.T, s=6, color=c, alpha=0.5, marker=marks.get(cam, "o"))
        xy = (colour_doc["chromaticity"][cam] or {}).get("xy_mean")
        if xy:
            ax.plot(*xy, marks.get(cam, "o"), ms=6, mfc="none", mec=c, mew=1.2, label=f"{cam} mean")
    ax.set_xlim(0, 0.8)
    ax.set_ylim(0, 0.9)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_title("LED colour, CIE 1931 xy (sRGB assumed)")
    ax.legend(frameon=False, fontsize=5.5, loc="upper right")


def draw_roc(ax, features: list[dict], recommended: str | None, camera: str) -> None:
    """ROC curves of every pixel feature; the recommended one drawn thick."""
    for f in features:
        roc = f.get("roc") or {}
        if not roc.get("fpr"):
            continue
        thick = f.get("feature") == recommended
        ax.plot(roc["fpr"], roc["tpr"], lw=1.6 if thick else 0.7,
                label=f"{f['feature']} (AUC {f.get('auc', float('nan')):.3f})", zorder=3 if thick else 2)
    ax.plot([0, 1], [0, 1], color="0.7", lw=0.5, ls=":")
    ax.set_xscale("symlog", linthresh=1e-3)
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.02)
    ax.set_xlabel("false-positive rate (background pixels)")
    ax.set_ylabel("true-positive rate (LED pixels)")
    ax.set_title(f"{camera}: LED vs background pixels")
    ax.legend(frameon=False, fontsize=5, loc="lower right")


# --- the section ----------------------------------------------------------------------------
def section_colour(doc, res) -> None:
    c = res.colour
    if not c:
        return
    doc.heading("5 Colour response")
    tables = c.get("tables") or {}
    cams = sorted({r.get("camera") for r in tables.get("led_rows", [])} | set((c.get("chromaticity") or {}).keys()))
    doc.paragraph(f"From {res.colour_path}: {len(c.get('regions', []))} regions measured in the images of "
                  f"{c.get('source', '—')} for camera(s) {', '.join(map(str, cams)) or '—'}. "
                  "Statistics follow the study's GIMP procedure (mean, sigma dividing by N, GIMP's median); "
                  "Av.LED is the mean of an image's LED rows, the summary the mean of the camera's Av.LED rows, "
                  "'avg sum RGB' the mean of the three channels.")
    recs = led_recommendations(c)
    for cam, v in recs.items():
        doc.paragraph(f"Recommended LED detector, {v}.", weight="bold")
    for w in clipping_warnings(c):
        doc.paragraph(f"Warning: {w}.", color="darkred")

    _tables(doc, tables, cams)
    _rgb_vs_distance(doc, tables, cams)
    _chromaticity(doc, c)
    _separability(doc, c)
    _clipping(doc, c)
    _rejected(doc, c)


def _tables(doc, tables: dict, cams: list) -> None:
    doc.heading("5.1 Experiment-2 tables", 2)
    summ = tables.get("summary") or []
    if summ:
        doc.table(["camera"] + [f"{ch} mean / σ / median" if ch != "avg" else "avg sum RGB" for ch in CHANNELS],
                  summary_rows(summ), caption="Camera summary rows (colour.json tables.summary): mean of the "
                  "Av.LED rows over all positions.", size=7)
    for cam in cams:
        header, rows = experiment2_table(tables.get("led_rows") or [], cam, tables.get("av_led") or [], summ)
        if rows:
            doc.table(header, rows, size=6.5, align=["left", "right", "left", "left"] + ["right"] * 4,
                      caption=f"{cam}: per LED, Av.LED and summary rows (colour.json tables.led_rows, av_led, "
                              "summary), in DN.")
    samples = tables.get("samples") or []
    if samples:
        for cam in sorted({r.get("camera") for r in samples}):
            header, rows = experiment2_table(samples, cam)
            if rows:
                doc.table(header, rows, size=6.5, align=["left", "right", "left", "left"] + ["right"] * 4,
                          caption=f"{cam}: non-emitting colour samples (tables.samples).")



def _rgb_vs_distance(doc, tables: dict, cams: list) -> None:
    av = tables.get("av_led") or []
    if av and cams:
        doc.heading("5.2 RGB against distance", 2)
        n = len(cams)
        ncols = min(2, n)
        axs = doc.axes(2.6 * int(np.ceil(n / ncols)), ncols=ncols, nrows=int(np.ceil(n / ncols)),
                       caption="Av.LED channel means against distance (error bars: the Av.LED sigma); filled "
                       "markers room light, open markers darkness; dotted line: 255 DN.")
        for ax, cam in zip(axs, cams):
            draw_channels_vs_distance(ax, av, cam)
        for ax in axs[len(cams):]:
            ax.set_axis_off()



def _chromaticity(doc, c: dict) -> None:
    chroma = c.get("chromaticity") or {}
    if chroma:
        doc.heading("5.3 Chromaticity", 2)
        rows = []
        for cam, ch in chroma.items():
            ch = ch or {}
            rg, xy = ch.get("rg_mean") or [None, None], ch.get("xy_mean") or [None, None]
            rows.append([cam, str(ch.get("n_regions", DASH)), f"{fmt(rg[0], '{:.3f}')}, {fmt(rg[1], '{:.3f}')}",
                         f"{fmt(xy[0], '{:.3f}')}, {fmt(xy[1], '{:.3f}')}", fmt(ch.get("dominant_nm"), "{:.0f}"),
                         fmt(ch.get("purity"), "{:.2f}")])
        m = c.get("led_model") or {}
        if m.get("xy"):
            rows.append([f"LED model ({m.get('led', '')})", DASH, DASH, f"{m['xy'][0]:.3f}, {m['xy'][1]:.3f}",
                         fmt(m.get("dominant_nm_model"), "{:.0f}"), fmt(m.get("purity_model"), "{:.2f}")])
        doc.table(["camera", "regions", "rg mean", "xy mean", "dominant nm", "purity"], rows,
                  caption="Mean chromaticity of the LED regions (colour.json chromaticity; a negative dominant "
                  "wavelength is a purple, minus the complementary wavelength) and the LED's spectral model.")
        for cam, ch in chroma.items():
            if (ch or {}).get("vs_model"):
                doc.paragraph(f"{cam}: {ch['vs_model']}", size=7.5)
        (ax,) = doc.axes(3.2, left_pad_in=1.6, right_pad_in=1.6,
                         caption="LED regions (small markers) and each camera's mean (large open markers) on the "
                         "CIE 1931 xy diagram with the spectral locus, the sRGB gamut (dashed) and the LED model.")
        draw_xy(ax, c)



def _separability(doc, c: dict) -> None:
    sep = c.get("separability") or {}
    if sep:
        doc.heading("5.4 Separability and the LED detector", 2)
        for cam, s in sep.items():
            rec = (s or {}).get("recommended") or {}
            feats = (s or {}).get("features") or []
            rows = [[f.get("feature", "?"), fmt(f.get("auc"), "{:.4f}"), fmt(f.get("dprime"), "{:.2f}"),
                     f"{f.get('direction', '')} {fmt(f.get('threshold'))}", fmt(f.get("tpr"), "{:.3f}"),
                     fmt(f.get("fpr"), "{:.2g}"), fmt(f.get("led_mean")), fmt(f.get("background_mean"))]
                    for f in feats]
            if rows:
                doc.table(["feature", "AUC", "d'", "threshold", "TPR", "FPR", "LED mean", "bg mean"], rows,
                          caption=f"{cam}: how well each pixel feature separates LED pixels from background "
                          f"pixels (colour.json separability.{cam}.features; n LED {feats[0].get('n_led', '—')}, "
                          f"n background {feats[0].get('n_background', '—')}).", size=7)
            op = rec.get("operating_point") or {}
            doc.paragraph(f"{cam}: recommended detector {rec.get('feature', '—')} {rec.get('direction', '')} "
                          f"{fmt(rec.get('detector_threshold'))} (Youden threshold {fmt(rec.get('threshold'))}; "
                          f"low-FPR operating point {fmt(op.get('threshold'))} with TPR {fmt(op.get('tpr'))} at "
                          f"FPR {fmt(op.get('fpr'), '{:.1e}')})."
                          + (f" Detector file: {s['detector_file']}." if s.get("detector_file") else ""), size=7.5)
        n = len(sep)
        axs = doc.axes(2.6 * int(np.ceil(n / 2)), ncols=min(2, n), nrows=int(np.ceil(n / 2)),
                       caption="ROC curves of the pixel features (false-positive rate on a linear-then-log axis); "
                       "the recommended feature is drawn thick.")
        for ax, (cam, s) in zip(axs, sep.items()):
            draw_roc(ax, (s or {}).get("features") or [], ((s or {}).get("recommended") or {}).get("feature"), cam)
        for ax in axs[n:]:
            ax.set_axis_off()



def _clipping(doc, c: dict) -> None:
    sat = c.get("saturation") or {}
    if sat:
        doc.heading("5.5 Clipping", 2)
        rows = []
        for cam, s in sat.items():
            s = s or {}
            core, rim = s.get("core_rg_mean") or [None], s.get("rim_rg_mean") or [None]
            f = s.get("all_clipped_fraction_mean")
            rows.append([cam, DASH if f is None else f"{100 * f:.1f}", fmt(core[0], "{:.3f}"),
                         fmt(s.get("core_purity_mean"), "{:.2f}"), fmt(rim[0], "{:.3f}"),
                         fmt(s.get("rim_purity_mean"), "{:.2f}")])
        doc.table(["camera", "clipped in R,G,B %", "core r", "core purity", "rim r", "rim purity"], rows,
                  caption="LED pixels clipped in all three channels (mean over the LED regions) and the colour of "
                  "the LED core and of its unclipped rim (colour.json saturation).")
        for cam, s in sat.items():
            if (s or {}).get("verdict"):
                doc.paragraph(f"{s['verdict']}.", size=7.5)
        regs = [r for r in c.get("regions", []) if r.get("kind") == "led" and r.get("saturation")]
        if regs:
            (ax,) = doc.axes(2.4, bottom_pad_in=0.55,
                             caption="Fraction of each LED region's pixels clipped in all channels, by "
                                     "image (colour.json regions[].saturation.all_clipped_fraction).")
            # image number and LED label under each bar; the camera is the bar colour
            labels = [f"{r.get('image', '?').split('/')[-1].rsplit('.', 1)[0].rsplit('-', 1)[-1]} "
                      f"{str(r.get('label', ''))[:3]}" for r in regs]
            vals = [100 * float(r["saturation"].get("all_clipped_fraction") or 0) for r in regs]
            cams_r = sorted({r.get("camera") for r in regs})
            x = np.arange(len(regs))
            for k, cam in enumerate(cams_r):
                sel = [i for i, r in enumerate(regs) if r.get("camera") == cam]
                ax.bar(x[sel], [vals[i] for i in sel], color=f"C{k}", label=cam)
            ax.legend(frameon=False, fontsize=6, loc="upper right")
            ax.set_xticks(x, labels, rotation=90, fontsize=5)
            ax.set_ylabel("clipped in R, G, B (%)")
            ax.set_ylim(0, 105)
            ax.set_xlim(-0.7, len(regs) - 0.3)


def _rejected(doc, c: dict) -> None:
    rej = c.get("rejected") or []
    if rej:
        doc.table(["image", "label", "reason"], [[str(r.get("image", "")), str(r.get("label", "")),
                                                  str(r.get("reason", ""))] for r in rej],
                  align=["left"] * 3, caption="Regions not measured (colour.json rejected).")
