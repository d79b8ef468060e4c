"""Report appendix: the Mfitvid image-calibration files, printed verbatim."""

from __future__ import annotations

from camchar.reports.results import Results, Skipped

__all__ = ["section_appendix"]


def section_appendix(doc, res: Results) -> None:
    files = [(cr, name, cr.path.parent / m.files["imagecal"])
             for cr in res.calibrations for name, m in cr.models.items() if m.files.get("imagecal")]
    if not files:
        return
    doc.heading("Appendix A: Mfitvid image-calibration files")
    for cr, name, p in files:
        doc.heading(f"{cr.name} / {name}: {p.name}", 3)
        try:
            text = p.read_text(encoding="utf-8")
        except OSError as e:
            res.skipped.append(Skipped(f"{cr.name}/{name} imagecal", f"cannot read: {e.strerror}", str(p)))
            doc.paragraph(f"(file not readable: {e.strerror})", color="darkred")
            continue
        doc.verbatim(text.rstrip("\n"))
