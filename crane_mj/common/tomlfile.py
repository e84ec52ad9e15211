"""Reading the project's TOML input files (rig files, measured files): one line per problem.

Entry points: :func:`read_text` (UTF-8 text, or a one-line error naming the
file), :func:`parse` (the TOML document, or the syntax error's line),
:func:`line_of` (where a key is set) and :func:`kind` (a non-number in words).
"""

from __future__ import annotations

import datetime
import re
import tomllib
from pathlib import Path
from typing import Any

from crane_mj.common.errors import CraneError


def read_text(path: Path, what: str) -> str:
    """The file's UTF-8 text (a byte-order mark allowed), or a one-line CraneError naming it.

    ``what``: the kind of file, for the message ("rig file").
    """
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise CraneError(f"{path}: no such {what}") from None
    except IsADirectoryError:
        raise CraneError(f"{path}: is a directory, not a {what}") from None
    except OSError as e:
        raise CraneError(f"{path}: cannot read the {what}: {e.strerror or e}") from None
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise CraneError(f"{path}: not UTF-8 text (byte 0x{raw[e.start]:02x} at offset "
                         f"{e.start})") from None


def parse(path: Path, text: str) -> dict[str, Any]:
    """The TOML document, or one CraneError line giving the syntax error's line."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        msg = str(e)
        m = re.search(r"\s*\(at line (\d+), column (\d+)\)$", msg)
        if m is None:
            raise CraneError(f"{path}: not valid TOML: {msg}") from None
        raise CraneError(f"{path}, line {m[1]}: not valid TOML: {msg[:m.start()]} "
                         f"(column {m[2]})") from None


def line_of(text: str, key: str) -> int | None:
    """The 1-based line where ``key`` is set (or opens a table), if it can be found."""
    k = re.escape(key)
    m = re.search(rf"^[ \t]*(?:\[\[?[ \t]*)?(?:{k}|\"{k}\"|'{k}')[ \t]*[.=\]]", text, re.M)
    return None if m is None else text.count("\n", 0, m.start()) + 1


def kind(value: Any) -> str:
    """A TOML value that is not a number, in words."""
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, str):
        return f"the string {value!r}"
    if isinstance(value, list | dict):
        return "an array" if isinstance(value, list) else "a table"
    if isinstance(value, datetime.date | datetime.time):
        return f"the date-time {value.isoformat()}"
    return f"a {type(value).__name__}"
