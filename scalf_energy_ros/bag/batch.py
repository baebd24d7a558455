"""The records a storage reader produces: a batch of one topic's serialized messages, and a
topic with its count (read by the readers of :mod:`.storage_mcap` and :mod:`.storage_sqlite`,
consumed by the decoders, the merge and the analysis)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..monitor.wire import SerializedMessages


@dataclass
class RawBatch(SerializedMessages):
    """Serialized messages of one topic: ``buffer[offset[i]:offset[i] + size[i]]``."""

    topic: str
    msgtype: str
    log_time: np.ndarray   # ns
    offset: np.ndarray
    size: np.ndarray
    buffer: object         # bytes or memoryview
    group: int = 0         # the piece of the file it came from (chunk, id range; see merge.py)


@dataclass
class TopicInfo:
    """A topic of the bag."""

    name: str
    msgtype: str
    msgdef: str = ""
    count: int = 0
