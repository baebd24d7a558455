"""Write rosbag2 bags with rosbags' writer, durably: what was written survives a hard kill.

rosbags keeps an MCAP chunk (up to 1 MiB) in memory and an sqlite3 bag in one transaction
until ``close()``. :class:`DurableBagWriter` closes the MCAP chunk and flushes the file, or
commits the sqlite3 transaction, every ``flush_interval`` seconds, so a recording killed with
SIGKILL loses at most that much; ``scalf-energy recover`` then rebuilds a complete bag
(``metadata.yaml``, MCAP summary) from what is on disk.
"""
from __future__ import annotations

import pathlib
import time
from typing import Dict, Optional

from rosbags.rosbag2 import StoragePlugin, Writer

from .typestore import typestore

STORAGES = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}


class DurableBagWriter:
    """A rosbag2 writer of serialized (CDR) messages with periodic durability points."""

    def __init__(self, path, storage: str = "mcap", flush_interval: float = 0.5) -> None:
        if storage not in STORAGES:
            raise ValueError(f"storage must be one of {sorted(STORAGES)}, not {storage!r}")
        self.path = pathlib.Path(path)
        self.storage = storage
        self.flush_interval = float(flush_interval)
        self.writer = Writer(self.path, version=9, storage_plugin=STORAGES[storage])
        self.writer.open()
        self.connections: Dict[str, object] = {}
        self.counts: Dict[str, int] = {}
        self._last_flush = time.monotonic()
        self._dirty = False
        self.closed = False

    def add_topic(self, topic: str, msgtype: str) -> None:
        """Register a topic (its schema from the type store, stored in the bag)."""
        if topic in self.connections:
            return
        self.connections[topic] = self.writer.add_connection(topic, msgtype,
                                                             typestore=typestore())
        self.counts[topic] = 0

    def write(self, topic: str, timestamp_ns: int, data: bytes) -> None:
        """Write one serialized message."""
        self.writer.write(self.connections[topic], int(timestamp_ns), data)
        self.counts[topic] += 1
        self._dirty = True
        if time.monotonic() - self._last_flush >= self.flush_interval:
            self.flush()

    def flush(self) -> None:
        """Make everything written so far durable on disk."""
        self._last_flush = time.monotonic()
        if not self._dirty or self.closed:
            return
        storage = self.writer.storage
        if self.storage == "mcap":
            if storage.chunk.msgs:
                storage.close_chunk()
            storage.bio.flush()
        else:
            storage.conn.commit()
        self._dirty = False

    def close(self) -> None:
        """Finish the bag: MCAP summary / sqlite3 commit, and metadata.yaml."""
        if not self.closed:
            self.writer.close()
            self.closed = True

    @property
    def total(self) -> int:
        """Messages written."""
        return sum(self.counts.values())


def write_messages(path, messages, storage: str = "mcap", *, topics: Optional[dict] = None):
    """Write ``(topic, msgtype, timestamp_ns, message_object)`` tuples to a new bag (tests,
    benchmarks and recovery)."""
    store = typestore()
    out = DurableBagWriter(path, storage, flush_interval=1e9)
    try:
        for topic, msgtype, stamp, msg in messages:
            out.add_topic(topic, msgtype)
            data = msg if isinstance(msg, (bytes, bytearray, memoryview)) else \
                bytes(store.serialize_cdr(msg, msgtype))
            out.write(topic, stamp, bytes(data))
    finally:
        out.close()
    return out
