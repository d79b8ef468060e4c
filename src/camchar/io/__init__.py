"""Small file helpers shared by every command: atomic writes and overwrite protection."""

from camchar.io.atomic import atomic_write_bytes, atomic_write_json, atomic_write_text, check_writable
from camchar.io.jsonfile import read_json

__all__ = ["atomic_write_bytes", "atomic_write_json", "atomic_write_text", "check_writable", "read_json"]
