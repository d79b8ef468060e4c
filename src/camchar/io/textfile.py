"""Reading text files safely: OS errors, folders, binary data and byte-order marks as one message.

Every camchar reader of a text format (imagecal, AVI1, CSV tables, YAML, JSON) starts here, so
a binary file, a folder given where a file is meant, an unreadable file or a UTF-8 byte-order
mark (spreadsheets write one) are handled the same way everywhere.

Examples
--------
>>> import tempfile, os
>>> p = os.path.join(tempfile.mkdtemp(), "t.csv")
>>> _ = open(p, "wb").write(b"\\xef\\xbb\\xbfa,b\\n1,2\\n")
>>> read_text(p).splitlines()[0]
'a,b'
>>> _ = open(p, "wb").write(bytes(range(256)))
>>> read_text(p, "CSV")
Traceback (most recent call last):
...
camchar.errors.InputError: ...t.csv: not a CSV text file (binary data: a NUL byte at byte 0)
"""

from __future__ import annotations

import errno
from pathlib import Path

from camchar.errors import InputError

__all__ = ["read_text", "decode_text", "os_error_message"]

_BOM = b"\xef\xbb\xbf"

_ERRNO_TEXT = {
    errno.ENOENT: "no such file or folder",
    errno.EISDIR: "is a folder, not a file",
    errno.ENOTDIR: "a part of this path is a file, not a folder",
    errno.EACCES: "permission denied",
    errno.EPERM: "permission denied",
    errno.EROFS: "read-only file system",
    errno.ENOSPC: "no space left on the device",
    errno.EEXIST: "exists already",
    errno.ENAMETOOLONG: "file name too long",
}


def os_error_message(e: OSError) -> str:
    """A short, user-facing description of an :class:`OSError` (no class name, no errno)."""
    return _ERRNO_TEXT.get(e.errno, e.strerror or "cannot be accessed")


def decode_text(data: bytes, path=None, what: str = "") -> str:
    """UTF-8 text of ``data`` (a byte-order mark dropped), or :class:`InputError` for binary data."""
    kind = f"{what} " if what else ""
    if data.startswith(_BOM):
        data = data[len(_BOM):]
    nul = data.find(b"\0")
    if nul >= 0:
        raise InputError(f"not a {kind}text file (binary data: a NUL byte at byte {nul})", path)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        raise InputError(f"not a {kind}text file (byte {e.start} is not UTF-8)", path, line) from None


def read_text(path, what: str = "") -> str:
    """Read a text file; every failure is :class:`InputError` naming ``path``.

    Parameters
    ----------
    path : str, Path, or an ``importlib.resources`` traversable
    what : str
        The format named in messages (``"CSV"``, ``"imagecal"``).
    """
    p = path if hasattr(path, "read_bytes") else Path(str(path))
    try:
        if isinstance(p, Path) and p.is_dir():
            raise InputError("is a folder, not a file", path)
        data = p.read_bytes()
    except OSError as e:
        raise InputError(f"cannot read: {os_error_message(e)}", path) from None
    return decode_text(data, path, what)
