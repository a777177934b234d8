"""Is an MCAP file whole? Its structure and CRCs, checked record by record (no rclpy).

The stream reader that reads a bag stops quietly at a cut and cannot see changed bytes in
an unchunked file (a message has no CRC of its own). ``check_mcap`` walks the file as the
MCAP specification lays it out (magic, records of opcode + length, data end, summary,
footer, magic) and verifies every CRC the writer stored: each chunk's (over its
decompressed records), the data section's (in DataEnd) and the summary's (in the Footer).
Writers may store no CRCs (rosbags stores zeros), so the structure is cross-checked too:
every opcode known, every message on a channel defined before it with a log time inside
its chunk's stated range, every message index entry pointing at a message of that time,
every chunk index matching its chunk, the statistics' count and time range matching the
messages. It reports what is damaged and how much was read before it.
"""

import mmap
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path

MAGIC = b"\x89MCAP0\r\n"
OP_FOOTER, OP_CHANNEL, OP_MESSAGE, OP_CHUNK, OP_DATA_END, OP_STATISTICS = 0x02, 0x04, 0x05, 0x06, 0x0F, 0x0B
OP_MESSAGE_INDEX, OP_CHUNK_INDEX = 0x07, 0x08
KNOWN_OPS = set(range(0x01, 0x10))
RECORD_HEAD = 9  # opcode (1) + content length (8)


@dataclass
class BagCheck:
    """Result of check_mcap: ``whole`` when nothing is wrong; ``problems`` (one phrase each),
    ``messages`` counted in intact records before the first problem, ``size`` in bytes."""

    path: Path
    size: int = 0
    messages: int = 0
    chunks: int = 0
    problems: list = field(default_factory=list)
    verified: list = field(default_factory=list)  # which CRCs were present and checked

    @property
    def whole(self):
        return not self.problems

    def summary(self):
        """One line: what is damaged and what was read."""
        if self.whole:
            return f"whole ({', '.join(self.verified) or 'no CRCs stored'}; {self.messages} messages)"
        return f"damaged: {'; '.join(self.problems)}; {self.messages} messages read before the damage"


def check_mcap(path):
    """BagCheck of the .mcap file at ``path`` (a file that cannot be opened is one problem)."""
    path = Path(path)
    res = BagCheck(path)
    try:
        with open(path, "rb") as f:
            res.size = f.seek(0, 2)
            if res.size == 0:
                res.problems.append("empty file")
                return res
            with mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as buf:
                _walk(buf, res)
    except OSError as e:
        res.problems.append(f"cannot read ({e.strerror or type(e).__name__})")
    return res


class _Scan:
    """What the walk has seen: channels, chunks by offset, message times, the first damage."""

    def __init__(self):
        self.channels = set()
        self.chunks = {}  # file offset -> (start, end, length, uncompressed size, {offset: (channel, time)})
        self.last_chunk = None
        self.t_min = self.t_max = None
        self.counted = 0

    def time(self, t):
        self.t_min = t if self.t_min is None else min(self.t_min, t)
        self.t_max = t if self.t_max is None else max(self.t_max, t)


def _walk(buf, res):
    n = len(buf)
    if buf[:8] != MAGIC:
        res.problems.append("not an MCAP file (bad magic at byte 0)")
        return
    scan = _Scan()
    pos, data_end_at, data_crc, stats = 8, None, None, None
    while True:
        if pos + RECORD_HEAD > n:
            res.problems.append(f"truncated: the file ends at byte {n} inside a record header (no footer)")
            return
        op = buf[pos]
        length = struct.unpack_from("<Q", buf, pos + 1)[0]
        body = pos + RECORD_HEAD
        if op not in KNOWN_OPS:
            res.problems.append(f"unknown record opcode 0x{op:02x} at byte {pos} (corrupt)")
            return
        if length > n - body:
            res.problems.append(f"truncated or corrupt: record at byte {pos} (opcode 0x{op:02x}) runs {length} "
                                f"bytes, past the end of the file at byte {n}")
            return
        content = buf[body : body + length]
        problem = None
        if op == OP_CHANNEL and length >= 2:
            scan.channels.add(struct.unpack_from("<H", content, 0)[0])
        elif op == OP_MESSAGE:
            problem = _message(content, scan, None)
        elif op == OP_CHUNK:
            res.chunks += 1
            problem = _chunk(content, pos, length, scan)
        elif op == OP_MESSAGE_INDEX:
            problem = _message_index(content, scan)
        elif op == OP_CHUNK_INDEX:
            problem = _chunk_index(content, scan)
        elif op == OP_DATA_END and data_end_at is None:
            data_end_at = pos
            data_crc = struct.unpack_from("<I", content, 0)[0] if length >= 4 else None
        elif op == OP_STATISTICS and length >= 38:
            stats = struct.unpack_from("<QHIIIIQQ", content, 0)
        elif op == OP_FOOTER:
            _footer(buf, pos, content, res)
            break
        if problem:
            res.problems.append(f"record at byte {pos}: {problem}")
        if not res.problems:
            res.messages = scan.counted
        pos = body + length
    if data_end_at is None:
        res.problems.append("no DataEnd record")
    elif data_crc:
        if zlib.crc32(buf[:data_end_at]) != data_crc:
            res.problems.append(f"data section CRC mismatch (bytes 0..{data_end_at} changed)")
        else:
            res.verified.append("data section CRC")
    if stats is not None and not res.problems:
        count, t0, t1 = stats[0], stats[6], stats[7]
        if count != scan.counted:
            res.problems.append(f"statistics list {count} messages, the file holds {scan.counted}")
        elif count and (t0, t1) != (scan.t_min, scan.t_max):
            res.problems.append(f"statistics give messages from {t0} to {t1} ns, the messages run "
                                f"{scan.t_min} to {scan.t_max} ns")
    res.verified.append("record structure and indexes")
    end = pos + RECORD_HEAD + 20
    if buf[end : end + 8] != MAGIC:
        res.problems.append(f"truncated: no closing magic after the footer (file ends at byte {len(buf)})")
    elif end + 8 != len(buf):
        res.problems.append(f"{len(buf) - end - 8} bytes after the closing magic")


def _message(content, scan, chunk):
    """Problem of one Message record's content (None if sound); counts and times it."""
    if len(content) < 22:
        return "message record cut short"
    channel, _, log_time = struct.unpack_from("<HIQ", content, 0)
    if channel not in scan.channels:
        return f"message on channel {channel}, which no record defines before it"
    if chunk is not None and not chunk[0] <= log_time <= chunk[1]:
        return f"message log time {log_time} ns outside its chunk's range {chunk[0]}..{chunk[1]} ns"
    scan.counted += 1
    scan.time(log_time)
    return None


def _chunk(content, pos, length, scan):
    """Problem of a Chunk record (None if sound): header, decompression, CRC, inner records."""
    try:
        t0, t1, size, crc = struct.unpack_from("<QQQI", content, 0)
        (clen,) = struct.unpack_from("<I", content, 28)
        compression = bytes(content[32 : 32 + clen]).decode("ascii", "replace")
        (rlen,) = struct.unpack_from("<Q", content, 32 + clen)
        start = 40 + clen
        data = bytes(content[start : start + rlen])
        if len(data) != rlen:
            return "chunk records run past the chunk"
    except struct.error:
        return "chunk header cut short"
    if t1 < t0:
        return f"chunk's message time range {t0}..{t1} ns runs backwards"
    if compression not in ("", "zstd", "lz4"):
        return f"chunk has unknown compression {compression[:16]!r}"
    try:  # the mcap library's decompression (zstd, lz4)
        from mcap.records import Chunk
        from mcap.stream_reader import get_chunk_data_stream

        chunk = Chunk(compression=compression, data=data, message_end_time=t1, message_start_time=t0,
                      uncompressed_crc=crc, uncompressed_size=size)
        stream, n = get_chunk_data_stream(chunk, validate_crc=False)
        raw = bytes(stream.read(n))
    except Exception as e:  # noqa: BLE001 - the decompressors raise their own error types
        return f"chunk does not decompress ({type(e).__name__})"
    if len(raw) != size:
        return f"chunk decompresses to {len(raw)} bytes, not {size}"
    if crc and zlib.crc32(raw) != crc:
        return "chunk CRC mismatch (bytes changed)"
    messages, at = {}, 0
    while at + RECORD_HEAD <= len(raw):
        op = raw[at]
        (rec_len,) = struct.unpack_from("<Q", raw, at + 1)
        if op not in KNOWN_OPS:
            return f"unknown record opcode 0x{op:02x} at chunk offset {at} (corrupt)"
        if rec_len > len(raw) - at - RECORD_HEAD:
            return f"a record at chunk offset {at} runs past the chunk"
        inner = raw[at + RECORD_HEAD : at + RECORD_HEAD + rec_len]
        if op == OP_CHANNEL and rec_len >= 2:
            scan.channels.add(struct.unpack_from("<H", inner, 0)[0])
        elif op == OP_MESSAGE:
            problem = _message(inner, scan, (t0, t1))
            if problem:
                return f"chunk offset {at}: {problem}"
            messages[at] = struct.unpack_from("<HIQ", inner, 0)[::2]
        at += RECORD_HEAD + rec_len
    if at != len(raw):
        return "records inside the chunk do not fill it"
    scan.chunks[pos] = (t0, t1, RECORD_HEAD + length, size, messages)
    scan.last_chunk = pos
    return None


def _message_index(content, scan):
    """Problem of a MessageIndex record: each entry must name a message of the chunk before it."""
    chunk = scan.chunks.get(scan.last_chunk)
    if chunk is None or len(content) < 6:
        return None
    channel, nbytes = struct.unpack_from("<HI", content, 0)
    if nbytes % 16 or nbytes > len(content) - 6:
        return "message index entries cut short"
    for k in range(nbytes // 16):
        log_time, offset = struct.unpack_from("<QQ", content, 6 + 16 * k)
        if chunk[4].get(offset) != (channel, log_time):
            return f"message index entry {k} (channel {channel}, t = {log_time} ns, offset {offset}) " \
                   "matches no message of its chunk"
    return None


def _chunk_index(content, scan):
    """Problem of a ChunkIndex record: it must describe a chunk the walk found."""
    if len(content) < 32:
        return "chunk index cut short"
    t0, t1, offset, length = struct.unpack_from("<QQQQ", content, 0)
    chunk = scan.chunks.get(offset)
    if chunk is None:
        return f"chunk index points at byte {offset}, where no sound chunk starts"
    if (t0, t1, length) != chunk[:3]:
        return f"chunk index for byte {offset} disagrees with its chunk (times or length changed)"
    return None


def _footer(buf, pos, content, res):
    if len(content) < 20:
        res.problems.append(f"footer at byte {pos} is cut short")
        return
    summary_start, _, crc = struct.unpack_from("<QQI", content, 0)
    if not crc:
        return
    start = summary_start or pos
    if not 0 < start <= pos:
        res.problems.append(f"footer points its summary at byte {summary_start}, outside the file")
        return
    if zlib.crc32(buf[start : pos + RECORD_HEAD + 16]) != crc:
        res.problems.append(f"summary CRC mismatch (bytes {start}..{pos} changed)")
    else:
        res.verified.append("summary CRC")
