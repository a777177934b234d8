"""Typed field checks shared by every input kind: each raises InputError(source, where, problem)."""

import math

from apo_contacts.errors import InputError

MAX_COORD_M = 1e3  # a coordinate beyond a kilometre is not a bench-top assembly (and overflows squares)


def is_number(v):
    """A real, finite JSON number (bool is not a number here)."""
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def number(v, source, where, lo=None, hi=None, positive=False, what="a finite number"):
    """float(v) if it is a finite number in [lo, hi] (and > 0 with ``positive``), else InputError."""
    if not is_number(v):
        raise InputError(source, where, f"must be {what} (found {show(v)})")
    x = float(v)
    if positive and not x > 0:
        raise InputError(source, where, f"must be positive (found {show(v)})")
    if (lo is not None and x < lo) or (hi is not None and x > hi):
        raise InputError(source, where, f"must be in [{_g(lo)}, {_g(hi)}] (found {show(v)})")
    return x


def coordinate(v, source, where):
    """A position coordinate in metres within +-MAX_COORD_M."""
    return number(v, source, where, -MAX_COORD_M, MAX_COORD_M, what="a finite number of metres")


def integer(v, source, where, lo=None, hi=None):
    """int(v) if v is a JSON integer in [lo, hi], else InputError."""
    if not isinstance(v, int) or isinstance(v, bool):
        raise InputError(source, where, f"must be an integer (found {show(v)})")
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise InputError(source, where, f"must be an integer in [{_g(lo)}, {_g(hi)}] (found {v})")
    return v


def string(v, source, where, empty=False):
    """v if it is a (non-empty) string, else InputError."""
    if not isinstance(v, str) or (not empty and not v):
        raise InputError(source, where, f"must be a {'' if empty else 'non-empty '}string (found {show(v)})")
    return v


def mapping(v, source, where, what="an object"):
    """v if it is a dict, else InputError."""
    if not isinstance(v, dict):
        raise InputError(source, where, f"must be {what} (found {show(v)})")
    return v


def sequence(v, source, where, min_len=0, what="a list"):
    """v if it is a list of at least min_len items, else InputError."""
    if not isinstance(v, list):
        raise InputError(source, where, f"must be {what} (found {show(v)})")
    if len(v) < min_len:
        raise InputError(source, where, f"must be {what} of at least {min_len} items (found {len(v)})")
    return v


def _g(v):
    return "..." if v is None else f"{v:g}"


def show(v):
    """A short description of a bad value for a message (never the whole of a big one)."""
    if v is None:
        return "nothing"
    if isinstance(v, bool):
        return f"{str(v).lower()}"
    if isinstance(v, (int, float)):
        return f"{v!r}" if len(repr(v)) <= 24 else f"{type(v).__name__}"
    if isinstance(v, str):
        return repr(v) if len(v) <= 24 else repr(v[:21] + "...")
    if isinstance(v, dict):
        return "an object"
    if isinstance(v, list):
        return f"a list of {len(v)}"
    return type(v).__name__
