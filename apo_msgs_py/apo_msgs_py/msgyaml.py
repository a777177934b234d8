"""Messages as ``ros2 topic echo`` prints them: YAML blocks and CSV lines (the formats of
rosidl_runtime_py's ``message_to_yaml`` / ``message_to_csv``, which is not on PyPI).

Fields in declaration order; ``byte`` values as one-character strings (``"\\0"``); arrays and
strings longer than ``truncate`` cut with a trailing ``...``; ``no_arr`` replaces an array by
``<sequence type: T, length: N>`` / ``<array type: T[N]>``, ``no_str`` a string by
``<string length: <N>>``. PyYAML's default dumper, so floats print as ros2 prints them.
"""

import array
import sys

import yaml

TRUNCATE = 128
_SEQ = (list, tuple, array.array)


def _is_seq(value):
    return isinstance(value, _SEQ) or type(value).__name__ == "ndarray"


def _type_name(t):
    from rosidl_parser import definition as d

    if isinstance(t, d.BasicType):
        return t.typename
    if isinstance(t, d.AbstractWString):
        return "wstring"
    if isinstance(t, d.AbstractString):
        return "string"
    if isinstance(t, d.NamespacedType):
        return "/".join(t.namespaced_name())
    if isinstance(t, d.NamedType):
        return t.name
    return "unknown"


def array_summary(value, field_type):
    """What ros2 prints for an array field under ``--no-arr``."""
    from rosidl_parser import definition as d

    name = _type_name(field_type.value_type)
    if isinstance(field_type, d.Array):
        return f"<array type: {name}[{field_type.size}]>"
    if isinstance(field_type, d.BoundedSequence):
        return f"<sequence type: {name}[{field_type.maximum_size}], length: {len(value)}>"
    if isinstance(field_type, d.UnboundedSequence):
        return f"<sequence type: {name}, length: {len(value)}>"
    return "unknown"


def _fields(msg):
    return zip(msg.get_fields_and_field_types(), msg.SLOT_TYPES, strict=True)


def to_plain(msg, truncate=TRUNCATE, no_arr=False, no_str=False):
    """A message as a dict (field order kept) of plain Python values, as ros2 echo shows them."""
    return {name: _value(getattr(msg, name), ftype, truncate, no_arr, no_str) for name, ftype in _fields(msg)}


def _value(v, ftype, truncate, no_arr, no_str):
    cut = truncate is not None and hasattr(v, "__len__") and len(v) > truncate
    if isinstance(v, bytes):  # a `byte` field
        return "".join(map(chr, v[:truncate] if cut else v)) + ("..." if cut else "")
    if isinstance(v, str):
        if no_str:
            return f"<string length: <{len(v)}>>"
        return v[:truncate] + "..." if truncate is not None and len(v) > truncate else v
    if _is_seq(v):
        if no_arr and ftype is not None:
            return array_summary(v, ftype)
        items = [_value(x, None, truncate, no_arr, no_str) for x in (v[:truncate] if cut else v)]
        return items + ["..."] if cut else items
    if hasattr(v, "get_fields_and_field_types"):
        return to_plain(v, truncate, no_arr, no_str)
    if hasattr(v, "item"):  # numpy scalar of a fixed-size array
        return v.item()
    return v


class _Dumper(yaml.Dumper):
    """PyYAML's default dumper; dicts keep their (field) order."""


_Dumper.add_representer(dict, lambda dumper, data: dumper.represent_mapping(
    "tag:yaml.org,2002:map", data.items()))


def to_yaml(msg, truncate=TRUNCATE, no_arr=False, no_str=False, flow_style=False):
    """The echo block of one message, ending in a newline (without the ``---`` separator)."""
    return yaml.dump(to_plain(msg, truncate, no_arr, no_str), Dumper=_Dumper, allow_unicode=True,
                     width=sys.maxsize, default_flow_style=flow_style)


def to_csv(msg, truncate=TRUNCATE, no_arr=False, no_str=False):
    """The ``ros2 topic echo --csv`` line of a message: every leaf value, comma-separated."""
    return ",".join(_csv(getattr(msg, name), ftype, truncate, no_arr, no_str) for name, ftype in _fields(msg))


def _csv(v, ftype, truncate, no_arr, no_str):
    if _is_seq(v):
        if no_arr and ftype is not None:
            return array_summary(v, ftype)
        out = []
        for i, x in enumerate(v):
            if truncate is not None and i >= truncate:
                out.append("...")
                break
            out.append(_csv(x, None, truncate, no_arr, no_str))
        return ",".join(out)
    if isinstance(v, (bytes, str)):
        if no_str and isinstance(v, str):
            return f"<string length: <{len(v)}>>"
        if truncate is not None and len(v) > truncate:
            v = v[:truncate] + (b"..." if isinstance(v, bytes) else "...")
        return str(v)
    if hasattr(v, "get_fields_and_field_types"):
        return to_csv(v, truncate, no_arr, no_str)
    return str(v)
