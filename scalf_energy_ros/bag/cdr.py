"""Decode a bag's serialized messages: Odometry in bulk with numpy, anything else by rosbags.

CylinderState is decoded in bulk by :mod:`..monitor.wire`, the live monitor's own decoder;
this module gives it rosbags as the fallback for what its layout reader cannot parse.
"""
from __future__ import annotations

import math
import struct
from typing import List, Optional, Tuple

import numpy as np

from ..monitor.wire import align, rows as _rows
from .batch import RawBatch
from .typestore import CYLINDER_STATE, store_for


def deserialize_cylinder_state(data: bytes):
    """One CylinderState by rosbags (the fallback of :func:`.wire.decode_cylinder_states` for
    what its own layout reader cannot parse)."""
    return store_for(CYLINDER_STATE).deserialize_cdr(data, CYLINDER_STATE)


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
