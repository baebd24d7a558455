"""Decode serialized messages: CylinderState in bulk with numpy, anything else by rosbags.

When every CylinderState of a batch has the same byte layout (same frame id, same names, same
array sizes: the normal case), the batch is one 2-D byte array and stamps, lengths and forces
are numpy views of its columns. Messages with another layout are decoded one by one.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import List, Tuple

import numpy as np

from ..live.names import SampleError
from ..live.wire import MAX_MESSAGE_BYTES, REJECT_TOO_LARGE, layout_of
from .batch import RawBatch
from .typestore import CYLINDER_STATE, typestore

@dataclass
class CylinderArrays:
    """Decoded CylinderState messages of one layout."""

    stamp: np.ndarray       # (n,) s, from the header
    log_time: np.ndarray    # (n,) ns, when recorded
    names: Tuple[str, ...]
    length: np.ndarray      # (n, count) m
    force: np.ndarray       # (n, count) N
    reason: str = ""        # why the whole group is unusable ("" if it is usable)


def decode_cylinder_states(batch: RawBatch) -> Tuple[List[CylinderArrays], int]:
    """All messages of a batch, grouped by layout, in bag order within each group.

    Returns:
        ``(groups, undecodable)``: groups of equal layout (the common one in bulk, the others
        one message each) and the number of messages that could not be decoded at all.
    """
    n = len(batch)
    if n == 0:
        return [], 0
    buf = np.frombuffer(batch.buffer, dtype=np.uint8)
    try:
        first = layout_of(batch.message(0))
    except (SampleError, ValueError, struct.error, UnicodeDecodeError):
        first = None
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
    store = typestore()
    for i in np.flatnonzero(~fast):                 # other layouts: one by one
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
    out = np.empty((n, size), dtype=np.uint8)
    cols = np.arange(size)
    for a in range(0, n, 4096):
        out[a:a + 4096] = buf[offsets[a:a + 4096, None] + cols]
    return out


def deserialize(batch: RawBatch, i: int):
    """One message of any type known to the type store."""
    return typestore().deserialize_cdr(batch.message(i), batch.msgtype)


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
