"""Reading a named input file as text or JSON; every failure is one InputError line.

(YAML, which only bags use, is read by ``apo_msgs_py.bagmeta`` on ``read_text``.)
"""

import json
import os

from apo_contacts.errors import InputError

MAX_NESTING = 200  # JSON deeper than this is not a file of ours (and overflows the parser)


def read_text(path, what):
    """The file's text (UTF-8); a missing file, a folder, a non-path or bad bytes raise InputError."""
    if not isinstance(path, (str, os.PathLike)) or not str(path):
        raise InputError(str(path), None, f"{what} path must be a non-empty file name")
    try:
        with open(path, "rb") as f:
            raw = f.read()
    except IsADirectoryError:
        raise InputError(path, None, f"{what} is a folder, not a file") from None
    except OSError as e:
        raise InputError(path, None, f"cannot read {what} ({e.strerror or type(e).__name__})") from None
    return decode(raw, path, what)


def decode(raw, source, what):
    """UTF-8 text of bytes; InputError naming the line and byte of the first bad one."""
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as e:
        line = raw.count(b"\n", 0, e.start) + 1
        raise InputError(source, f"line {line}", f"{what} is not UTF-8 text (byte 0x{raw[e.start]:02x} "
                                                 f"at offset {e.start})") from None


def parse_json(text, source):
    """Parsed JSON of text; malformed or absurdly nested JSON raises InputError (line, column)."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise InputError(source, f"line {e.lineno} column {e.colno}", f"malformed JSON ({e.msg})") from None
    except RecursionError:
        raise InputError(source, None, f"JSON nested deeper than {MAX_NESTING} levels") from None
    if _depth(data) > MAX_NESTING:
        raise InputError(source, None, f"JSON nested deeper than {MAX_NESTING} levels")
    return data


def read_json(path, what):
    """Parse a JSON file (see read_text and parse_json)."""
    return parse_json(read_text(path, what), path)


def _depth(data, limit=MAX_NESTING + 1):
    """Nesting depth of parsed JSON, counted without recursion, stopping past ``limit``."""
    stack, deepest = [(data, 1)], 0
    while stack:
        v, d = stack.pop()
        if isinstance(v, (list, dict)):
            deepest = max(deepest, d)
            if deepest > limit:
                return deepest
            stack.extend((c, d + 1) for c in (v.values() if isinstance(v, dict) else v))
    return deepest
