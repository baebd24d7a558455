"""Rebuild a complete bag from an interrupted or damaged one, in log-time order.

The reader yields messages chunk by chunk and, inside a chunk, channel by channel; a bag written
in that order has its topics interleaved out of time order (``mcap doctor
--strict-message-order`` counted thousands of errors in such a file). Messages are therefore
merged by log time through a bounded buffer: a message is written once every topic has been
seen past its time (a watermark), or when the buffer holds :data:`WINDOW` messages (then the
oldest go first; only a bag whose topics are more than a window apart can stay out of order).
"""
from __future__ import annotations

import heapq
import itertools
import pathlib
from dataclasses import dataclass, field
from typing import Dict, List, Set

from . import reader
from .errors import BagProblem
from .typestore import register_embedded, typestore
from .writer import DurableBagWriter

WINDOW = 20_000      # messages held at most for the merge (a 1 MiB chunk holds ~2,500)


@dataclass
class Recovery:
    """What ``recover`` did."""

    written: int = 0
    skipped_topics: Set[str] = field(default_factory=set)
    problems: List[BagProblem] = field(default_factory=list)
    reordered: int = 0         # messages written earlier than the reader gave them


def recover(src, out, storage: str = "mcap") -> Recovery:
    """Copy every readable message of ``src`` into a new bag ``out``, in log-time order.

    Raises:
        BagError: ``src`` is not a bag; OSError: ``out`` cannot be written.
    """
    bag = reader.open_bag(src)
    store = typestore()
    result = Recovery()
    writer = DurableBagWriter(pathlib.Path(out), storage, flush_interval=1e9)
    heap: List[tuple] = []
    latest: Dict[str, int] = {}
    order = itertools.count()
    last_written = -1

    def write_upto(limit) -> None:
        nonlocal last_written
        while heap and (heap[0][0] <= limit or len(heap) > WINDOW):
            stamp, _, topic, data = heapq.heappop(heap)
            writer.write(topic, stamp, data)
            result.written += 1
            last_written = max(last_written, stamp)

    try:
        for batch in reader.batches(bag):
            info = bag.topics[batch.topic]
            if not register_embedded(store, info.msgtype, info.msgdef):
                result.skipped_topics.add(f"{batch.topic} ({info.msgtype})")
                continue
            writer.add_topic(batch.topic, info.msgtype)
            for i in range(len(batch)):
                stamp = int(batch.log_time[i])
                if stamp < latest.get(batch.topic, stamp):
                    result.reordered += 1
                latest[batch.topic] = max(stamp, latest.get(batch.topic, stamp))
                heapq.heappush(heap, (stamp, next(order), batch.topic, batch.message(i)))
            write_upto(min(latest.values()))
        write_upto(float("inf"))
    finally:
        writer.close()
        result.problems = list(bag.problems)
    return result
