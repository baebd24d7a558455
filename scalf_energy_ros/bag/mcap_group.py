"""Small MCAP chunks parsed together: the cost of a chunk is a few struct calls, not a numpy pass.

A writer with small chunks (1-64 KiB, a chunk or two of messages each) would otherwise cost a
fixed ~0.1 ms of Python per chunk, more than its messages. :class:`ChunkGroup` collects
consecutive small chunks (their records where they lie in the file's read window, or their
decompressed bytes) and the message index records that follow each. :meth:`ChunkGroup.parse`
then locates every message of the group at once, from the indexes, and checks in numpy that
each chunk's records are exactly its indexed messages. A chunk that fails the check (schemas or
channels among its records, a missing or wrong index) is walked record by record instead, so
the answer never depends on the index being right.
"""
from __future__ import annotations

import struct
import zlib
from typing import Callable, List, Tuple

import numpy as np

GROUP_BYTES = 1 << 20     # records of one group before it is parsed
CHUNK_HEAD = struct.Struct("<QII")   # a chunk's uncompressed size, CRC, compression length
_U64 = struct.Struct("<Q")
_HEADER = np.arange(23)              # opcode, length, channel, sequence, log time
DECOMPRESSED = "decompressed"        # a group of chunks decompressed into bytes of their own

# ``(records, base, position) -> [(channel, log_time, offset + base, size)]``: a chunk's records
# read one by one (``position``: the chunk's byte in the file, for a problem's message)
Walk = Callable[[memoryview, int, int], List[Tuple[int, np.ndarray, np.ndarray, np.ndarray]]]


class ChunkGroup:
    """Consecutive small chunks of one buffer kind, parsed as one (see the module's doc)."""

    def __init__(self) -> None:
        self.kind: object = None          # the window's bytes (uncompressed) or DECOMPRESSED
        self.parts: list = []             # decompressed records, when kind is DECOMPRESSED
        self.starts: List[int] = []       # each chunk's records in the group's buffer
        self.ends: List[int] = []
        self.positions: List[int] = []    # each chunk's byte in the file (for its messages)
        self.size = 0
        self.pairs: list = []             # each index record's (log time, offset) bytes
        self.index_chunk: List[int] = []  # ... its chunk in the group, channel and pair count
        self.index_channel: List[int] = []
        self.index_count: List[int] = []

    def clear(self) -> None:
        """Empty the group; its lists stay the same objects (the scanner holds them)."""
        for part in (self.parts, self.starts, self.ends, self.positions, self.pairs,
                     self.index_chunk, self.index_channel, self.index_count):
            part.clear()
        self.kind, self.size = None, 0

    def __bool__(self) -> bool:
        return bool(self.starts)

    @staticmethod
    def records(data: bytes, p: int, length: int):
        """A chunk record's content at ``data[p:p + length]`` read up to its records:
        ``(compression, uncompressed size, crc, start, stop)`` of the records in ``data``, or
        None where the header does not add up (the caller reads it the careful way)."""
        try:
            usize, crc, n = CHUNK_HEAD.unpack_from(data, p + 16)
            q = p + 32 + n
            compression = bytes(data[p + 32:q]).decode("ascii") if n else ""
            rlen, = _U64.unpack_from(data, q)
        except (struct.error, UnicodeDecodeError):
            return None
        if q + 8 + rlen > p + length:
            return None
        return compression, usize, crc, q + 8, q + 8 + rlen

    def add(self, kind: object, data, start: int, stop: int, crc: int, position: int) -> bool:
        """Take the records ``data[start:stop]`` of the chunk at byte ``position`` (``kind``
        :data:`DECOMPRESSED` for bytes of their own, else the window ``data`` itself). False
        on a checksum mismatch."""
        view = memoryview(data)[start:stop]
        if crc and zlib.crc32(view) != crc:
            return False
        if kind is DECOMPRESSED:
            self.parts.append(view)
            start, stop = self.size, self.size + (stop - start)
        self.kind = kind
        self.starts.append(start)
        self.ends.append(stop)
        self.positions.append(position)
        self.size += stop - start
        return True

    def parse(self, walk: Walk) -> Tuple[object, List[tuple]]:
        """``(buffer, [(channel, log_time, offset, size)])`` of every message of the group, each
        channel in file order; ``walk(records, base)`` reads a chunk that fails the check."""
        buffer = b"".join(self.parts) if self.kind is DECOMPRESSED else self.kind
        starts = np.array(self.starts, np.int64)
        ends = np.array(self.ends, np.int64)
        located = self._located(np.frombuffer(buffer, np.uint8), starts, ends)
        cid, log, off, length, bad = located
        pieces = [(cid, log, off + 31, length - 22)]
        view = memoryview(buffer)
        for c in np.flatnonzero(bad).tolist():
            for ch, lg, of, sz in walk(view[starts[c]:ends[c]], int(starts[c]),
                                       self.positions[c]):
                pieces.append((np.full(lg.size, ch, np.int64), lg, of, sz))
        cid, log, off, size = (np.concatenate(a) for a in zip(*pieces))
        order = np.argsort(off, kind="stable")
        cid, log, off, size = cid[order], log[order], off[order], size[order]
        out = []
        seen, first = np.unique(cid, return_index=True)
        for c in seen[np.argsort(first)].tolist():     # channels as the file first names them
            sel = cid == c
            out.append((int(c), log[sel], off[sel], size[sel]))
        return buffer, out

    def _located(self, raw: np.ndarray, starts: np.ndarray, ends: np.ndarray):
        """The indexed messages of the chunks whose records are exactly those messages, and
        which chunks are not (``bad``)."""
        chunks = starts.size
        none = np.zeros(0, np.int64)
        if not self.pairs:
            return none, none, none, none, np.ones(chunks, bool)
        pairs = np.frombuffer(b"".join(self.pairs), "<u8").reshape(-1, 2)
        count = np.array(self.index_count, np.int64)
        chunk = np.repeat(np.array(self.index_chunk, np.int64), count)
        cid = np.repeat(np.array(self.index_channel, np.int64), count)
        span = (ends - starts)[chunk]
        rel = pairs[:, 1]
        inside = (span >= 31) & (rel <= np.maximum(span - 31, 0).astype(np.uint64))
        off = np.where(inside, rel.astype(np.int64, copy=False), 0) + starts[chunk]
        order = np.argsort(off, kind="stable")
        off, cid, chunk, inside = off[order], cid[order], chunk[order], inside[order]
        head = raw[off[:, None] + _HEADER]
        length = head[:, 1:9].copy().view("<u8").ravel().astype(np.int64)
        ok = (inside & (head[:, 0] == 0x05) & (length >= 22)
              & (head[:, 9:11].copy().view("<u2").ravel() == cid))
        end = off + 9 + length
        first = np.ones(off.size, bool)
        first[1:] = chunk[1:] != chunk[:-1]
        last = np.ones(off.size, bool)
        last[:-1] = first[1:]
        ok &= np.where(first, off == starts[chunk], True)
        ok[1:] &= first[1:] | (off[1:] == end[:-1])
        ok &= np.where(last, end == ends[chunk], True)
        bad = np.bincount(chunk, minlength=chunks) == 0
        bad[chunk[~ok]] = True
        keep = ~bad[chunk]
        log = head[keep, 15:23].copy().view("<u8").ravel().astype(np.int64)
        return cid[keep], log, off[keep], length[keep], bad
