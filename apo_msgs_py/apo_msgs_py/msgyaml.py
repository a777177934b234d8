"""Messages as the YAML ``ros2 topic echo`` prints (rosidl_runtime_py is not on PyPI).

Walks ``get_fields_and_field_types()``; long strings and arrays are cut at ``truncate``
elements with a trailing ``...`` like ros2's default of 128 (None: full length).
"""

import array

import yaml

TRUNCATE = 128


def to_plain(msg, truncate=TRUNCATE):
    """Nested dicts/lists of a message, field order kept."""
    if hasattr(msg, "get_fields_and_field_types"):
        return {name: to_plain(getattr(msg, name), truncate) for name in msg.get_fields_and_field_types()}
    if isinstance(msg, bytes):  # `byte` fields and byte arrays
        return _cut([b for b in msg], truncate) if len(msg) != 1 else msg[0]
    if isinstance(msg, (list, tuple, array.array)) or type(msg).__name__ == "ndarray":
        return _cut([to_plain(v, truncate) for v in (msg.tolist() if hasattr(msg, "tolist") else msg)], truncate)
    if isinstance(msg, str):
        return msg if truncate is None or len(msg) <= truncate else msg[:truncate] + "..."
    if hasattr(msg, "item"):  # numpy scalar
        return msg.item()
    return msg


def _cut(items, truncate):
    if truncate is not None and len(items) > truncate:
        return items[:truncate] + ["..."]
    return items


class _Dumper(yaml.SafeDumper):
    pass


def _float(dumper, value):
    text = repr(value) if value == value and value not in (float("inf"), float("-inf")) else (
        ".nan" if value != value else (".inf" if value > 0 else "-.inf"))
    return dumper.represent_scalar("tag:yaml.org,2002:float", text)


_Dumper.add_representer(float, _float)


def to_yaml(msg, truncate=TRUNCATE):
    """The echo block of one message (without the ``---`` separator)."""
    return yaml.dump(to_plain(msg, truncate), Dumper=_Dumper, sort_keys=False, allow_unicode=True,
                     default_flow_style=False, width=1 << 30).rstrip("\n")
