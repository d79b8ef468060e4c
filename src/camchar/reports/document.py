"""A flowing A4 document drawn with matplotlib alone: headings, wrapped text, tables, figures.

Every page is one matplotlib :class:`~matplotlib.figure.Figure` (made without pyplot, so the
caller's backend and figure list are untouched) saved into a multi-page PDF (``PdfPages``) with TrueType
(Type 42) fonts, so text and table cells are real, selectable, searchable text and plots stay
vector graphics. Matplotlib alone was chosen over a layout library (fpdf2 2.9 was tried: it
draws simple matplotlib SVGs but silently dropped figures with images, clip paths or colour
bars), so the report needs no dependency beyond the plotting one camchar already has.

A cursor runs down the page; anything that does not fit starts a new page. Long tables and
verbatim blocks are split across pages, repeating the table header.

Examples
--------
>>> import tempfile, os
>>> from pathlib import Path
>>> d = Path(tempfile.mkdtemp())
>>> doc = Document(d / "x.pdf", title="Example")
>>> doc.heading("1 Summary")
>>> doc.paragraph("A paragraph long enough to be wrapped over more than one line " * 3)
>>> doc.table(["name", "value"], [["fx", "512.3"], ["k1", "-0.31"]])
>>> ax, = doc.axes(2.0)
>>> _ = ax.plot([0, 1], [0, 1])
>>> doc.close()
1
"""

from __future__ import annotations

import functools
import textwrap
from pathlib import Path
from typing import Sequence

import matplotlib
from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties
from matplotlib.lines import Line2D
from matplotlib.textpath import TextToPath

__all__ = ["Document", "PAGE_SIZE_IN", "text_width_pt"]

#: A4 portrait, inches.
PAGE_SIZE_IN = (8.27, 11.69)
_MARGIN_IN = (0.75, 0.7, 0.75, 0.75)  # left, top, right, bottom
#: A section (level-1 heading) starts on the current page when at least this much of it is left.
_SECTION_MIN_ROOM_IN = 4.0
_SANS = "DejaVu Sans"
_MONO = "DejaVu Sans Mono"
_TTP = TextToPath()

_RC = {"pdf.fonttype": 42, "ps.fonttype": 42, "font.family": _SANS, "font.size": 8,
       "axes.titlesize": 8, "axes.labelsize": 7, "xtick.labelsize": 6.5, "ytick.labelsize": 6.5,
       "legend.fontsize": 6.5, "pdf.compression": 6}


@functools.lru_cache(maxsize=20000)
def text_width_pt(text: str, size: float, family: str = _SANS, weight: str = "normal") -> float:
    """Width of ``text`` set in ``family`` at ``size`` points, in points."""
    if not text:
        return 0.0
    prop = FontProperties(family=family, size=size, weight=weight)
    w, _, _ = _TTP.get_text_width_height_descent(text, prop, ismath=False)
    return float(w)


def _wrap(text: str, width_pt: float, size: float, family: str = _SANS, weight: str = "normal") -> list[str]:
    """Greedy word wrap by measured width; keeps explicit newlines."""
    out: list[str] = []
    for para in text.split("\n"):
        words = para.split(" ")
        line = ""
        for w in words:
            cand = w if not line else f"{line} {w}"
            if text_width_pt(cand, size, family, weight) <= width_pt or not line:
                line = cand
            else:
                out.append(line)
                line = w
        out.append(line)
    return out


class Document:
    """A multi-page A4 PDF written top to bottom.

    Parameters
    ----------
    path : str or Path
        Output PDF (written when :meth:`close` is called).
    title : str
        Shown in every page footer and in the PDF metadata.
    """

    def __init__(self, path: str | Path, title: str = "camchar report"):
        self.path = Path(path)
        self.title = title
        self._rc = matplotlib.rc_context(_RC)
        self._rc.__enter__()
        self._pdf = PdfPages(self.path, metadata={"Title": title, "Creator": "camchar"})
        self.n_pages = 0
        self.fig = None
        self.y = 0.0  # cursor, inches from the page top
        self.headings: list[str] = []
        w, h = PAGE_SIZE_IN
        self.left, self.top, self.right, self.bottom = _MARGIN_IN
        self.width_in = w - self.left - self.right
        self._closed = False
        self._first_on_page = False  # set to keep the next level-1 heading on the current page

    # --- pages -------------------------------------------------------------------------
    def new_page(self) -> None:
        """Finish the current page (if any) and start a new one."""
        self._finish_page()
        self.fig = Figure(figsize=PAGE_SIZE_IN)  # not pyplot: no global figure list, no backend switch
        self.y = self.top
        self.n_pages += 1

    def _finish_page(self) -> None:
        if self.fig is None:
            return
        self.fig.text(0.5, 0.35 / PAGE_SIZE_IN[1], f"{self.title}  —  page {self.n_pages}",
                      ha="center", va="bottom", fontsize=6.5, color="0.4")
        self._pdf.savefig(self.fig)
        self.fig = None

    def room(self) -> float:
        """Inches left on the current page."""
        if self.fig is None:
            return 0.0
        return PAGE_SIZE_IN[1] - self.bottom - self.y

    def ensure(self, height_in: float) -> None:
        """Start a new page unless ``height_in`` inches fit on this one."""
        if self.fig is None or self.room() < height_in:
            self.new_page()

    def space(self, height_in: float = 0.08) -> None:
        if self.fig is not None:
            self.y += height_in

    # --- coordinates -------------------------------------------------------------------
    def _fx(self, x_in: float) -> float:
        return x_in / PAGE_SIZE_IN[0]

    def _fy(self, y_in: float) -> float:
        return 1.0 - y_in / PAGE_SIZE_IN[1]

    def _text(self, x_in, y_in, s, **kw):
        return self.fig.text(self._fx(x_in), self._fy(y_in), s, va="top", **kw)

    def _rule(self, x0_in, x1_in, y_in, lw=0.5, color="0.3"):
        self.fig.add_artist(Line2D([self._fx(x0_in), self._fx(x1_in)], [self._fy(y_in)] * 2,
                                   transform=self.fig.transFigure, lw=lw, color=color))

    # --- flowing content ---------------------------------------------------------------
    def heading(self, text: str, level: int = 1) -> None:
        """A section (level 1: a new page unless most of this one is left) or subsection (level 2, 3) heading."""
        size = {1: 15, 2: 11.5, 3: 9.5}[level]
        if level == 1:
            if self.fig is not None and (self._first_on_page or self.room() >= _SECTION_MIN_ROOM_IN):
                self._first_on_page = False
                self.space(0.15)
            else:
                self.new_page()
        else:
            self.ensure(1.6)  # never strand a heading at the foot of a page
            self.space(0.12)
        self._text(self.left, self.y, text, fontsize=size, weight="bold")
        self.y += size / 72 * 1.45
        if level == 1:
            self._rule(self.left, self.left + self.width_in, self.y - 0.06, lw=0.8)
            self.y += 0.06
        self.headings.append(text)

    def paragraph(self, text: str, size: float = 8.5, color: str = "black", weight: str = "normal",
                  indent_in: float = 0.0, family: str = _SANS) -> None:
        """Wrapped text; breaks across pages line by line."""
        width_pt = (self.width_in - indent_in) * 72
        lead = size / 72 * 1.35
        for line in _wrap(text, width_pt, size, family, weight):
            self.ensure(lead)
            self._text(self.left + indent_in, self.y, line, fontsize=size, color=color,
                       weight=weight, family=family)
            self.y += lead
        self.y += lead * 0.35

    def bullets(self, items: Sequence[str], size: float = 8.5, color: str = "black") -> None:
        """A bulleted list."""
        for it in items:
            self.ensure(size / 72 * 1.4)
            self._text(self.left + 0.05, self.y, "•", fontsize=size, color=color)
            self.paragraph(it, size=size, color=color, indent_in=0.22)
            self.y -= size / 72 * 1.35 * 0.25

    def verbatim(self, text: str, size: float = 7.0) -> None:
        """Monospaced text exactly as given (long lines wrapped at the margin with a ``↵``)."""
        lead = size / 72 * 1.3
        max_chars = max(20, int(self.width_in * 72 / text_width_pt("M", size, _MONO)))
        for raw in text.expandtabs(8).splitlines() or [""]:
            pieces = textwrap.wrap(raw, max_chars - 1, drop_whitespace=False, replace_whitespace=False) or [""]
            for i, p in enumerate(pieces):
                self.ensure(lead)
                s = p + ("↵" if i < len(pieces) - 1 else "")
                self._text(self.left, self.y, s, fontsize=size, family=_MONO)
                self.y += lead
        self.y += lead * 0.5

    def table(self, header: Sequence[str], rows: Sequence[Sequence[object]], size: float = 7.5,
              align: Sequence[str] | None = None, caption: str | None = None, width_in: float | None = None,
              header_row: bool = True) -> None:
        """A ruled table of text cells; columns sized to their contents, split across pages.

        Numbers should arrive already formatted as strings (the report decides the digits).
        ``width_in`` limits the table's width (default: the text width); without ``header_row``
        the first column is set in bold instead (a key-value table).
        """
        header = [str(h) for h in header]
        rows = [["" if c is None else str(c) for c in r] for r in rows]
        n = len(header)
        pad = 6.0
        avail = (width_in or self.width_in) * 72
        while True:
            body_weight = ["normal"] * n if header_row else ["bold"] + ["normal"] * (n - 1)
            widths = [max([text_width_pt(header[j], size, weight="bold")]
                          + [text_width_pt(r[j], size, weight=body_weight[j]) for r in rows if j < len(r)]) + pad
                      for j in range(n)]
            if sum(widths) <= avail or size <= 5.5:
                break
            size -= 0.5
        if sum(widths) > avail:  # still too wide: share out the space, text may crowd
            widths = [w * avail / sum(widths) for w in widths]
        if align is None:
            align = ["left"] + ["right"] * (n - 1)
        lead = size / 72 * 1.5
        x = [self.left]
        for w in widths:
            x.append(x[-1] + w / 72)
        x_end = x[-1]

        def draw_header():
            self._rule(self.left, x_end, self.y, lw=0.8)
            self.y += 0.03
            if header_row:
                self._cells(header, x, widths, align, size, "bold")
                self.y += lead
                self._rule(self.left, x_end, self.y - 0.03, lw=0.5)

        self.ensure(lead * min(len(rows) + 2, 6) + (0.3 if caption else 0))
        if caption:
            self.paragraph(caption, size=7.5, color="0.25")
        draw_header()
        for r in rows:
            if self.room() < lead:
                self._rule(self.left, x_end, self.y, lw=0.8)
                self.new_page()
                draw_header()
            if header_row:
                self._cells(r, x, widths, align, size, "normal")
            else:
                self._cells(r[:1], x, widths, align, size, "bold")
                self._cells(["", *r[1:]], x, widths, align, size, "normal")
            self.y += lead
        self._rule(self.left, x_end, self.y - 0.02, lw=0.8)
        self.y += 0.12

    def _cells(self, cells, x, widths, align, size, weight):
        for j, c in enumerate(cells[: len(widths)]):
            a = align[j] if j < len(align) else "left"
            xi = x[j] + 3 / 72 if a == "left" else x[j + 1] - 3 / 72
            self._text(xi, self.y + 0.02, c, fontsize=size, weight=weight, ha=a)

    def axes(self, height_in: float, ncols: int = 1, nrows: int = 1, caption: str | None = None,
             wspace_in: float = 0.55, hspace_in: float = 0.45, left_pad_in: float = 0.45,
             bottom_pad_in: float = 0.35, top_pad_in: float = 0.2, right_pad_in: float = 0.1):
        """Reserve a band of ``height_in`` inches and return ``nrows * ncols`` axes in it.

        Returns a flat list of axes, row by row. Pads leave room for tick labels and titles.
        """
        cap_h = 0.0
        if caption:
            cap_h = len(_wrap(caption, self.width_in * 72, 7.5)) * 7.5 / 72 * 1.35 + 0.05
        self.ensure(height_in + cap_h)
        W = self.width_in - left_pad_in - right_pad_in - wspace_in * (ncols - 1)
        H = height_in - top_pad_in - bottom_pad_in - hspace_in * (nrows - 1)
        cw, ch = W / ncols, H / nrows
        out = []
        for i in range(nrows):
            for j in range(ncols):
                x0 = self.left + left_pad_in + j * (cw + wspace_in)
                y_top = self.y + top_pad_in + i * (ch + hspace_in)
                rect = [self._fx(x0), self._fy(y_top + ch), cw / PAGE_SIZE_IN[0], ch / PAGE_SIZE_IN[1]]
                out.append(self.fig.add_axes(rect))
        self.y += height_in
        if caption:
            self.paragraph(caption, size=7.5, color="0.25")
        return out

    def axes_at(self, x_in: float, y_in: float, width_in: float, height_in: float):
        """One axes at a fixed place on the current page (top-left corner ``x_in, y_in`` from the
        page's top-left), leaving the cursor where it is: for a figure beside a table."""
        rect = [self._fx(x_in), self._fy(y_in + height_in), width_in / PAGE_SIZE_IN[0], height_in / PAGE_SIZE_IN[1]]
        return self.fig.add_axes(rect)

    # --- end ---------------------------------------------------------------------------
    def close(self) -> int:
        """Write the last page and the file; returns the number of pages."""
        if self._closed:
            return self.n_pages
        if self.fig is None and self.n_pages == 0:
            self.new_page()
        self._finish_page()
        self._pdf.close()
        self._rc.__exit__(None, None, None)
        self._closed = True
        return self.n_pages

    def abort(self) -> None:
        """Close without caring about the result (used when building failed)."""
        try:
            self.fig = None
            self._pdf.close()
        finally:
            self._rc.__exit__(None, None, None)
            self._closed = True
