"""The wire format of CylinderState: its byte layout, and one message read without rclpy.

The live monitor subscribes with ``raw=True`` and reads the serialized bytes itself: stamp,
lengths and forces are three ``struct`` reads at offsets cached per layout, instead of
rclpy building a Python message (eight strings, two arrays) for every sample. The bag
analyser decodes whole batches with the same :func:`layout_of`. Anything that does not
parse here (another layout, bad sizes, big-endian CDR) goes the general way, by name.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import Dict, Optional, Tuple

from .names import MAX_NAMES, REJECT_TOO_MANY, SampleError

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
    prefix_end: int     # bytes [12, prefix_end) (frame id, names, counts) are the same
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
    return Layout(size=len(data), names=tuple(names), prefix_end=length_at, length_at=length_at,
                  force_at=force_at, count=count)



_STAMP = struct.Struct("<iI")


class CylinderStateReader:
    """Reads (stamp s, names, lengths, forces) from serialized CylinderState messages.

    A layout is cached per (message size, frame id length) with the bytes of its names and
    array counts; a message whose bytes there are the same has the same names and sizes and
    is read with three ``struct`` calls. :meth:`read` returns None for anything else (the
    caller deserializes it in full and matches the names).
    """

    def __init__(self, limit: int = 64) -> None:
        self._cache: Dict[Tuple[int, int], Tuple[Layout, int, bytes, struct.Struct]] = {}
        self._limit = limit

    def read(self, data: bytes) -> Optional[tuple]:
        """``(stamp, names, lengths, forces)`` or None.

        Raises:
            SampleError: a message too large or with too many names (rejected unparsed).
        """
        check_size(len(data))
        if len(data) < 16 or data[1] != 1:
            return None
        sec, nanosec = _STAMP.unpack_from(data, 4)
        fid, = _U32.unpack_from(data, 12)
        key = (len(data), fid)
        hit = self._cache.get(key)
        if hit is not None:
            lay, names_at, fixed, values = hit
            gap_at = lay.length_at + 8 * lay.count
            if data[names_at:lay.length_at] + data[gap_at:lay.force_at] != fixed:
                hit = None
        if hit is None:
            try:
                lay = layout_of(data)
            except SampleError:
                raise
            except (ValueError, struct.error, UnicodeDecodeError):
                return None
            names_at = align(16 + fid, 4)
            gap_at = lay.length_at + 8 * lay.count
            # names, their count and sizes, the length count; then the force count
            fixed = bytes(data[names_at:lay.length_at] + data[gap_at:lay.force_at])
            values = struct.Struct(f"<{lay.count}d")
            if len(self._cache) < self._limit:
                self._cache[key] = (lay, names_at, fixed, values)
        return (sec + 1e-9 * nanosec, lay.names, values.unpack_from(data, lay.length_at),
                values.unpack_from(data, lay.force_at))
