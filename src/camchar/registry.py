"""Method registries: one way to look a method up by name, one error for an unknown name.

A registry is a dict from a method's name to its function (or to a tuple holding it), as in
colour-science (``colour.SD_SINGLE_LED_METHODS``, dispatched by ``colour.sd_single_led``).
Adding a method is adding an entry; every dispatcher calls :func:`dispatch`, so an unknown name
raises the same :class:`~camchar.errors.InputError` listing the known names everywhere.

Key style (colour-science's): a published method is named "Author Year" (``"Bodhaine 1999"``,
``"Elterman 1968"``, ``"Ohno 2005"``) or by the standard's designation (``"ICAO Doc 9328"``);
a method that is not one publication gets a short capitalised description
(``"First principles"``, ``"Dark background"``). Look-ups compare canonical forms, ignoring
case, spaces, hyphens and underscores (colour-science's ``CanonicalMapping`` does the same),
so ``elterman1968`` on the command line finds ``"Elterman 1968"``.

References
----------
- colour-science developers, ``colour/utilities/data_structures.py`` (``CanonicalMapping``)
  and ``colour/colorimetry/spectrum.py`` / ``colour/colorimetry/lefs.py`` (method registries).

Examples
--------
>>> REG = {"Elterman 1968": "tables", "First principles": "formulae"}
>>> dispatch(REG, "elterman1968", "extinction method")
'tables'
>>> method_name(REG, "first-principles", "extinction method")
'First principles'
>>> dispatch(REG, "nope", "extinction method")
Traceback (most recent call last):
...
camchar.errors.InputError: unknown extinction method 'nope'; known: Elterman 1968, First principles
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

from camchar.errors import InputError

__all__ = ["canonical", "method_name", "dispatch"]

_NOT_ALNUM = re.compile(r"[^0-9a-z]+")


def canonical(name: str) -> str:
    """Canonical form of a method name: lower case, letters and digits only.

    Examples
    --------
    >>> canonical("ICAO Doc 9328"), canonical("first-principles")
    ('icaodoc9328', 'firstprinciples')
    """
    return _NOT_ALNUM.sub("", str(name).lower())


def method_name(registry: Mapping[str, Any], name: str, what: str) -> str:
    """The registry's own key for ``name`` (exact, else by :func:`canonical` form).

    Parameters
    ----------
    registry : mapping
        Method name -> function (or anything).
    name : str
        The name asked for.
    what : str
        What the names name, for the error message (``"extinction method"``).

    Returns
    -------
    key : str

    Raises
    ------
    InputError
        ``unknown <what> '<name>'; known: <keys>``.
    """
    if name in registry:
        return name
    c = canonical(name)
    for key in registry:
        if canonical(key) == c:
            return key
    raise InputError(f"unknown {what} {name!r}; known: {', '.join(registry)}")


def dispatch(registry: Mapping[str, Any], name: str, what: str) -> Any:
    """The entry of ``registry`` for ``name`` (see :func:`method_name`)."""
    return registry[method_name(registry, name, what)]
