"""A tolerant MCAP scanner: chunk by chunk, with the message data left in place for numpy.

It reads what is readable and reports the rest: a file cut mid-chunk (a recording killed
hard), corrupted record lengths or chunk checksums, unknown compression. Schemas and channels
are taken from wherever they appear (rosbags writes them into the first chunk).
"""
from __future__ import annotations

import pathlib
import struct
import zlib
from dataclasses import dataclass, field
from typing import Dict, Iterator, List, Optional, Tuple

import numpy as np

from .compression import CompressionError, decompress_bounded
from .errors import BagError, BagProblem
from .mcap_group import CHUNK_HEAD, DECOMPRESSED, GROUP_BYTES, ChunkGroup

MAGIC = b"\x89MCAP0\r\n"
OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK, OP_FOOTER, OP_DATA_END = 0x03, 0x04, 0x05, 0x06, 0x02, 0x0F
OP_MESSAGE_INDEX = 0x07
_U16, _U32, _U64 = struct.Struct("<H"), struct.Struct("<I"), struct.Struct("<Q")
_INDEX = struct.Struct("<HI")         # a message index record's channel and byte count

# Largest chunk or record read into memory (rosbag2 writes chunks of about 1 MiB): a chunk that
# says it decompresses to more is reported and skipped before anything is decompressed, so a
# 32 kB "decompression bomb" costs 32 kB.
MAX_CHUNK_BYTES = 64 << 20
GROUP_MESSAGES = 4096        # top-level (unchunked) message records that form one group
SMALL_CHUNK_BYTES = 256 << 10   # chunks up to this size are parsed in groups (mcap_group.py)
WINDOW_BYTES = 4 << 20       # the file is read in blocks of this size
PROGRESS_BYTES = 1 << 20     # progress is told at least every this many bytes


@dataclass
class Channel:
    """An MCAP channel with its schema."""

    id: int
    topic: str
    schema_name: str = ""
    schema_encoding: str = ""
    schema_data: str = ""
    message_encoding: str = ""


@dataclass
class MessageBatch:
    """The messages of one chunk for one channel: data in ``buffer`` at offsets/sizes."""

    channel: int
    log_time: np.ndarray     # (n,) ns
    offset: np.ndarray       # (n,) into buffer
    size: np.ndarray         # (n,)
    buffer: memoryview


@dataclass
class McapScan:
    """Schemas, channels and problems found so far."""

    path: pathlib.Path
    schemas: Dict[int, tuple] = field(default_factory=dict)
    channels: Dict[int, Channel] = field(default_factory=dict)
    problems: List[BagProblem] = field(default_factory=list)
    bytes_total: int = 0
    bytes_done: int = 0
    complete: bool = False   # a footer was reached
    group: int = 0           # the piece of the file the last batches came from (see merge.py):
    _loose: int = 0          # a chunk, or up to GROUP_MESSAGES top-level message records


def _string(buf, pos):
    n = _U32.unpack_from(buf, pos)[0]
    return bytes(buf[pos + 4:pos + 4 + n]).decode("utf-8", "replace"), pos + 4 + n


def _decompress(data, compression: str, size: int) -> bytes:
    """Decompress a chunk's records to exactly ``size`` bytes (the chunk's own claim, checked
    against :data:`MAX_CHUNK_BYTES` by the caller); never more, whatever the frame declares."""
    if compression == "":
        return data
    if compression not in ("zstd", "lz4"):
        raise ValueError(f"unsupported chunk compression {compression!r}")
    try:
        return decompress_bounded(data, compression, size, exact=True)
    except CompressionError as exc:
        raise ValueError(f"{exc}; the chunk says {size}") from None


def scan(path, progress=None, state: Optional[McapScan] = None) -> Iterator[tuple]:
    """Yield ``(scan, batches)`` per chunk: the running :class:`McapScan` and a list of
    :class:`MessageBatch`. Problems go to ``scan.problems`` (pass ``state`` to keep them even
    when nothing is readable); only a file that is not MCAP at all raises :class:`BagError`."""
    path = pathlib.Path(path)
    try:
        f = path.open("rb")
    except OSError as exc:
        raise BagError(f"cannot open: {exc.strerror}", path) from None
    with f:
        size = path.stat().st_size
        if size < len(MAGIC) or f.read(len(MAGIC)) != MAGIC:
            raise BagError("not an MCAP file (bad magic)", path)
        if state is None:
            state = McapScan(path=path)
        state.bytes_total = size
        yield from _records(f, size, state, progress)


class _Window:
    """The file read in blocks of :data:`WINDOW_BYTES`: a small record is a slice of the block
    that holds it, not a read of its own (memory: one block, or one record larger than it)."""

    def __init__(self, f, size: int) -> None:
        self.f, self.size, self.start, self.data = f, size, 0, b""

    def get(self, pos: int, n: int) -> Tuple[bytes, int]:
        """``(data, o)``: the file's bytes from ``pos`` at ``data[o:]``, ``n`` of them unless
        the file ends sooner."""
        end = min(pos + n, self.size)
        have = self.start + len(self.data)
        if pos == self.start and end > have and len(self.data) == WINDOW_BYTES:
            # a record larger than the block just read for its header: read only the rest
            self.f.seek(have)
            self.data += self.f.read(end - have)
        elif pos < self.start or end > have:
            self.f.seek(pos)
            self.data = self.f.read(max(end - pos, WINDOW_BYTES))
            self.start = pos
        return self.data, pos - self.start


def _records(f, size: int, state: McapScan, progress) -> Iterator[tuple]:
    """Top-level records, read through a :class:`_Window`. A chunk waits for the message index
    records that follow it (they locate its messages without a Python loop); consecutive small
    chunks wait together in a :class:`.mcap_group.ChunkGroup`."""
    pos = len(MAGIC)
    told = pos
    window = _Window(f, size)
    pending = None                       # (body, start, truncated, [index bodies]) of a chunk
    group = ChunkGroup()

    def flush():
        nonlocal pending
        if group:
            buffer, located = group.parse(lambda r, base, at: _walk(r, base, at, state))
            group.clear()
            batches = [MessageBatch(c, log, off, sz, buffer) for c, log, off, sz in located]
        elif pending is not None:
            body, start, truncated, indexes = pending
            pending = None
            batches = _chunk(body, 0, len(body), start, state, partial=truncated,
                             indexes=indexes)
        else:
            return None
        state.group += 1
        state._loose = 0
        return batches

    data, at, view = b"", 0, memoryview(b"")   # the window: the file's bytes from ``at``
    starts, ends, positions = group.starts, group.ends, group.positions
    pairs, index_chunk, index_channel, index_count = (
        group.pairs, group.index_chunk, group.index_channel, group.index_count)
    while pos < size:
        o = pos - at
        if o < 0 or o + 9 > len(data):
            data, o = window.get(pos, 9)
            at, view = pos - o, memoryview(data)
            if len(data) - o < 9:
                state.problems.append(BagProblem(f"truncated after byte {pos} (no footer: the "
                                                 "recording did not finish)", state.path))
                break
        op = data[o]
        length, = _U64.unpack_from(data, o + 1)
        end = pos + 9 + length
        truncated = end > size
        small = not truncated and length <= SMALL_CHUNK_BYTES
        index = (op == OP_MESSAGE_INDEX and not truncated and length <= MAX_CHUNK_BYTES
                 and (starts or pending is not None))
        if (index or (small and op == OP_CHUNK)) and o + 9 + length > len(data):
            data, o = window.get(pos, 9 + length)
            at, view = pos - o, memoryview(data)
        if index and not starts:                       # of a large chunk, read on its own
            pending[3].append(view[o + 9:o + 9 + length])
            pos = end
            continue
        # the hot path of small chunks (1-64 KiB): a few struct calls each, parsed in groups
        if index:
            channel, n = _INDEX.unpack_from(data, o + 9)
            if not n % 16 and 6 + n <= length:        # else the chunk is walked
                pairs.append(view[o + 15:o + 15 + n])
                index_chunk.append(len(starts) - 1)
                index_channel.append(channel)
                index_count.append(n >> 4)
            pos = end
            continue
        if op == OP_CHUNK and small:
            usize, crc, n = CHUNK_HEAD.unpack_from(data, o + 25)
            if n == 0 and length >= 40:
                rlen, = _U64.unpack_from(data, o + 41)
                rs = o + 49
                re = rs + rlen
                if re <= o + 9 + length and (not crc or zlib.crc32(view[rs:re]) == crc):
                    if pending is not None or (starts and (group.kind is not data
                                                           or group.size >= GROUP_BYTES)):
                        batches = flush()
                        if batches:
                            yield state, batches
                    group.kind = data
                    starts.append(rs)
                    ends.append(re)
                    positions.append(pos)
                    group.size += rlen
                    pos = end
                    state.bytes_done = pos
                    if progress is not None and pos - told >= PROGRESS_BYTES:
                        progress(pos)
                        told = pos
                    continue
            elif n:
                piece = _small_chunk(data, o + 9, length)
                if piece is not None:
                    kind, records, start, stop, crc = piece
                    if pending is not None or (starts and (group.kind is not kind
                                                           or group.size >= GROUP_BYTES)):
                        batches = flush()
                        if batches:
                            yield state, batches
                    if group.add(kind, records, start, stop, crc, pos):
                        pos = end
                        state.bytes_done = pos
                        continue
            # an odd header, compression or checksum: read the careful way below (reported)
        batches = flush()
        if batches:
            yield state, batches
        if op == 0 or op > 0x0F:
            state.problems.append(BagProblem(f"corrupted record (opcode 0x{op:02x}) at byte "
                                             f"{pos}; the rest is skipped", state.path))
            break
        if truncated:
            what = "a chunk" if op == OP_CHUNK else f"record 0x{op:02x}"
            state.problems.append(BagProblem(
                f"truncated in the middle of {what} at byte {pos} (the recording did not "
                f"finish; the complete messages before byte {size} are used)", state.path))
        if op in (OP_CHUNK, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE) and length > MAX_CHUNK_BYTES:
            state.problems.append(BagProblem(f"record 0x{op:02x} at byte {pos} is {length} bytes, "
                                             f"more than {MAX_CHUNK_BYTES >> 20} MiB: skipped",
                                             state.path))
        elif op in (OP_CHUNK, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE):
            data, o = window.get(pos, 9 + length)
            at, view = pos - o, memoryview(data)
            body = view[o + 9:min(o + 9 + length, len(data))]
            if op == OP_CHUNK:
                pending = (body, pos, truncated, [])
            elif truncated:
                pass
            elif op in (OP_SCHEMA, OP_CHANNEL):
                _meta(body, op, 0, len(body), state)
            else:
                ch, = _U16.unpack_from(body, 0)
                log, = _U64.unpack_from(body, 6)
                if state._loose % GROUP_MESSAGES == 0:
                    state.group += 1
                state._loose += 1
                yield state, [MessageBatch(ch, np.array([log], np.int64), np.array([22]),
                                           np.array([len(body) - 22]), body)]
        elif op == OP_FOOTER:
            state.complete = True
            break
        if truncated:
            break
        pos = end
        state.bytes_done = pos
        if progress is not None:
            progress(pos)
            told = pos
    batches = flush()
    if batches:
        yield state, batches
    if progress is not None and told != state.bytes_done:
        progress(state.bytes_done)


def _small_chunk(data, p: int, length: int) -> Optional[tuple]:
    """The records of the small chunk at ``data[p:p + length]`` for a :class:`ChunkGroup`:
    ``(kind, buffer, start, stop, crc)``, or None where it must be read the careful way (an odd
    header or compression: :func:`_chunk` reports it)."""
    head = ChunkGroup.records(data, p, length)
    if head is None:
        return None
    compression, usize, crc, start, stop = head
    if not compression:
        return data, data, start, stop, crc
    if compression not in ("zstd", "lz4") or usize > MAX_CHUNK_BYTES:
        return None
    try:
        records = _decompress(memoryview(data)[start:stop], compression, usize)
    except ValueError:
        return None
    return DECOMPRESSED, records, 0, len(records), crc


def _meta(buf, op, pos, end, state: McapScan) -> None:
    try:
        if op == OP_SCHEMA:
            sid, = _U16.unpack_from(buf, pos)
            name, p = _string(buf, pos + 2)
            enc, p = _string(buf, p)
            n, = _U32.unpack_from(buf, p)
            data = bytes(buf[p + 4:p + 4 + n]).decode("utf-8", "replace")
            state.schemas[sid] = (name, enc, data)
            for ch in state.channels.values():
                if ch.schema_name == "" and getattr(ch, "_schema_id", None) == sid:
                    ch.schema_name, ch.schema_encoding, ch.schema_data = name, enc, data
        else:
            cid, sid = _U16.unpack_from(buf, pos)[0], _U16.unpack_from(buf, pos + 2)[0]
            topic, p = _string(buf, pos + 4)
            enc, p = _string(buf, p)
            name, senc, data = state.schemas.get(sid, ("", "", ""))
            ch = Channel(cid, topic, name, senc, data, enc)
            ch._schema_id = sid  # type: ignore[attr-defined]
            state.channels[cid] = ch
    except (struct.error, IndexError):
        state.problems.append(BagProblem(f"corrupted schema/channel record at byte {pos}",
                                         state.path))


def _chunk(buf, pos, end, start, state: McapScan, partial: bool = False, indexes=()
           ) -> Optional[List[MessageBatch]]:
    try:
        p = pos + 24
        crc, = _U32.unpack_from(buf, p)
        compression, p = _string(buf, p + 4)
        n, = _U64.unpack_from(buf, p)
        if partial:                       # the file ends inside this chunk's records
            if compression:
                return None
            n = min(n, end - (p + 8))
        raw = buf[p + 8:p + 8 + n]
        usize, = _U64.unpack_from(buf, pos + 16)
        if compression and usize > MAX_CHUNK_BYTES:
            state.problems.append(BagProblem(
                f"chunk at byte {start} says it decompresses to {usize} bytes, more than "
                f"{MAX_CHUNK_BYTES >> 20} MiB (a decompression bomb?): skipped", state.path))
            return None
        data = _decompress(raw, compression, usize)
    except (struct.error, ValueError, Exception) as exc:  # noqa: BLE001 - report and go on
        state.problems.append(BagProblem(f"unreadable chunk at byte {start}: {exc}", state.path))
        return None
    if crc and not partial and zlib.crc32(data) != crc:
        state.problems.append(BagProblem(f"corrupted chunk at byte {start} (checksum "
                                         "mismatch): skipped", state.path))
        return None
    view = memoryview(data)
    base = 0 if compression else p + 8   # offsets relative to ``buf`` when uncompressed
    target = buf if not compression else view
    records = view if compression else buf[p + 8:p + 8 + n]
    fast = None if partial else _uniform(records)
    if fast is not None:
        cid, log, off, sz = fast
        return [MessageBatch(cid, log, off + base, sz, target)]
    located = None if partial or not indexes else _indexed(records, indexes)
    if located is not None:
        return [MessageBatch(cid, log, off + base, sz, target) for cid, log, off, sz in located]
    return [MessageBatch(cid, log, off, sz, target)
            for cid, log, off, sz in _walk(records, base, start, state, partial)]


def _walk(records, base: int, start: int, state: McapScan, partial: bool = False) -> list:
    """A chunk's records read one by one: ``[(channel, log_time, data offset + base, data
    size)]`` per channel; schemas and channels are registered, damage reported."""
    per: Dict[int, tuple] = {}
    q, m = 0, len(records)
    while q + 9 <= m:
        op = records[q]
        ln, = _U64.unpack_from(records, q + 1)
        if q + 9 + ln > m or op == 0 or op > 0x0F:
            if not (partial and q + 9 + ln > m and 0 < op <= 0x0F):
                state.problems.append(BagProblem(f"corrupted record inside the chunk at byte "
                                                 f"{start}: rest of the chunk skipped",
                                                 state.path))
            break
        if op == OP_MESSAGE and ln >= 22:
            cid, = _U16.unpack_from(records, q + 9)
            log, = _U64.unpack_from(records, q + 15)
            lst = per.get(cid)
            if lst is None:
                lst = per[cid] = ([], [], [])
            lst[0].append(log)
            lst[1].append(q + 9 + 22 + base)
            lst[2].append(ln - 22)
        elif op in (OP_SCHEMA, OP_CHANNEL):
            _meta(records, op, q + 9, q + 9 + ln, state)
        q += 9 + ln
    return [(cid, np.array(v[0], np.int64), np.array(v[1], np.int64), np.array(v[2], np.int64))
            for cid, v in per.items()]


def _uniform(records):
    """Chunk of equally sized message records of one channel: parse with numpy, no loop."""
    m = len(records)
    if m < 9 + 22 or records[0] != OP_MESSAGE:
        return None
    ln, = _U64.unpack_from(records, 1)
    rec = 9 + ln
    if m % rec:
        return None
    arr = np.frombuffer(records, dtype=np.uint8).reshape(-1, rec)
    if not (arr[:, 0] == OP_MESSAGE).all():
        return None
    lens = arr[:, 1:9].copy().view("<u8").ravel()
    cids = arr[:, 9:11].copy().view("<u2").ravel()
    if not ((lens == ln).all() and (cids == cids[0]).all()):
        return None
    log = arr[:, 15:23].copy().view("<u8").ravel().astype(np.int64)
    off = np.arange(arr.shape[0], dtype=np.int64) * rec + 31
    return int(cids[0]), log, off, np.full(arr.shape[0], ln - 22, dtype=np.int64)


def _indexed(records, indexes):
    """The messages of a chunk located by its message index records, with numpy: per channel
    ``(channel, log_time, data offset, data size)`` in file order. None unless the index
    accounts for every byte of the chunk with well-formed message records of its channels
    (then the caller walks the records one by one)."""
    m = len(records)
    try:
        cids, offs = [], []
        for body in indexes:
            cid, = _U16.unpack_from(body, 0)
            n, = _U32.unpack_from(body, 2)
            if n % 16 or 6 + n > len(body):
                return None
            pairs = np.frombuffer(body, dtype="<u8", count=n // 8, offset=6).reshape(-1, 2)
            offs.append(pairs[:, 1])
            cids.append(np.full(pairs.shape[0], cid, np.int64))
    except struct.error:
        return None
    if not offs:
        return None
    off = np.concatenate(offs)
    cid = np.concatenate(cids)
    if off.size == 0 or m < 31 or int(off.max()) > m - 31:
        return None
    order = np.argsort(off, kind="stable")
    off, cid = off[order].astype(np.int64), cid[order]
    raw = np.frombuffer(records, dtype=np.uint8)
    head = np.lib.stride_tricks.as_strided(raw, shape=(m - 22, 23), strides=(1, 1))[off]
    length = head[:, 1:9].copy().view("<u8").ravel().astype(np.int64)
    if not ((head[:, 0] == OP_MESSAGE).all()
            and (head[:, 9:11].copy().view("<u2").ravel() == cid).all()
            and (length >= 22).all()
            and off[0] == 0 and (off[1:] == off[:-1] + 9 + length[:-1]).all()
            and int(off[-1] + 9 + length[-1]) == m):
        return None
    log = head[:, 15:23].copy().view("<u8").ravel().astype(np.int64)
    out = []
    seen, first = np.unique(cid, return_index=True)
    for c in seen[np.argsort(first)].tolist():        # channels as the records first name them
        sel = cid == c
        out.append((int(c), log[sel], off[sel] + 31, length[sel] - 22))
    return out
