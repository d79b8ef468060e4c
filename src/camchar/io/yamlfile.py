"""One YAML parser for camchar's readers (camera models, manifests, LED and camera tables).

A parser error becomes one :class:`~camchar.errors.InputError` naming the file and the line
PyYAML stopped at; a document nested too deeply for the parser (a deliberately deep file) is
refused the same way instead of overflowing the stack. The safe loader is the default: a file
cannot make the parser build arbitrary Python objects.

References
----------
- YAML Ain't Markup Language, version 1.1 (https://yaml.org/spec/1.1/); PyYAML documentation,
  ``yaml.safe_load``.

Examples
--------
>>> parse_yaml("a: 1\\nb: [2, 3]\\n", "x.yaml")
{'a': 1, 'b': [2, 3]}
>>> parse_yaml("a: 1\\nb: [2, 3\\n", "x.yaml")
Traceback (most recent call last):
...
camchar.errors.InputError: x.yaml:3: not valid YAML (expected ',' or ']', but got '<stream end>')
"""

from __future__ import annotations

from camchar.errors import InputError

__all__ = ["parse_yaml"]


def parse_yaml(text: str, path=None, what: str = "valid YAML", loader=None, first_line: int = 1):
    """The document in ``text``; an :class:`InputError` ``"not {what} (problem)"`` at the line.

    Parameters
    ----------
    text : str
    path : str or Path, optional
        The file the text came from, for the message.
    what : str
        What the text should have been, for the message (``"a readable OpenCV YAML file"``).
    loader : yaml.SafeLoader subclass, optional
        Default :class:`yaml.SafeLoader`.
    first_line : int
        The file's line number of the text's first line (when lines before it were dropped).
    """
    import yaml

    try:
        return yaml.load(text, Loader=loader or yaml.SafeLoader)  # noqa: S506 - a safe loader
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        raise InputError(f"not {what} ({getattr(e, 'problem', None) or 'malformed'})", path,
                         None if mark is None else mark.line + first_line) from None
    except RecursionError:
        raise InputError(f"not {what} (nested too deeply)", path) from None
