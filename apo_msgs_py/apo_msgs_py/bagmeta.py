"""A bag folder's metadata.yaml (rosbag2_bagfile_information, version <= 9), checked.

``read_metadata(folder)`` returns the ``rosbag2_bagfile_information`` mapping after checking
every field the bag tools use: non-UTF-8 bytes, YAML errors (one line: place and problem),
a version that is not an integer, storage other than mcap, file names that are not
relative names inside the folder, topic entries that are not mappings, counts that are not
integers, and QoS profiles (YAML text or a list) with unknown policies. ``parse_qos``
checks one topic's QoS (also used for the QoS an MCAP channel carries).
"""

import os

from apo_contacts.errors import InputError
from apo_contacts.inputs import values as v
from apo_contacts.inputs.files import read_text

METADATA = "metadata.yaml"
ROOT = "rosbag2_bagfile_information"
MAX_VERSION = 9
# rosbag2 writes policies as names (jazzy) or enum integers (older versions)
POLICIES = {
    "history": {0: "system_default", 1: "keep_last", 2: "keep_all", 3: "unknown"},
    "reliability": {0: "system_default", 1: "reliable", 2: "best_effort", 3: "unknown", 4: "best_available"},
    "durability": {0: "system_default", 1: "transient_local", 2: "volatile", 3: "unknown", 4: "best_available"},
    "liveliness": {0: "system_default", 1: "automatic", 3: "manual_by_topic", 4: "unknown", 5: "best_available"},
}


def read_metadata(folder):
    """The checked ``rosbag2_bagfile_information`` mapping of ``folder/metadata.yaml``."""
    path = os.path.join(folder, METADATA)
    doc = parse_yaml(read_text(path, METADATA), path, what=METADATA)
    v.mapping(doc, path, None, f"a mapping with {ROOT}")
    meta = v.mapping(doc.get(ROOT), path, ROOT, "a mapping (rosbag2 metadata)")
    version = v.integer(meta.get("version"), path, f"{ROOT}.version", 1)
    if version > MAX_VERSION:
        raise InputError(path, f"{ROOT}.version", f"version {version} is newer than {MAX_VERSION}")
    storage = meta.get("storage_identifier")
    if storage != "mcap":
        raise InputError(path, f"{ROOT}.storage_identifier", f"storage {v.show(storage)} is not supported (only mcap)")
    files = v.sequence(meta.get("relative_file_paths"), path, f"{ROOT}.relative_file_paths", 1)
    if len(files) != 1:
        raise InputError(path, f"{ROOT}.relative_file_paths", f"{len(files)} storage files; only single-file bags are supported")
    name = v.string(files[0], path, f"{ROOT}.relative_file_paths[0]")
    if os.path.isabs(name) or ".." in name.replace("\\", "/").split("/"):
        raise InputError(path, f"{ROOT}.relative_file_paths[0]", f"{name[:40]!r} is not a file inside the bag folder")
    for key in ("message_count",):
        if key in meta:
            v.integer(meta[key], path, f"{ROOT}.{key}", 0)
    for key, inner in (("duration", "nanoseconds"), ("starting_time", "nanoseconds_since_epoch")):
        if key in meta:
            v.integer(v.mapping(meta[key], path, f"{ROOT}.{key}").get(inner), path, f"{ROOT}.{key}.{inner}", 0)
    if "custom_data" in meta and meta["custom_data"] is not None:
        v.mapping(meta["custom_data"], path, f"{ROOT}.custom_data")
    if "ros_distro" in meta and meta["ros_distro"] is not None:
        v.string(meta["ros_distro"], path, f"{ROOT}.ros_distro", empty=True)
    rows = meta.get("topics_with_message_count") or []
    v.sequence(rows, path, f"{ROOT}.topics_with_message_count")
    for i, row in enumerate(rows):
        w = f"{ROOT}.topics_with_message_count[{i}]"
        v.mapping(row, path, w)
        tm = v.mapping(row.get("topic_metadata"), path, f"{w}.topic_metadata")
        v.string(tm.get("name"), path, f"{w}.topic_metadata.name")
        v.string(tm.get("type"), path, f"{w}.topic_metadata.type")
        v.integer(row.get("message_count", 0), path, f"{w}.message_count", 0)
        parse_qos(tm.get("offered_qos_profiles"), path, f"{w}.topic_metadata.offered_qos_profiles")
    return meta


def parse_qos(value, source, where):
    """List of QoS mappings of an ``offered_qos_profiles`` value (YAML text, a list, or nothing),
    with policy names normalised to rosbag2's lower-case strings."""
    if value is None or value == "":
        return []
    if isinstance(value, str):
        value = parse_yaml(value, source, where, what="QoS YAML") or []
    v.sequence(value, source, where, what="a list of QoS profiles")
    out = []
    for i, q in enumerate(value):
        w = f"{where}[{i}]"
        v.mapping(q, source, w, "a QoS profile mapping")
        q = dict(q)
        for key, names in POLICIES.items():
            if key not in q:
                continue
            p = q[key]
            if isinstance(p, int) and not isinstance(p, bool) and p in names:
                p = names[p]
            if not isinstance(p, str) or p.lower() not in names.values():
                raise InputError(source, f"{w}.{key}", f"unknown {key} policy {v.show(p)} "
                                                       f"(one of {', '.join(sorted(set(names.values())))})")
            q[key] = p.lower()
        if "depth" in q:
            q["depth"] = v.integer(q["depth"], source, f"{w}.depth", 0, 1 << 31)
        out.append(q)
    return out


def parse_yaml(text, source, where=None, what="YAML"):
    """Parsed YAML (safe loader); an error is shortened to one line: its place and problem."""
    import yaml

    try:
        return yaml.safe_load(text)
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        place = f"line {mark.line + 1} column {mark.column + 1}" if mark else None
        if where:
            place = f"{where}: {place}" if place else where
        problem = " ".join(str(e.problem or e.context or "malformed").split())
        raise InputError(source, place, f"malformed {what} ({problem})") from None
    except (yaml.YAMLError, RecursionError, ValueError, TypeError) as e:
        problem = " ".join(str(e).split())[:120] or type(e).__name__
        raise InputError(source, where, f"malformed {what} ({problem})") from None
