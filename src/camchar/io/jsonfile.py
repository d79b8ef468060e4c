"""Reading camchar's JSON result files with errors that name the file and line."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from camchar.errors import InputError
from camchar.io.textfile import read_text

__all__ = ["read_json"]


def read_json(path: str | Path, schema: str | None = None, what: str = "camchar") -> Any:
    """Parse the JSON file ``path``; with ``schema``, require ``{"schema": schema, ...}``.

    Raises
    ------
    InputError
        Unreadable file, invalid JSON (with its line), or another schema.

    Examples
    --------
    >>> import tempfile, os
    >>> p = os.path.join(tempfile.mkdtemp(), "x.json")
    >>> _ = open(p, "w").write('{"schema": "camchar.x/1", "a": 1}')
    >>> read_json(p, "camchar.x/1")["a"]
    1
    """
    text = read_text(path, "JSON")
    try:
        d = json.loads(text)
    except json.JSONDecodeError as e:
        raise InputError(f"not valid JSON ({e.msg})", path, e.lineno) from None
    except RecursionError:
        raise InputError("not valid JSON (nested too deeply)", path) from None
    if schema is not None and (not isinstance(d, dict) or d.get("schema") != schema):
        raise InputError(f"not a {what} file (schema {schema!r} expected)", path)
    return d
