"""Decode serialized messages: CylinderState in bulk with numpy, anything else by rosbags.

When every CylinderState of a batch has the same byte layout (same frame id, same names, same
array sizes: the normal case), the batch is one 2-D byte array and stamps, lengths and forces
are numpy views of its columns. Messages with another layout are decoded one by one.
"""
from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from typing import List, Optional, Tuple

import numpy as np

from ..monitor.names import SampleError
from ..monitor.wire import MAX_MESSAGE_BYTES, REJECT_TOO_LARGE, align, layout_of
from .batch import RawBatch
from .typestore import CYLINDER_STATE, store_for

@dataclass
class CylinderArrays:
    """Decoded CylinderState messages of one layout."""

    stamp: np.ndarray       # (n,) s, from the header
    log_time: np.ndarray    # (n,) ns, when recorded
    names: Tuple[str, ...]
    length: np.ndarray      # (n, count) m
    force: np.ndarray       # (n, count) N
    reason: str = ""        # why the whole group is unusable ("" if it is usable)


class LayoutCache:
    """The last CylinderState layout parsed, reused for a message whose header bytes are the
    same (a reader gives the messages of one topic in many small pieces)."""

    def __init__(self) -> None:
        self._layout = None
        self._key = b""

    def layout(self, data: bytes):
        """The layout of ``data`` (None: not a parsable CylinderState)."""
        lay = self._layout
        if lay is not None and len(data) == lay.size and data[:4] == self._key[:4] \
                and data[12:lay.prefix_end] == self._key[4:]:
            return lay
        try:
            lay = layout_of(data)
        except (SampleError, ValueError, struct.error, UnicodeDecodeError):
            return None
        self._layout, self._key = lay, data[:4] + data[12:lay.prefix_end]
        return lay


def decode_cylinder_states(batch: RawBatch, cache: "LayoutCache | None" = None
                           ) -> Tuple[List[CylinderArrays], int]:
    """All messages of a batch, grouped by layout, in bag order within each group.

    Returns:
        ``(groups, undecodable)``: groups of equal layout (the common one in bulk, the others
        one message each) and the number of messages that could not be decoded at all.
    """
    n = len(batch)
    if n == 0:
        return [], 0
    buf = np.frombuffer(batch.buffer, dtype=np.uint8)
    first = (cache if cache is not None else LayoutCache()).layout(batch.message(0))
    groups: List[CylinderArrays] = []
    fast = np.zeros(n, dtype=bool)
    huge = batch.size > MAX_MESSAGE_BYTES              # rejected unparsed (bounded work)
    if huge.any():
        fast[huge] = True
        groups.append(CylinderArrays(np.full(int(huge.sum()), np.nan), batch.log_time[huge], (),
                                     np.zeros((int(huge.sum()), 0)),
                                     np.zeros((int(huge.sum()), 0)), reason=REJECT_TOO_LARGE))
    if first is not None:
        cand = np.flatnonzero(batch.size == first.size)
        if cand.size:
            rows = _rows(buf, batch.offset[cand], first.size)
            template = np.frombuffer(batch.message(int(cand[0])), dtype=np.uint8)
            same = (rows[:, 12:first.prefix_end] == template[12:first.prefix_end]).all(-1) \
                & (rows[:, :4] == template[:4]).all(-1)
            rows = rows[same]
            idx = cand[same]
            fast[idx] = True
        if first is not None and cand.size and idx.size:
            m = first.count
            stamp = (rows[:, 4:8].copy().view("<i4").ravel()
                     + 1e-9 * rows[:, 8:12].copy().view("<u4").ravel())
            length = rows[:, first.length_at:first.length_at + 8 * m].copy().view("<f8")
            force = rows[:, first.force_at:first.force_at + 8 * m].copy().view("<f8")
            groups.append(CylinderArrays(stamp, batch.log_time[idx], first.names,
                                         length.reshape(-1, m), force.reshape(-1, m)))
    bad = 0
    slow = np.flatnonzero(~fast)
    store = store_for(CYLINDER_STATE) if slow.size else None  # only when a message needs it
    for i in slow:                                  # other layouts: one by one
        try:
            msg = store.deserialize_cdr(batch.message(int(i)), CYLINDER_STATE)
        except Exception:  # noqa: BLE001 - corrupted bytes: count, go on
            bad += 1
            continue
        stamp = np.array([msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec])
        length = np.asarray(msg.length, dtype=float)
        force = np.asarray(msg.force, dtype=float)
        if not (len(msg.name) == length.size == force.size):
            groups.append(CylinderArrays(stamp, batch.log_time[[i]], tuple(msg.name),
                                         np.zeros((1, 0)), np.zeros((1, 0)),
                                         reason="arrays of different sizes"))
            continue
        groups.append(CylinderArrays(stamp, batch.log_time[[i]], tuple(msg.name),
                                     length[None], force[None]))
    return groups, bad


def _rows(buf: np.ndarray, offsets: np.ndarray, size: int) -> np.ndarray:
    """(n, size) bytes of messages at ``offsets``: a strided view when they are evenly spaced
    (one topic per chunk, or equal sizes in sqlite3), else gathered in pieces."""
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


def deserialize(batch: RawBatch, i: int):
    """One message of any type known to the type store."""
    return store_for(batch.msgtype).deserialize_cdr(batch.message(i), batch.msgtype)


def decode_all(batch: RawBatch) -> Tuple[List[Tuple[int, object]], int]:
    """Every message of a batch decoded one by one: ``([(index, message)], undecodable)``
    (corrupted bytes are counted, never raised)."""
    good, bad = [], 0
    for i in range(len(batch)):
        try:
            good.append((i, deserialize(batch, i)))
        except Exception:  # noqa: BLE001 - corrupted message: count it
            bad += 1
    return good, bad


def _odometry_x_at(data: bytes) -> int:
    """Offset of ``pose.pose.position.x`` in a serialized nav_msgs/Odometry (little-endian
    CDR): after the stamp, ``header.frame_id`` and ``child_frame_id``."""
    if len(data) < 16 or data[1] != 1:
        raise ValueError("not little-endian CDR")
    n, = struct.unpack_from("<I", data, 12)            # header.frame_id
    pos = align(16 + n, 4)
    n, = struct.unpack_from("<I", data, pos)           # child_frame_id
    pos = align(pos + 4 + n, 8)
    if pos + 8 > len(data):
        raise ValueError("too short for an Odometry")
    return pos


class OdometryLayouts:
    """Where ``position.x`` lies in an Odometry of a known header (size and frame ids): found
    once per header and checked against the full decoder (see :func:`decode_odometry`)."""

    def __init__(self) -> None:
        self._known: dict = {}

    def x_at(self, batch: RawBatch, first: bytes) -> Optional[int]:
        if len(first) < 16:
            return None
        try:
            at = _odometry_x_at(first)
        except (ValueError, struct.error):
            return None
        key = (len(first), first[:4] + first[12:at])
        if key not in self._known:
            if len(self._known) > 64:
                self._known.clear()
            try:
                msg = deserialize(batch, 0)
                ok = (msg.pose.pose.position.x == struct.unpack_from("<d", first, at)[0]
                      or math.isnan(msg.pose.pose.position.x))
            except Exception:  # noqa: BLE001 - not this layout: every message one by one
                ok = False
            self._known[key] = at if ok else None
        return self._known[key]


def decode_odometry(batch: RawBatch, layouts: Optional[OdometryLayouts] = None
                    ) -> Tuple[np.ndarray, np.ndarray, int]:
    """Header stamps (s) and forward positions ``pose.pose.position.x`` (m) of a batch of
    nav_msgs/Odometry: in bulk where the messages share the first one's layout (same size and
    frame ids, checked byte for byte, and that layout checked once against the full decoder),
    the others one by one. Returns ``(stamp, x, undecodable)`` in batch order."""
    n = len(batch)
    stamp, x = np.full(n, np.nan), np.full(n, np.nan)
    slow = np.ones(n, dtype=bool)
    if n:
        first = batch.message(0)
        at = (layouts if layouts is not None else OdometryLayouts()).x_at(batch, first)
        if at is not None:
            cand = np.flatnonzero(batch.size == len(first))
            rows = _rows(np.frombuffer(batch.buffer, dtype=np.uint8), batch.offset[cand],
                         len(first))
            template = np.frombuffer(first, dtype=np.uint8)
            same = ((rows[:, 12:at] == template[12:at]).all(-1)
                    & (rows[:, :4] == template[:4]).all(-1))
            rows, idx = rows[same], cand[same]
            stamp[idx] = (rows[:, 4:8].copy().view("<i4").ravel()
                          + 1e-9 * rows[:, 8:12].copy().view("<u4").ravel())
            x[idx] = rows[:, at:at + 8].copy().view("<f8").ravel()
            slow[idx] = False
    bad = 0
    for i in np.flatnonzero(slow):
        try:
            msg = deserialize(batch, int(i))
        except Exception:  # noqa: BLE001 - corrupted message: count it
            bad += 1
            continue
        stamp[i] = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        x[i] = msg.pose.pose.position.x
    decoded = ~np.isnan(stamp)              # the ones that failed to decode stay NaN
    return stamp[decoded], x[decoded], bad
