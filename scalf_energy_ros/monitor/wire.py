"""The wire format of CylinderState: its byte layout, and whole blocks of messages decoded
with numpy, without building a Python message for any of them.

The live monitor subscribes with ``raw=True`` and hands its bytes here in blocks; the bag
analyser hands the batches its readers give. Messages of one layout (size, frame id length,
names and array counts, the normal case) are one 2-D byte array, and their stamps, lengths and
forces numpy views of its columns; a frame id whose text changes (a sequence number, say) keeps
its layout. Anything else is read one message at a time, by its own layout, and what does not
parse (big-endian CDR, bad sizes, garbage) goes to the caller's full deserializer.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import Callable, Dict, List, Optional, Tuple

import numpy as np

from .names import MAX_NAMES, REJECT_SIZE, REJECT_TOO_MANY, SampleError

_U32 = struct.Struct("<I")

MAX_MESSAGE_BYTES = 64 * 1024   # a CylinderState of MAX_NAMES actuators needs < 8 kB
REJECT_TOO_LARGE = "message too large"


def check_size(size: int) -> None:
    """Raise :class:`SampleError` for a message larger than any CylinderState can be."""
    if size > MAX_MESSAGE_BYTES:
        raise SampleError(REJECT_TOO_LARGE, f"{size} bytes > {MAX_MESSAGE_BYTES}")


@dataclass(frozen=True)
class Layout:
    """Byte layout of a CylinderState (offsets from the start of the serialized message)."""

    size: int
    names: Tuple[str, ...]
    length_at: int
    force_at: int
    count: int


def align(pos: int, n: int) -> int:
    """Align a serialized offset (the CDR payload starts after the 4-byte header)."""
    rel = pos - 4
    return pos + (-rel) % n


def layout_of(data: bytes) -> Layout:
    """Parse one serialized CylinderState's layout.

    Raises:
        SampleError: larger than any CylinderState, or more than MAX_NAMES names.
        ValueError, struct.error, UnicodeDecodeError: malformed data.
    """
    check_size(len(data))
    if len(data) < 16 or data[1] != 1:
        raise ValueError("not little-endian CDR")
    pos = 12                                   # encapsulation 4, stamp 8
    n, = _U32.unpack_from(data, pos)           # frame_id
    pos += 4 + n
    pos = align(pos, 4)
    count, = _U32.unpack_from(data, pos)
    if count > MAX_NAMES:
        raise SampleError(REJECT_TOO_MANY, f"{count} > {MAX_NAMES}")
    pos += 4
    names = []
    for _ in range(count):
        pos = align(pos, 4)
        n, = _U32.unpack_from(data, pos)
        names.append(data[pos + 4:pos + 4 + n - 1].decode("utf-8"))
        pos += 4 + n
    pos = align(pos, 4)
    m1, = _U32.unpack_from(data, pos)
    length_at = align(pos + 4, 8)
    pos = length_at + 8 * m1
    pos = align(pos, 4)
    m2, = _U32.unpack_from(data, pos)
    force_at = align(pos + 4, 8)
    end = force_at + 8 * m2
    if m1 != m2 or m1 != count or end > len(data):
        raise ValueError("arrays of different sizes")
    return Layout(size=len(data), names=tuple(names), length_at=length_at,
                  force_at=force_at, count=count)




class SerializedMessages:
    """Serialized messages ``buffer[offset[i]:offset[i] + size[i]]`` with their log (or
    arrival) times ``log_time``: what the decoders read (a live block, a bag reader's batch)."""

    log_time: np.ndarray
    offset: np.ndarray
    size: np.ndarray
    buffer: object         # bytes or memoryview

    def __len__(self) -> int:
        return int(self.log_time.size)

    def message(self, i: int) -> bytes:
        """The serialized bytes of message i."""
        o = int(self.offset[i])
        return bytes(self.buffer[o:o + int(self.size[i])])


@dataclass
class Messages(SerializedMessages):
    """A block of messages in arrival order (the live monitor's)."""

    log_time: np.ndarray
    offset: np.ndarray
    size: np.ndarray
    buffer: object

    @classmethod
    def of(cls, messages: List[bytes]) -> "Messages":
        """The messages one after another; their log times are their positions."""
        size = np.fromiter(map(len, messages), dtype=np.int64, count=len(messages))
        offset = np.zeros(size.size, dtype=np.int64)
        np.cumsum(size[:-1], out=offset[1:])
        return cls(np.arange(size.size), offset, size, b"".join(messages))


@dataclass
class CylinderArrays:
    """Decoded CylinderState messages of one layout."""

    stamp: np.ndarray       # (n,) s, from the header
    log_time: np.ndarray    # (n,) the messages' log (or arrival) times
    names: Tuple[str, ...]
    length: np.ndarray      # (n, count) m
    force: np.ndarray       # (n, count) N
    reason: str = ""        # why the whole group is unusable ("" if it is usable)


def _key(data: bytes) -> Tuple[int, int]:
    return len(data), (_U32.unpack_from(data, 12)[0] if len(data) >= 16 else -1)


class LayoutCache:
    """Layouts parsed before, by (size, frame id length), reused for a message whose names and
    counts are byte for byte the same (a reader gives one topic in many small pieces)."""

    def __init__(self, limit: int = 16) -> None:
        self._layouts: Dict[Tuple[int, int], Tuple[Layout, int, bytes]] = {}
        self._limit = limit

    def layout(self, data: bytes) -> Optional[Tuple[Layout, int]]:
        """``(layout, start of the names)`` of ``data`` (None: not a parsable CylinderState)."""
        key = _key(data)
        hit = self._layouts.get(key)
        if hit is not None:
            lay, names_at, fixed = hit
            if _fixed(data, lay, names_at) == fixed:
                return lay, names_at
        try:
            lay = layout_of(data)
        except (SampleError, ValueError, struct.error, UnicodeDecodeError):
            return None
        names_at = align(16 + key[1], 4)
        if len(self._layouts) >= self._limit:
            self._layouts.clear()
        self._layouts[key] = (lay, names_at, _fixed(data, lay, names_at))
        return lay, names_at


def _fixed(data: bytes, lay: Layout, names_at: int) -> bytes:
    """The bytes equal in every message of a layout: the encapsulation, the names with their
    count and the length count, and the force count (not the stamp, frame id or values)."""
    gap_at = lay.length_at + 8 * lay.count
    return data[:4] + data[names_at:lay.length_at] + data[gap_at:lay.force_at]


def rows(buf: np.ndarray, offsets: np.ndarray, size: int) -> np.ndarray:
    """(n, size) bytes of messages at ``offsets``: a strided view when they are evenly spaced
    (one topic per chunk, equal sizes in sqlite3, a live block), else gathered in pieces."""
    n = offsets.size
    if n == 1 or (n > 1 and np.all(np.diff(offsets) == offsets[1] - offsets[0])):
        stride = int(offsets[1] - offsets[0]) if n > 1 else size
        if stride >= size and offsets[0] + stride * (n - 1) + size <= buf.size:
            return np.lib.stride_tricks.as_strided(buf[offsets[0]:], shape=(n, size),
                                                   strides=(stride, 1), writeable=False)
    if n == 0 or int(offsets.max()) + size > buf.size:
        raise ValueError("message offsets beyond the buffer")
    # every message start as a row of a (bytes, size) window view; taking rows copies whole rows
    return np.lib.stride_tricks.as_strided(buf, shape=(buf.size - size + 1, size),
                                           strides=(1, 1), writeable=False)[offsets]


BULK_LAYOUTS = 16       # layouts of one batch decoded in bulk; messages beyond, one by one

Fallback = Callable[[bytes], object]   # bytes -> a message with header, name, length, force


def decode_cylinder_states(batch, cache: Optional[LayoutCache] = None,
                           fallback: Optional[Fallback] = None
                           ) -> Tuple[List[CylinderArrays], int]:
    """All messages of ``batch`` (:class:`Messages`, or a bag reader's batch), grouped by
    layout, in batch order within each group.

    ``fallback`` deserializes a message that does not parse here (None: it is undecodable).
    Returns ``(groups, undecodable)``: groups of equal layout, and the number of messages
    that could not be decoded at all.
    """
    n = len(batch)
    if n == 0:
        return [], 0
    cache = cache if cache is not None else LayoutCache()
    buf = np.frombuffer(batch.buffer, dtype=np.uint8)
    size, offset = np.asarray(batch.size), np.asarray(batch.offset)
    groups: List[CylinderArrays] = []
    done = np.zeros(n, dtype=bool)
    huge = size > MAX_MESSAGE_BYTES                    # rejected unparsed (bounded work)
    if huge.any():
        done[huge] = True
        k = int(huge.sum())
        groups.append(CylinderArrays(np.full(k, np.nan), batch.log_time[huge], (),
                                     np.zeros((k, 0)), np.zeros((k, 0)), reason=REJECT_TOO_LARGE))
    todo = ~huge & (size >= 16)
    for _ in range(BULK_LAYOUTS):        # a layout a round, from the first message left
        left = np.flatnonzero(todo)
        if left.size == 0:
            break
        found = cache.layout(batch.message(int(left[0])))
        if found is None:
            todo[left[0]] = False                     # read alone below
            continue
        lay, names_at = found
        members = left[size[left] == lay.size]
        block = rows(buf, offset[members], lay.size)
        template, gap_at = block[0], lay.length_at + 8 * lay.count
        same = ((block[:, names_at:lay.length_at] == template[names_at:lay.length_at]).all(-1)
                & (block[:, gap_at:lay.force_at] == template[gap_at:lay.force_at]).all(-1)
                & (block[:, :4] == template[:4]).all(-1)
                & (block[:, 12:16] == template[12:16]).all(-1))      # frame id length
        block, idx = block[same], members[same]
        done[idx] = True
        todo[idx] = False
        m = lay.count
        stamp = (block[:, 4:8].copy().view("<i4").ravel()
                 + 1e-9 * block[:, 8:12].copy().view("<u4").ravel())
        length = block[:, lay.length_at:lay.length_at + 8 * m].copy().view("<f8")
        force = block[:, lay.force_at:lay.force_at + 8 * m].copy().view("<f8")
        groups.append(CylinderArrays(stamp, batch.log_time[idx], lay.names,
                                     length.reshape(-1, m), force.reshape(-1, m)))
    bad = 0
    for i in np.flatnonzero(~done):                 # other layouts: one by one
        group = _one(batch.message(int(i)), batch.log_time[[i]], fallback)
        if group is None:
            bad += 1
        else:
            groups.append(group)
    return groups, bad


def _one(data: bytes, log_time: np.ndarray, fallback: Optional[Fallback]
         ) -> Optional[CylinderArrays]:
    """One message by its own layout, else by ``fallback`` (None: undecodable)."""
    try:
        lay = layout_of(data)
        sec, nanosec = struct.unpack_from("<iI", data, 4)
        values = struct.Struct(f"<{lay.count}d")
        return CylinderArrays(np.array([sec + 1e-9 * nanosec]), log_time, lay.names,
                              np.array([values.unpack_from(data, lay.length_at)]),
                              np.array([values.unpack_from(data, lay.force_at)]))
    except SampleError as exc:                      # too many names: rejected unparsed
        return CylinderArrays(np.array([np.nan]), log_time, (), np.zeros((1, 0)),
                              np.zeros((1, 0)), reason=exc.reason)
    except (ValueError, struct.error, UnicodeDecodeError):
        pass
    if fallback is None:
        return None
    try:
        msg = fallback(data)
        stamp = np.array([msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec])
        names = tuple(msg.name)
        length = np.asarray(msg.length, dtype=float)
        force = np.asarray(msg.force, dtype=float)
    except Exception:  # noqa: BLE001 - corrupted bytes: counted by the caller
        return None
    if not (len(names) == length.size == force.size):
        return CylinderArrays(stamp, log_time, names[:MAX_NAMES], np.zeros((1, 0)),
                              np.zeros((1, 0)), reason=REJECT_SIZE)
    return CylinderArrays(stamp, log_time, names, length[None], force[None])
