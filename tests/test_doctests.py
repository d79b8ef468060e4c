"""Run every module's docstring examples: the Examples sections are part of the contract."""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import camchar

# Modules that need optional heavy state (none yet) could be listed here with a reason.
_SKIP: dict[str, str] = {}


def _modules():
    for info in pkgutil.walk_packages(camchar.__path__, prefix="camchar."):
        if info.name.startswith("camchar.cli"):
            continue  # commands are tested through the CLI runner
        yield info.name


@pytest.mark.parametrize("name", sorted(_modules()))
def test_docstring_examples(name):
    if name in _SKIP:
        pytest.skip(_SKIP[name])
    mod = importlib.import_module(name)
    result = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"
