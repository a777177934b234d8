"""rosbag2 bag folders (metadata.yaml version 9 + one .mcap file, CDR messages).

- ``Recorder``: streaming and crash-safe, as rosbag2's MCAP storage writes (chunked, indexed,
  ``rosbag2`` metadata record, fully qualified topic names, ros_distro jazzy); chunks are closed
  by size or age and metadata.yaml is rewritten atomically as it goes, so a killed recorder
  loses only its chunk in progress; ``reindex`` completes what it left.
- ``write_bag``: a complete bag in one go (the Recorder's format) into a temporary folder
  renamed into place: never half-written.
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


def qualified(name):
    """A fully qualified topic name, as rosbag2 stores every topic (``scene`` -> ``/scene``)."""
    return "/" + name.lstrip("/")


_ZERO = {"sec": 0, "nsec": 0}
_INFINITE = {"sec": 9223372036, "nsec": 854775807}  # RMW_DURATION_INFINITE as rosbag2 writes it


def qos_dict(profile_name, depth=None):
    """QoS of a registry profile as the v9 metadata dict (string enums, like rosbag2)."""
    return rclpy_qos_dict(topics.qos_profile(profile_name, depth))


def _duration(d):
    ns = int(d.nanoseconds)
    return dict(_INFINITE) if ns >= 9223372036854775807 else {"sec": ns // 10**9, "nsec": ns % 10**9}


def rclpy_qos_dict(q):
    """An rclpy QoSProfile (ours, or a publisher's offered QoS from the graph) as rosbag2's v9
    metadata dict, keys in rosbag2's order."""
    return {"history": q.history.name.lower(), "depth": int(q.depth),
            "reliability": q.reliability.name.lower(), "durability": q.durability.name.lower(),
            "deadline": _duration(q.deadline), "lifespan": _duration(q.lifespan),
            "liveliness": q.liveliness.name.lower(), "liveliness_lease_duration": _duration(q.liveliness_lease_duration),
            "avoid_ros_namespace_conventions": bool(q.avoid_ros_namespace_conventions)}


def topic_qos(topic_name):
    """The QoS dict the project's bag writers store for a topic: the registry's profile (stream
    for topics it does not know), offered reliable, as ``apo bag play`` replays it, so that
    ``ros2 bag play`` also serves readers that ask for reliable images."""
    t = topics.lookup(topic_name)
    return {**qos_dict(t.qos if t else topics.STREAM), "reliability": "reliable"}


def rclpy_qos(d):
    """rclpy QoSProfile of a metadata QoS dict (what ``apo bag play`` offers). A publisher's
    offered QoS seen on the graph says history ``unknown``, depth 0: keep last 10 then."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    history = d.get("history", "keep_last").upper()
    if history not in ("KEEP_LAST", "KEEP_ALL"):
        history = "KEEP_LAST"
    depth = int(d.get("depth", 10)) or 10

    def pick(enum, key, default):
        value = str(d.get(key, default)).upper()
        return enum[value] if value in enum.__members__ and value not in ("UNKNOWN", "BEST_AVAILABLE") \
            else enum[default.upper()]

    return QoSProfile(history=HistoryPolicy[history], depth=max(1, depth),
                      reliability=pick(ReliabilityPolicy, "reliability", "reliable"),
                      durability=pick(DurabilityPolicy, "durability", "volatile"))


# --- writing ----------------------------------------------------------------------------------

def _metadata(file_name, topic_rows, start_ns, end_ns, custom_data):
    """v9 metadata dict (same layout as rosbag2 writes). MCAP chunk compression is the storage's
    own, so compression_format/mode stay empty (they name rosbag2's file/message compression)."""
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
    os.fchmod(fd, 0o644)  # mkstemp's 0600 would make a bag unreadable to other users
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, path)


@dataclass
class _RecTopic:
    name: str
    type: str
    qos: list
    channel: int
    count: int = 0


class Recorder:
    """Streaming bag writer, as rosbag2's MCAP storage writes: chunked MCAP (message indexes,
    summary, and a ``rosbag2`` metadata record with the serialized metadata at the end),
    metadata.yaml beside it.

    Crash-safe: a chunk is closed and flushed to the file when it reaches ``chunk_bytes``
    (rosbag2's default 768 KiB) or ``chunk_age_s`` after its first message, and metadata.yaml is
    rewritten atomically at least every ``METADATA_PERIOD_S``; a killed recorder loses only the
    chunk in progress, and ``reindex`` makes what it left a complete bag again.
    compression: "" or "zstd" (chunk compression).
    """

    METADATA_PERIOD_S = 0.5
    CHUNK_BYTES = 768 * 1024
    CHUNK_AGE_S = 1.0

    def __init__(self, path, custom_data=None, compression="", chunk_bytes=CHUNK_BYTES, chunk_age_s=CHUNK_AGE_S,
                 file_name=None):
        from mcap.writer import CompressionType, Writer

        self.path = Path(path)
        if self.path.exists():
            raise BagError(self.path, "exists already (not overwriting)")
        self.path.mkdir(parents=True)
        self.file_name = file_name or f"{self.path.name}_0.mcap"
        self.compression = compression
        self.chunk_bytes, self.chunk_age_s = chunk_bytes, chunk_age_s
        self._f = open(self.path / self.file_name, "wb")
        kind = CompressionType.ZSTD if compression == "zstd" else CompressionType.NONE
        # chunks are closed here (size or age), never by the writer itself
        self._w = Writer(self._f, chunk_size=1 << 62, compression=kind, use_chunking=True)
        self._w.start(profile=ROS2_PROFILE, library="apo_msgs_py")
        self._f.flush()
        self.custom_data = dict(custom_data or {})
        self.topics = {}
        self._schemas = {}
        self.start_ns, self.end_ns = None, None
        self._chunk_fill, self._chunk_t0 = 0, None
        self._on_disk = ({}, None, None)
        self._last_meta = 0.0
        self._write_metadata()

    def add_topic(self, name, type_name, qos=None):
        """Register a topic (type "pkg/msg/Name"; qos: the offered QoS dicts, one per publisher,
        default the registry's); the name is stored fully qualified."""
        name = qualified(name)
        if name in self.topics:
            return
        text, rihs = msgdef(type_name)
        if type_name not in self._schemas:
            self._schemas[type_name] = self._w.register_schema(type_name, "ros2msg", text.encode())
        qos = qos or [topic_qos(name)]
        meta = {"offered_qos_profiles": yaml.safe_dump(qos, sort_keys=False), "topic_type_hash": rihs}
        cid = self._w.register_channel(name, "cdr", self._schemas[type_name], meta)
        self.topics[name] = _RecTopic(name, type_name, qos, cid)
        self._write_metadata()

    def write(self, name, t_ns, raw):
        """Append one message (log time ``t_ns``) to the chunk in progress."""
        topic = self.topics[qualified(name)]
        self._w.add_message(topic.channel, log_time=int(t_ns), data=bytes(raw), publish_time=int(t_ns),
                            sequence=topic.count)
        topic.count += 1
        self.start_ns = t_ns if self.start_ns is None else min(self.start_ns, t_ns)
        self.end_ns = t_ns if self.end_ns is None else max(self.end_ns, t_ns)
        now = time.monotonic()
        self._chunk_fill += len(raw) + 31  # message record overhead
        self._chunk_t0 = now if self._chunk_t0 is None else self._chunk_t0
        self.tick(now)

    def tick(self, now=None):
        """Close the chunk in progress if it is full or old enough; refresh metadata.yaml.
        A recorder calls this also while no message comes, so a chunk never waits long."""
        now = time.monotonic() if now is None else now
        if self._chunk_t0 is not None and (self._chunk_fill >= self.chunk_bytes or now - self._chunk_t0 >= self.chunk_age_s):
            self._flush_chunk()
            self._write_metadata()
        elif now - self._last_meta > self.METADATA_PERIOD_S:
            self._write_metadata()

    @property
    def message_count(self):
        return sum(t.count for t in self.topics.values())

    def _flush_chunk(self):
        """Finish the chunk in progress (and its message indexes) and flush the file; from now on
        metadata.yaml counts its messages."""
        self._w.flush()
        self._chunk_fill, self._chunk_t0 = 0, None
        self._on_disk = ({t.name: t.count for t in self.topics.values()}, self.start_ns, self.end_ns)

    def metadata(self):
        """The v9 metadata of what is on disk (messages of the chunk in progress are not)."""
        counts, start, end = self._on_disk
        rows = [{"topic_metadata": {"name": t.name, "type": t.type, "serialization_format": "cdr",
                                    "offered_qos_profiles": t.qos, "type_description_hash": msgdef(t.type)[1]},
                 "message_count": counts.get(t.name, 0)} for t in self.topics.values()]
        return _metadata(self.file_name, rows, start or 0, end or 0, self.custom_data)

    def _write_metadata(self):
        _atomic_write_text(self.path / METADATA, yaml.safe_dump(self.metadata(), sort_keys=False))
        self._last_meta = time.monotonic()

    def close(self):
        """Write the last chunk, the ``rosbag2`` metadata record, the MCAP summary and the final
        metadata.yaml."""
        if self._f.closed:
            return
        self._flush_chunk()
        inner = self.metadata()["rosbag2_bagfile_information"]
        self._w.add_metadata("rosbag2", {"serialized_metadata": yaml.safe_dump(inner, sort_keys=False)})
        self._w.finish()
        self._f.close()
        self._write_metadata()


def write_bag(path, records, custom_data=None, overwrite=False, compression=""):
    """Write a complete bag folder in one go (the Recorder's format), into a temporary folder
    renamed into place: never half-written.

    records : iterable of (topic, type "pkg/msg/Name", log time [ns], CDR bytes), in time order.
    Topics are stored fully qualified, with the registry's QoS.
    """
    path = Path(path)
    if path.exists() and not overwrite:
        raise BagError(path, "exists already (not overwriting)")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", dir=path.parent))
    try:
        rec = Recorder(tmp / path.name, custom_data, compression=compression, chunk_age_s=float("inf"))
        for topic, type_name, t_ns, raw in records:
            rec.add_topic(topic, type_name)
            rec.write(topic, t_ns, raw)
        rec.close()
        if path.exists():
            shutil.rmtree(path)
        os.replace(tmp / path.name, path)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return path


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
            tm = row.get("topic_metadata", {})
            name = str(tm.get("name"))
            self._qos[qualified(name)] = parse_qos(tm.get("offered_qos_profiles"), self.folder / METADATA, name)

    def messages(self, topic_names=None):
        """Yield (topic, type, log time [ns], CDR bytes) in file order, optionally of some topics."""
        from mcap.records import Channel, Message, Schema

        schemas, channels = {}, {}
        self.damage = None
        wanted = {qualified(t) for t in topic_names} if topic_names else None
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
                        name = qualified(ch.topic)
                        if wanted is None or name in wanted:
                            yield name, self.topics[name].type, rec.log_time, rec.data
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
        type_name, name = schema.name, qualified(ch.topic)
        if name not in self.topics:
            qos = self._qos.get(name)
            if qos is None and "offered_qos_profiles" in ch.metadata:
                from apo_msgs_py.bagmeta import parse_qos

                qos = parse_qos(ch.metadata["offered_qos_profiles"], self.mcap_path, f"channel {ch.topic}")
            self.topics[name] = TopicInfo(name, type_name, 0, qos or [], ch.metadata.get("topic_type_hash", ""))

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
                "bag_size": folder_size(self.folder) if self.path.is_dir() else self.mcap_path.stat().st_size,
                "count": n, "start_ns": start or 0, "end_ns": end or 0, "topics": list(self.topics.values()),
                "damage": self.damage, "complete": complete, "metadata": self.metadata}


def folder_size(folder):
    """Bytes of the regular files in a bag folder (what ``ros2 bag info`` calls the bag size)."""
    return sum(p.stat().st_size for p in Path(folder).iterdir() if p.is_file())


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


def reindex(path):
    """Make a bag whose recorder died complete again, like ``ros2 bag reindex``: metadata.yaml
    from what the storage file holds, and an MCAP file cut short (no summary: rosbags and
    indexed readers refuse it) rewritten with every complete message, its chunk indexes and
    summary. Returns (messages kept, the damage found or None)."""
    path = Path(path)
    folder, mcap_path, meta = find_mcap(path)
    reader = BagReader(folder)
    custom = (meta or {}).get("custom_data") or {}
    tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.reindex.", dir=folder))
    try:
        compression = _chunk_compression(mcap_path)
        rec = Recorder(tmp / "bag", custom, compression=compression, chunk_age_s=float("inf"),
                       file_name=mcap_path.name)
        n = 0
        for topic, type_name, t_ns, raw in reader.messages():
            if topic not in rec.topics:
                rec.add_topic(topic, type_name, reader.topics[topic].qos or None)
            rec.write(topic, t_ns, raw)
            n += 1
        for t in reader.topics.values():  # topics without messages stay listed
            rec.add_topic(t.name, t.type, t.qos or None)
        rec.close()
        os.replace(tmp / "bag" / mcap_path.name, mcap_path)
        os.replace(tmp / "bag" / METADATA, folder / METADATA)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return n, reader.damage


def _chunk_compression(mcap_path):
    """The compression of the first chunk of an MCAP file ("" when none or no chunk)."""
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader

    try:
        with open(mcap_path, "rb") as f:
            for rec in StreamReader(f, emit_chunks=True).records:
                if isinstance(rec, Chunk):
                    return rec.compression
    except Exception:  # noqa: BLE001 - damaged before any chunk: write uncompressed
        pass
    return ""


def read_bag(path, topic_names=None, strict=True):
    """All messages of a bag as a list of (topic, type, t_ns, bytes); BagError on damage if strict."""
    reader = BagReader(path)
    out = list(reader.messages(topic_names))
    if strict and reader.damage:
        raise BagError(path, reader.damage)
    if topic_names:
        missing = sorted({qualified(t) for t in topic_names} - set(reader.topics))
        if missing:
            raise BagError(path, f"no topic {', '.join(missing)} in the bag")
    return out
