"""Rebuild a complete bag from an interrupted or damaged one, in log-time order.

The reader yields messages chunk by chunk and, inside a chunk, channel by channel; a bag written
in that order has its topics interleaved out of time order. Messages are therefore written
through the same bounded merge as every analysis (:class:`.merge.LogTimeMerge`): in log-time
order, whatever the source's layout; a message stored more than the merge's window out of
place is written after later ones, and counted.
"""
from __future__ import annotations

import pathlib
from dataclasses import dataclass, field
from typing import Dict, List, Set

from . import reader
from .errors import BagProblem
from .merge import LogTimeMerge
from .typestore import register_embedded, typestore
from .writer import DurableBagWriter


@dataclass
class Recovery:
    """What ``recover`` did."""

    written: int = 0
    skipped_topics: Set[str] = field(default_factory=set)
    problems: List[BagProblem] = field(default_factory=list)
    late: int = 0              # messages written after later ones (stored too far out of place)


def recover(src, out, storage: str = "mcap") -> Recovery:
    """Copy every readable message of ``src`` into a new bag ``out``, in log-time order.

    Raises:
        BagError: ``src`` is not a bag; OSError: ``out`` cannot be written.
    """
    with reader.BagReader(src) as bag:
        return _recover(bag, out, storage)


def _recover(bag: "reader.BagReader", out, storage: str) -> Recovery:
    store = bag.store            # the reader's own: this bag's schemas stay with this bag
    result = Recovery()
    writer = DurableBagWriter(pathlib.Path(out), storage, flush_interval=None)
    merge = LogTimeMerge()
    usable: Dict[str, bool] = {}
    try:
        for batch in merge.merge(bag.batches()):
            ok = usable.get(batch.topic)
            if ok is None:
                ok = usable[batch.topic] = _add_topic(writer, store, bag.topics[batch.topic])
                if not ok:
                    info = bag.topics[batch.topic]
                    result.skipped_topics.add(f"{batch.topic} ({info.msgtype})")
            if not ok:
                continue
            for i in range(len(batch)):
                writer.write(batch.topic, int(batch.log_time[i]), batch.message(i))
            result.written += len(batch)
    finally:
        writer.close()
        result.late = merge.late
        result.problems = list(bag.problems)
    return result


def _add_topic(writer: DurableBagWriter, store, info) -> bool:
    """Register a topic of the source in the new bag, with the schema the source carries (the
    messages are copied as bytes: a type this package has never seen is kept too). False: the
    type has no definition anywhere (a sqlite3 bag without message_definitions, of a type the
    type store lacks), so the new bag could not describe it."""
    if info.msgdef:
        rihs01 = ""
        if register_embedded(store, info.msgtype, info.msgdef):
            try:
                rihs01 = store.hash_rihs01(info.msgtype)
            except Exception:  # noqa: BLE001 - a hash rosbags cannot compute: rosbag2 writes ""
                rihs01 = ""
        writer.add_topic(info.name, info.msgtype, msgdef=info.msgdef, rihs01=rihs01)
        return True
    if info.msgtype in typestore().types:
        writer.add_topic(info.name, info.msgtype)
        return True
    return False

