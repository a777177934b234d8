"""rosbag2 bag folders (metadata.yaml version 9 + one .mcap file, CDR messages).

- ``write_bag``: a complete bag in one go, written by ``rosbags`` (its v9 metadata, schemas and
  RIHS01 hashes), into a temporary folder renamed into place: never half-written.
- ``Recorder``: streaming and crash-safe, written with ``mcap`` without chunking and flushed
  after every message; metadata.yaml is rewritten atomically as it goes, so a killed
  recorder leaves a bag whose messages up to the kill can be read.
- ``BagReader``: reads with ``mcap``'s stream reader, so a truncated or corrupt file still
  yields every message before the damage (``damage`` then says what went wrong).

Messages stay rclpy CDR bytes end to end (ros2-wheels.md §5).
"""

import functools
import os
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from apo_contacts.errors import InputError
from apo_msgs_py import topics

ROS2_PROFILE = "ros2"
METADATA = "metadata.yaml"


class BagError(InputError):
    """A bag that cannot be read or written: names the bag and the problem."""

    def __init__(self, bag, problem, where=None):
        super().__init__(bag, where, problem)


# --- QoS and types ---------------------------------------------------------------------------

_TYPESTORE = None


def typestore():
    """The rosbags typestore of ROS 2 Jazzy (all common_interfaces types)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        from rosbags.typesys import Stores, get_typestore

        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


@functools.cache
def msgdef(type_name):
    """(concatenated ros2msg definition, RIHS01 hash) of a message type; KeyError if unknown."""
    ts = typestore()
    if type_name not in ts.fielddefs:
        raise KeyError(type_name)
    text, _ = ts.generate_msgdef(type_name, ros_version=2)
    return text, ts.hash_rihs01(type_name)


def qos_dict(profile_name, depth=None):
    """QoS of a registry profile as the v9 metadata dict (string enums, like rosbag2)."""
    q = topics.qos_profile(profile_name, depth)
    zero = {"sec": 0, "nsec": 0}
    return {"history": q.history.name.lower(), "depth": int(q.depth),
            "reliability": q.reliability.name.lower(), "durability": q.durability.name.lower(),
            "deadline": dict(zero), "lifespan": dict(zero), "liveliness": "automatic",
            "liveliness_lease_duration": dict(zero), "avoid_ros_namespace_conventions": False}


def topic_qos(topic_name):
    """The QoS dict the project's recorders offer on a topic: the registry's profile (stream
    for topics it does not know), offered reliable, as ``apo bag play`` replays it, so that
    ``ros2 bag play`` also serves readers that ask for reliable images."""
    t = topics.lookup(topic_name)
    return {**qos_dict(t.qos if t else topics.STREAM), "reliability": "reliable"}


def rosbags_qos(d):
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    return Qos(QosHistory[d["history"].upper()], int(d["depth"]), QosReliability[d["reliability"].upper()],
               QosDurability[d["durability"].upper()], QosTime(0, 0), QosTime(0, 0),
               QosLiveliness[d["liveliness"].upper()], QosTime(0, 0), bool(d["avoid_ros_namespace_conventions"]))


def rclpy_qos(d):
    """rclpy QoSProfile of a metadata QoS dict (what `apo bag play` offers)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy[d.get("history", "keep_last").upper()],
                      depth=max(1, int(d.get("depth", 10))),
                      reliability=ReliabilityPolicy[d.get("reliability", "reliable").upper()],
                      durability=DurabilityPolicy[d.get("durability", "volatile").upper()])


# --- writing ----------------------------------------------------------------------------------

def write_bag(path, records, custom_data=None, overwrite=False):
    """Write a complete bag folder with rosbags.

    records : iterable of (topic, type "pkg/msg/Name", log time [ns], CDR bytes), in time order.
    Topics get the registry's QoS. The folder appears only when complete.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer

    path = Path(path)
    if path.exists() and not overwrite:
        raise BagError(path, "exists already (not overwriting)")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", dir=path.parent))
    inner = tmp / path.name
    try:
        with Writer(inner, version=9, storage_plugin=StoragePlugin.MCAP) as w:
            for k, v in (custom_data or {}).items():
                w.set_custom_data(str(k), str(v))
            conns = {}
            for topic, type_name, t_ns, raw in records:
                if topic not in conns:
                    conns[topic] = w.add_connection(topic, type_name, typestore=typestore(),
                                                    offered_qos_profiles=[rosbags_qos(topic_qos(topic))])
                w.write(conns[topic], int(t_ns), raw)
        if path.exists():
            shutil.rmtree(path)
        os.replace(inner, path)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return path


def _metadata(file_name, topic_rows, start_ns, end_ns, custom_data):
    """v9 metadata dict (same layout as rosbags and rosbag2 write)."""
    count = sum(r["message_count"] for r in topic_rows)
    start = start_ns if count else 0
    dur = (end_ns - start_ns) if count else 0
    return {"rosbag2_bagfile_information": {
        "version": 9, "storage_identifier": "mcap",
        "duration": {"nanoseconds": dur}, "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": count, "topics_with_message_count": topic_rows,
        "compression_format": "", "compression_mode": "", "relative_file_paths": [file_name],
        "files": [{"path": file_name, "starting_time": {"nanoseconds_since_epoch": start},
                   "duration": {"nanoseconds": dur}, "message_count": count}],
        "custom_data": dict(custom_data), "ros_distro": "jazzy"}}


def _atomic_write_text(path, text):
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, path)


@dataclass
class _RecTopic:
    name: str
    type: str
    qos: dict
    channel: int
    count: int = 0


class Recorder:
    """Streaming, crash-safe bag writer (``mcap`` unchunked, flushed per message)."""

    METADATA_PERIOD_S = 0.5

    def __init__(self, path, custom_data=None):
        from mcap.writer import CompressionType, Writer

        self.path = Path(path)
        if self.path.exists():
            raise BagError(self.path, "exists already (not overwriting)")
        self.path.mkdir(parents=True)
        self.file_name = f"{self.path.name}_0.mcap"
        self._f = open(self.path / self.file_name, "wb")
        self._w = Writer(self._f, use_chunking=False, compression=CompressionType.NONE)
        self._w.start(profile=ROS2_PROFILE, library="apo_msgs_py")
        self.custom_data = dict(custom_data or {})
        self.topics = {}
        self._schemas = {}
        self.start_ns, self.end_ns = None, None
        self._last_meta = 0.0
        self._write_metadata()

    def add_topic(self, name, type_name, qos=None):
        """Register a topic (type "pkg/msg/Name"; qos dict, default from the registry)."""
        if name in self.topics:
            return
        text, rihs = msgdef(type_name)
        if type_name not in self._schemas:
            self._schemas[type_name] = self._w.register_schema(type_name, "ros2msg", text.encode())
        qos = qos or topic_qos(name)
        meta = {"offered_qos_profiles": yaml.safe_dump([qos], sort_keys=True), "topic_type_hash": rihs}
        cid = self._w.register_channel(name, "cdr", self._schemas[type_name], meta)
        self.topics[name] = _RecTopic(name, type_name, qos, cid)
        self._f.flush()
        self._write_metadata()

    def write(self, name, t_ns, raw):
        """Append one message (log time ``t_ns``) and flush it to the file."""
        topic = self.topics[name]
        self._w.add_message(topic.channel, log_time=int(t_ns), data=bytes(raw), publish_time=int(t_ns),
                            sequence=topic.count)
        self._f.flush()
        topic.count += 1
        self.start_ns = t_ns if self.start_ns is None else min(self.start_ns, t_ns)
        self.end_ns = t_ns if self.end_ns is None else max(self.end_ns, t_ns)
        if time.monotonic() - self._last_meta > self.METADATA_PERIOD_S:
            self._write_metadata()

    @property
    def message_count(self):
        return sum(t.count for t in self.topics.values())

    def _write_metadata(self):
        rows = [{"topic_metadata": {"name": t.name, "type": t.type, "serialization_format": "cdr",
                                    "offered_qos_profiles": [t.qos], "type_description_hash": msgdef(t.type)[1]},
                 "message_count": t.count} for t in self.topics.values()]
        meta = _metadata(self.file_name, rows, self.start_ns or 0, self.end_ns or 0, self.custom_data)
        _atomic_write_text(self.path / METADATA, yaml.safe_dump(meta, sort_keys=True))
        self._last_meta = time.monotonic()

    def close(self):
        """Write the MCAP summary and the final metadata.yaml."""
        if self._f.closed:
            return
        self._w.finish()
        self._f.close()
        self._write_metadata()


# --- reading ----------------------------------------------------------------------------------

@dataclass
class TopicInfo:
    name: str
    type: str
    count: int = 0
    qos: list = field(default_factory=list)
    rihs01: str = ""


def find_mcap(path):
    """(bag folder, .mcap file) of a bag folder or a bare .mcap file."""
    path = Path(path)
    if path.is_file():
        if path.suffix != ".mcap":
            raise BagError(path, "not a bag folder or .mcap file")
        return path.parent, path, None
    if not path.is_dir():
        raise BagError(path, "no such bag folder")
    if (path / METADATA).exists():
        from apo_msgs_py.bagmeta import read_metadata

        try:
            meta = read_metadata(path)  # checked: one line naming the field
        except InputError as e:
            raise BagError(path, f"{METADATA} is not rosbag2 metadata: {e.where + ': ' if e.where else ''}{e.problem}") from None
        return path, path / meta["relative_file_paths"][0], meta
    mcaps = sorted(path.glob("*.mcap"))
    if len(mcaps) != 1:
        raise BagError(path, f"not a bag folder (no {METADATA} and {len(mcaps)} .mcap files)")
    return path, mcaps[0], None


class BagReader:
    """Reads a rosbag2 MCAP bag, tolerating damage: ``messages()`` stops at the first bad record
    and sets ``damage``; ``info()`` scans the file once."""

    def __init__(self, path):
        self.path = Path(path)
        self.folder, self.mcap_path, self.metadata = find_mcap(self.path)
        if not self.mcap_path.is_file():
            raise BagError(self.path, f"storage file {self.mcap_path.name} is missing")
        self.damage = None
        self.topics = {}
        self._qos = {}
        from apo_msgs_py.bagmeta import parse_qos

        for row in (self.metadata or {}).get("topics_with_message_count", []) or []:
            tm = row["topic_metadata"]
            self._qos[tm["name"]] = parse_qos(tm.get("offered_qos_profiles"), self.folder / METADATA, tm["name"])

    def messages(self, topic_names=None):
        """Yield (topic, type, log time [ns], CDR bytes) in file order, optionally of some topics."""
        from mcap.records import Channel, Message, Schema

        schemas, channels = {}, {}
        self.damage = None
        wanted = set(topic_names) if topic_names else None
        try:
            with open(self.mcap_path, "rb") as f:
                for rec in _records(f, self):
                    if isinstance(rec, Schema):
                        schemas[rec.id] = rec
                    elif isinstance(rec, Channel):
                        channels[rec.id] = rec
                        self._channel_topic(rec, schemas)
                    elif isinstance(rec, Message):
                        ch = channels.get(rec.channel_id)
                        if ch is None:
                            raise BagError(self.path, f"message on unknown channel {rec.channel_id}")
                        if wanted is None or ch.topic in wanted:
                            yield ch.topic, self.topics[ch.topic].type, rec.log_time, rec.data
        except InputError:  # a checked field (BagError, metadata/QoS errors): not damage
            raise
        except Exception as e:  # the mcap reader raises struct/zstd/EOF errors on damaged bytes
            self.damage = self.damage or _describe(e)

    def _channel_topic(self, ch, schemas):
        schema = schemas.get(ch.schema_id)
        if ch.message_encoding != "cdr":
            raise BagError(self.path, f"topic {ch.topic}: encoding {ch.message_encoding!r} is not cdr")
        if schema is None or not schema.name:
            raise BagError(self.path, f"topic {ch.topic}: no schema")
        type_name = schema.name
        if ch.topic not in self.topics:
            qos = self._qos.get(ch.topic)
            if qos is None and "offered_qos_profiles" in ch.metadata:
                from apo_msgs_py.bagmeta import parse_qos

                qos = parse_qos(ch.metadata["offered_qos_profiles"], self.mcap_path, f"channel {ch.topic}")
            self.topics[ch.topic] = TopicInfo(ch.topic, type_name, 0, qos or [],
                                              ch.metadata.get("topic_type_hash", ""))

    def info(self):
        """dict of what is in the bag (scanning all of it): topics with counts, start/end [ns], damage."""
        start = end = None
        n = 0
        for t in self.topics.values():
            t.count = 0
        for topic, _, t_ns, _ in self.messages():
            self.topics[topic].count += 1
            n += 1
            start = t_ns if start is None else min(start, t_ns)
            end = t_ns if end is None else max(end, t_ns)
        complete = self.damage is None
        return {"path": self.folder, "file": self.mcap_path, "size": self.mcap_path.stat().st_size,
                "count": n, "start_ns": start or 0, "end_ns": end or 0, "topics": list(self.topics.values()),
                "damage": self.damage, "complete": complete, "metadata": self.metadata}


def _records(f, reader):
    """MCAP records of an open file up to the footer or the damage. The records of an
    uncompressed chunk cut short are still yielded (salvage), and ``reader.damage`` is set."""
    from mcap.records import Chunk, Footer
    from mcap.stream_reader import StreamReader, breakup_chunk

    stream = StreamReader(f, emit_chunks=True, record_size_limit=1 << 30)
    it = iter(stream.records)
    while True:
        start = f.tell()
        try:
            rec = next(it)
        except StopIteration:
            return
        except Exception as e:
            reader.damage = _describe(e)
            yield from _salvage_chunk(f, start)
            return
        if isinstance(rec, Chunk):
            yield from breakup_chunk(rec, validate_crc=True)
        elif isinstance(rec, Footer):
            return
        else:
            yield rec


def _salvage_chunk(f, start):
    """Complete records inside a truncated, uncompressed chunk starting at file offset ``start``."""
    import io
    import struct

    from mcap.opcode import Opcode
    from mcap.stream_reader import StreamReader

    f.seek(start)
    data = f.read()
    if len(data) < 45 or data[0] != Opcode.CHUNK:
        return
    comp_len = struct.unpack_from("<I", data, 37)[0]
    body = 41 + comp_len + 8
    if comp_len != 0 or len(data) < body:
        return
    try:
        yield from StreamReader(io.BytesIO(data[body:]), skip_magic=True).records
    except Exception:
        return


def _describe(e):
    name = type(e).__name__
    if name == "EndOfFile" or isinstance(e, EOFError):
        return "truncated MCAP (file ends inside a record; recorder killed or copy cut short?)"
    if name == "InvalidMagic":
        return "not an MCAP file (bad magic)"
    return f"corrupt MCAP ({name}: {str(e) or name})"


def read_bag(path, topic_names=None, strict=True):
    """All messages of a bag as a list of (topic, type, t_ns, bytes); BagError on damage if strict."""
    reader = BagReader(path)
    out = list(reader.messages(topic_names))
    if strict and reader.damage:
        raise BagError(path, reader.damage)
    if topic_names:
        missing = sorted(set(topic_names) - set(reader.topics))
        if missing:
            raise BagError(path, f"no topic {', '.join(missing)} in the bag")
    return out
