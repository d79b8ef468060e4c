"""Report appendix: the Mfitvid image-calibration file of each camera's recommended model, printed
verbatim (the one to load); the other models' files listed with their order and error."""

from __future__ import annotations

from camchar.reports.results import Results, Skipped

__all__ = ["section_appendix"]


def section_appendix(doc, res: Results) -> None:
    files = [(cr, name, cr.path.parent / m.files["imagecal"])
             for cr in res.calibrations for name, m in cr.models.items() if m.files.get("imagecal")]
    if not files:
        return
    doc.heading("Appendix A: Mfitvid image-calibration files")
    rec = {cr.name: (cr.cal.recommended.model if cr.cal.recommended else None) for cr in res.calibrations}
    others = [(cr, name, p) for cr, name, p in files if name != rec[cr.name]]
    files = [(cr, name, p) for cr, name, p in files if name == rec[cr.name]]
    if others:
        doc.paragraph("The recommended model's file of each camera is printed below. The other models' files, "
                      "in the same folder:", size=8)
        rows = []
        for cr, name, p in others:
            ap = next((a for a in cr.models[name].imagecal_approximation or () if a.file == p.name), None)
            if ap is None:
                err = "exact"
            else:
                err = f"order {ap.order}, RMS {ap.rms_px:.3g} px" if ap.rms_px is not None else "-"
            rows.append((cr.name, name, p.name, err))
        doc.table(("calibration", "model", "file", "angle polynomial"), rows)
    for cr, name, p in files:
        doc.heading(f"{cr.name} / {name}: {p.name}", 3)
        try:
            text = p.read_text(encoding="utf-8")
        except OSError as e:
            res.skipped.append(Skipped(f"{cr.name}/{name} imagecal", f"cannot read: {e.strerror}", str(p)))
            doc.paragraph(f"(file not readable: {e.strerror})", color="darkred")
            continue
        doc.verbatim(text.rstrip("\n"))
