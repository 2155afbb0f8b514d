"""Reading the files a user hands us (vehicle and study TOML, a run's manifest), bounded."""

from __future__ import annotations

import json
import re
import tomllib
from pathlib import Path

from ._checks import SuspensionError

__all__ = ["MAX_FILE_BYTES", "MAX_NESTING", "read_text", "read_toml", "read_json"]

#: The largest file read (1 MiB): a vehicle or study file is a few kilobytes, and an endless
#: one (``/dev/zero``, a pipe) must end in a refusal, not in the machine's memory.
MAX_FILE_BYTES = 1 << 20

#: The deepest nesting accepted: brackets and braces, and the parts of a dotted key. A study
#: file nests four levels; tomllib recurses per bracket and takes quadratic time and memory
#: in the parts of a dotted key (10,000 parts: 1.3 s and 400 MB).
MAX_NESTING = 32

# TOML's strings and comments (whose brackets and dots mean nothing), its delimiters, and
# runs of anything else; an unterminated quote is one character and the parser refuses it.
_TOKEN = re.compile(r'''
    """(?:[^"\\]|\\.|"(?!""))*"""
  | \'\'\'.*?\'\'\'
  | "(?:[^"\\\n]|\\.)*"
  | '[^'\n]*'
  | \#[^\n]*
  | [\[\]{},=\n]
  | [^"'#\[\]{},=\n]+
  | .
''', re.VERBOSE | re.DOTALL)
_OPEN, _CLOSE = frozenset("[{"), frozenset("]}")
_DELIMITERS = frozenset("[]{},=\n")


def _size(limit: int) -> str:
    return f"{limit >> 20} MiB" if limit % (1 << 20) == 0 else f"{limit} bytes"


def read_text(path: str | Path, what: str, *, limit: int = MAX_FILE_BYTES) -> str:
    """The UTF-8 text of the file at ``path``, of at most ``limit`` bytes.

    Reads at most ``limit + 1`` bytes, so that an endless or huge file is refused at once.

    Parameters
    ----------
    path : path
    what : str
        What the file is, for the message (``"vehicle file"``).
    limit : int
        The largest size accepted, bytes.

    Raises
    ------
    SuspensionError
        Missing, a directory, unreadable, larger than ``limit`` or not UTF-8: one line that
        names the file.
    """
    name = f"{what} {str(path)!r}"
    try:
        with open(path, "rb") as fh:
            data = fh.read(limit + 1)
    except FileNotFoundError:
        raise SuspensionError(f"{name} does not exist") from None
    except IsADirectoryError:
        raise SuspensionError(f"{name} is a directory") from None
    except OSError as exc:
        raise SuspensionError(f"{name} cannot be read: {exc.strerror or exc}") from None
    if len(data) > limit:
        raise SuspensionError(f"{name} is larger than {_size(limit)}, the limit of a {what}")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SuspensionError(f"{name} is not UTF-8 text (byte {exc.start} is "
                              f"{data[exc.start]:#04x})") from None


def _nesting(text: str) -> int:
    """The deepest bracket nesting or dotted key of TOML ``text`` (an upper bound)."""
    depth = deepest = parts = 0
    for match in _TOKEN.finditer(text):
        token = match.group()
        if token in _OPEN:
            depth += 1
            deepest = max(deepest, depth)
        elif token in _CLOSE:
            depth -= 1
        if token in _DELIMITERS:
            parts = 0
        elif token[0] not in "\"'#":
            parts += token.count(".")
            deepest = max(deepest, parts + 1)
    return deepest


def read_toml(path: str | Path, what: str) -> dict:
    """The parsed TOML file at ``path`` (see :func:`read_text`), nesting at most
    :data:`MAX_NESTING` levels.

    Raises
    ------
    SuspensionError
        As :func:`read_text`; nested too deeply; not valid TOML.
    """
    text = read_text(path, what)
    if _nesting(text) > MAX_NESTING:
        raise SuspensionError(f"{what} {str(path)!r} nests more than {MAX_NESTING} levels "
                              "deep (brackets, braces or the parts of a dotted key)")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SuspensionError(f"{what} {str(path)!r} is not valid TOML: {exc}") from None


def read_json(path: str | Path, what: str, *, limit: int = MAX_FILE_BYTES):
    """The parsed JSON file at ``path`` (see :func:`read_text`).

    Raises
    ------
    SuspensionError
        As :func:`read_text`; not valid JSON or nested too deeply for the parser.
    """
    text = read_text(path, what, limit=limit)
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise SuspensionError(f"{what} {str(path)!r} is not valid JSON: {exc}") from None
    except RecursionError:
        raise SuspensionError(f"{what} {str(path)!r} nests too deeply") from None
