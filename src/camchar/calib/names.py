"""The names of the models ``camchar calibrate`` fits, and the ``--models`` parser.

Kept apart from :mod:`camchar.calib.calibrate` (whose fits need SciPy) so that the command
line checks its arguments before it has paid for those imports.

Examples
--------
>>> parse_models("heikkila,poly3", order=5)
['heikkila', 'poly3', 'poly5']
>>> parse_models(None) == list(DEFAULT_MODELS)
True
"""

from __future__ import annotations

import re

from camchar.errors import InputError

__all__ = ["DEFAULT_MODELS", "ALL_MODELS", "check_model_name", "parse_models"]

#: The models of a run without ``--models``; a wide lens adds more (see
#: :func:`camchar.calib.calibrate.prepare`).
DEFAULT_MODELS = ("heikkila", "poly1", "poly3", "opencv5")
#: Every named model (the keys of :data:`camchar.calib.calibrate.FITS`); ``polyN`` besides.
ALL_MODELS = ("heikkila", "poly1", "poly3", "opencv5", "opencv8", "fisheye", "mrcal-opencv8", "mrcal-splined")


def check_model_name(name: str) -> str:
    """``name`` when it is a known model or ``polyN`` (N = 1..9); else :class:`InputError`."""
    m = re.fullmatch(r"poly(\d+)", name)
    if name in ALL_MODELS or (m and 1 <= int(m.group(1)) <= 9):
        return name
    raise InputError(f"unknown model {name!r}; known: {', '.join(ALL_MODELS)}, polyN (N = 1..9), all")


def parse_models(spec: str | None, order: int | None = None) -> list[str]:
    """Model names from ``--models`` (comma list or ``all``) and ``--order N`` (adds ``polyN``)."""
    if not spec:
        names = list(DEFAULT_MODELS)
    else:
        names = []
        for s in spec.split(","):
            s = s.strip()
            if not s:
                continue
            names.extend(ALL_MODELS if s == "all" else [s])
    if order is not None:
        if not 1 <= order <= 9:
            raise InputError(f"--order must be 1..9, got {order}")
        names.append(f"poly{order}")
    out = list(dict.fromkeys(names))
    for n in out:
        check_model_name(n)
    return out
