"""Write rosbag2 bags that ROS tools replay faithfully and that survive a hard kill.

MCAP storage is written with the ``mcap`` package's writer: every chunk carries its CRC, so a
flipped bit is found by any reader (rosbags' own MCAP writer leaves the CRCs 0). sqlite3 storage
is written by rosbags. Either way each topic keeps the QoS its publishers offered (metadata.yaml
``offered_qos_profiles`` and the MCAP channel metadata, in rosbag2's version-9 form) and the bag
says ``ros_distro: jazzy``.

:class:`DurableBagWriter` closes the MCAP chunk and flushes the file, or commits the sqlite3
transaction, every ``flush_interval`` seconds, so a recording killed with SIGKILL loses at most
that much; ``scalf-energy recover`` then rebuilds a complete bag from what is on disk.
"""
from __future__ import annotations

import math
import os
import pathlib
import time
from typing import Dict, List, Optional, Sequence

import yaml

from ..model.errors import InvalidParameterError
from ..model.ranges import RANGES
from . import qos as Q
from .storage import STORAGES
from .typestore import typestore

DISTRO = "jazzy"
CHUNK_BYTES = 1 << 20     # rosbag2's MCAP default chunk size is about this


class DurableBagWriter:
    """A rosbag2 writer of serialized (CDR) messages with periodic durability points."""

    def __init__(self, path, storage: str = "mcap",
                 flush_interval: Optional[float] = 0.5) -> None:
        """``flush_interval``: s between durability points (the rule table's range), or None:
        durable only when closed (a bag written in one go: tests, the twin's runs, recover).

        Raises:
            InvalidParameterError: an unknown storage or a flush interval out of range.
        """
        if storage not in STORAGES:
            raise InvalidParameterError.plain(
                "storage", storage, f"storage must be one of {', '.join(STORAGES)}, not "
                f"{storage!r}")
        if flush_interval is not None:
            why = RANGES["flush_interval"].why_not(flush_interval)
            if why is not None:
                raise InvalidParameterError.plain("flush_interval", flush_interval, why)
        self.path = pathlib.Path(path)
        self.storage = storage
        self.flush_interval = math.inf if flush_interval is None else float(flush_interval)
        self.counts: Dict[str, int] = {}
        self.types: Dict[str, str] = {}
        self.profiles: Dict[str, List[Q.Profile]] = {}
        self.hashes: Dict[str, str] = {}
        self._first: Optional[int] = None
        self._last: Optional[int] = None
        self._impl = (_McapStorage if storage == "mcap" else _Sqlite3Storage)(self.path)
        self._last_flush = time.monotonic()
        self._dirty = False
        self.closed = False

    def add_topic(self, topic: str, msgtype: str,
                  profiles: Optional[Sequence[Q.Profile]] = None, *,
                  msgdef: Optional[str] = None, rihs01: Optional[str] = None) -> None:
        """Register a topic: its type's schema (from the type store, or ``msgdef`` and
        ``rihs01`` as another bag stored them), the QoS its publishers offer (default: the
        package's QoS of that topic)."""
        if topic in self.counts:
            return
        profiles = list(profiles) if profiles else [Q.default_profile(topic)]
        if msgdef is None:
            store = typestore()
            msgdef = store.generate_msgdef(msgtype, ros_version=2)[0]
            rihs01 = store.hash_rihs01(msgtype)
        self._impl.add_topic(topic, msgtype, profiles, msgdef, rihs01 or "")
        self.hashes[topic] = rihs01 or ""
        self.counts[topic] = 0
        self.types[topic] = msgtype
        self.profiles[topic] = profiles

    def write(self, topic: str, timestamp_ns: int, data: bytes) -> None:
        """Write one serialized message received at ``timestamp_ns``."""
        stamp = int(timestamp_ns)
        self._impl.write(topic, stamp, data)
        self.counts[topic] += 1
        self._first = stamp if self._first is None else min(self._first, stamp)
        self._last = stamp if self._last is None else max(self._last, stamp)
        self._dirty = True
        if time.monotonic() - self._last_flush >= self.flush_interval:
            self.flush()

    def flush(self) -> None:
        """Make everything written so far durable on disk."""
        self._last_flush = time.monotonic()
        if not self._dirty or self.closed:
            return
        self._impl.flush()
        self._dirty = False

    def close(self) -> None:
        """Finish the bag: the storage's index and summary, then metadata.yaml."""
        if self.closed:
            return
        self.closed = True
        info = self.metadata()
        self._impl.close(info)
        text = yaml.safe_dump({"rosbag2_bagfile_information": info}, default_flow_style=False,
                              sort_keys=False)
        tmp = self.path / "metadata.yaml.tmp"
        tmp.write_text(text)
        os.replace(tmp, self.path / "metadata.yaml")

    def metadata(self) -> dict:
        """``rosbag2_bagfile_information`` (version 9, as Jazzy writes it)."""
        start = self._first or 0
        duration = (self._last - self._first) if self._first is not None else 0
        name = self._impl.file.name
        return {
            "version": 9,
            "storage_identifier": self.storage,
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": self.total,
            "topics_with_message_count": [
                {"topic_metadata": {"name": topic, "type": self.types[topic],
                                    "serialization_format": "cdr",
                                    "offered_qos_profiles": Q.dump(self.profiles[topic]),
                                    "type_description_hash": self.hashes[topic]},
                 "message_count": n} for topic, n in self.counts.items()],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [name],
            "files": [{"path": name, "starting_time": {"nanoseconds_since_epoch": start},
                       "duration": {"nanoseconds": duration}, "message_count": self.total}],
            "custom_data": {},
            "ros_distro": DISTRO,
        }

    @property
    def total(self) -> int:
        """Messages written."""
        return sum(self.counts.values())


class _McapStorage:
    """MCAP through the ``mcap`` package (chunk CRCs, summary, indexes), profile ros2."""

    def __init__(self, path: pathlib.Path) -> None:
        from mcap.writer import CompressionType, Writer
        path.mkdir(parents=True, exist_ok=False)
        self.file = path / f"{path.name}_0.mcap"
        self.stream = self.file.open("xb")
        from .. import __version__
        self.writer = Writer(self.stream, chunk_size=CHUNK_BYTES,
                             compression=CompressionType.NONE, enable_crcs=True)
        self.writer.start(profile="ros2", library=f"scalf_energy_ros {__version__}")
        self.schemas: Dict[str, int] = {}
        self.channels: Dict[str, int] = {}
        self.sequence: Dict[str, int] = {}

    def add_topic(self, topic: str, msgtype: str, profiles, msgdef: str, rihs01: str) -> None:
        if msgtype not in self.schemas:
            self.schemas[msgtype] = self.writer.register_schema(
                name=msgtype, encoding="ros2msg", data=msgdef.encode())
        self.channels[topic] = self.writer.register_channel(
            topic=topic, message_encoding="cdr", schema_id=self.schemas[msgtype],
            metadata={"offered_qos_profiles": Q.dump_text(profiles), "topic_type_hash": rihs01})
        self.sequence[topic] = 0

    def write(self, topic: str, stamp: int, data: bytes) -> None:
        self.sequence[topic] += 1
        self.writer.add_message(self.channels[topic], log_time=stamp, data=bytes(data),
                                publish_time=stamp, sequence=self.sequence[topic])

    def flush(self) -> None:
        self.writer.flush()

    def close(self, info: dict) -> None:
        self.writer.add_metadata("rosbag2", {"serialized_metadata": yaml.safe_dump(
            info, default_flow_style=False, sort_keys=False)})
        self.writer.finish()
        self.stream.close()


class _Sqlite3Storage:
    """sqlite3 through rosbags' writer (version 9, QoS per topic)."""

    def __init__(self, path: pathlib.Path) -> None:
        from rosbags.rosbag2 import StoragePlugin, Writer
        self.writer = Writer(path, version=9, storage_plugin=StoragePlugin.SQLITE3)
        self.writer.open()
        self.file = path / f"{path.name}.db3"
        self.connections: Dict[str, object] = {}

    def add_topic(self, topic: str, msgtype: str, profiles, msgdef: str, rihs01: str) -> None:
        self.connections[topic] = self.writer.add_connection(
            topic, msgtype, msgdef=msgdef, rihs01=rihs01 or "RIHS01_" + "0" * 64,
            offered_qos_profiles=[_rosbags_qos(p) for p in profiles])

    def write(self, topic: str, stamp: int, data: bytes) -> None:
        self.writer.write(self.connections[topic], stamp, data)

    def flush(self) -> None:
        self.writer.storage.conn.commit()

    def close(self, info: dict) -> None:
        self.writer.close()          # its metadata.yaml is replaced by ours (ros_distro)


def _rosbags_qos(p: Q.Profile):
    from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                    QosReliability, QosTime)
    inf = QosTime(Q.INFINITE["sec"], Q.INFINITE["nsec"])
    return Qos(history=QosHistory[p.history.upper()], depth=p.depth,
               reliability=QosReliability[p.reliability.upper()],
               durability=QosDurability[p.durability.upper()], deadline=inf, lifespan=inf,
               liveliness=QosLiveliness[p.liveliness.upper()], liveliness_lease_duration=inf,
               avoid_ros_namespace_conventions=False)


def write_messages(path, messages, storage: str = "mcap", *, profiles: Optional[dict] = None):
    """Write ``(topic, msgtype, timestamp_ns, message_object or bytes)`` tuples to a new bag
    (tests, benchmarks and recovery); ``profiles`` maps topics to their offered QoS."""
    store = typestore()
    out = DurableBagWriter(path, storage, flush_interval=None)
    try:
        for topic, msgtype, stamp, msg in messages:
            out.add_topic(topic, msgtype, (profiles or {}).get(topic))
            data = msg if isinstance(msg, (bytes, bytearray, memoryview)) else \
                bytes(store.serialize_cdr(msg, msgtype))
            out.write(topic, stamp, bytes(data))
    finally:
        out.close()
    return out
