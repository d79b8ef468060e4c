"""Errors that camchar reports to users as one line, never as a traceback.

Every error names the file (and line, where there is one) and what is wrong, so that the
CLI can print ``error: FILE:LINE: message`` and exit with code 2.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["CamcharError", "InputError", "OutputExistsError", "format_location"]


def format_location(path: str | Path | None = None, line: int | None = None) -> str:
    """Return ``"path:line: "`` (or the part that is known) for an error message."""
    if path is None:
        return ""
    return f"{path}:{line}: " if line is not None else f"{path}: "


class CamcharError(Exception):
    """Base of all errors camchar reports to users.

    Parameters
    ----------
    message : str
        What is wrong, in one sentence.
    path : str or Path, optional
        The file the problem is in.
    line : int, optional
        1-based line number in ``path``.
    """

    exit_code = 2

    def __init__(self, message: str, path: str | Path | None = None, line: int | None = None):
        self.message = message
        self.path = None if path is None else str(path)
        self.line = line
        super().__init__(f"{format_location(path, line)}{message}")


class InputError(CamcharError, ValueError):
    """Bad input: a file that cannot be read, a malformed value, impossible geometry."""


class OutputExistsError(CamcharError, FileExistsError):
    """An output exists and ``--force`` was not given."""
