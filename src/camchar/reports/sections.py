"""The sections of the characterisation report, in order, in a registry.

Each section function takes the :class:`~camchar.reports.document.Document` and the loaded
:class:`~camchar.reports.results.Results`, writes its part, and returns nothing. Numbers are
printed from the result files as stored (digits chosen in :mod:`camchar.reports.format`). A
section without data writes one line naming the command that would fill it.
"""

from __future__ import annotations

from typing import Any, Callable

from camchar.reports.appendix import section_appendix
from camchar.reports.colour import section_colour
from camchar.reports.comparison import section_comparison
from camchar.reports.dataset import section_data
from camchar.reports.geometry import section_coefficients, section_geometry
from camchar.reports.results import Results
from camchar.reports.summary import section_summary
from camchar.reports.visibility import section_visibility

__all__ = ["SECTIONS"]

#: Report sections in order: name -> function(doc, results).
SECTIONS: dict[str, Callable[[Any, Results], None]] = {
    "summary": section_summary,
    "data": section_data,
    "geometry": section_geometry,
    "comparison": section_comparison,
    "colour": section_colour,
    "visibility": section_visibility,
    "appendix": section_appendix,
    "coefficients": section_coefficients,
}
