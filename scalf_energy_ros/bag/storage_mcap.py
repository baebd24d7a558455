"""The MCAP storage reader: one ``.mcap`` file of a bag, streamed chunk by chunk by
:mod:`.mcap_scan` (CRCs checked, a truncated or damaged file read as far as it goes).

A storage reader in the rosbags manner: :class:`..reader.BagReader` makes one per storage file
and gives it itself as the ``owner`` whose ``problems`` and ``topics`` (with counts) it fills.
"""
from __future__ import annotations

import pathlib
from typing import Iterator

from . import mcap_scan
from .batch import RawBatch, TopicInfo
from .errors import BagProblem
from .storage import Progress, StorageReader, Wanted


class McapStorage(StorageReader):
    """Reads one MCAP file for its ``owner`` (see :class:`.storage.StorageReader`)."""

    suffix = ".mcap"
    storage = "mcap"

    def batches(self, path, wanted: Wanted, progress: Progress) -> Iterator[RawBatch]:
        """The file's messages, a :class:`RawBatch` per channel and chunk, in file order."""
        problems = self.owner.problems
        state = mcap_scan.McapScan(path=pathlib.Path(path))
        try:
            yield from self._scan(path, wanted, progress, state)
        finally:
            problems.extend(p for p in state.problems if str(p) not in map(str, problems))

    def _scan(self, path, wanted, progress, state) -> Iterator[RawBatch]:
        topics, problems = self.owner.topics, self.owner.problems
        for state, raw in mcap_scan.scan(path, progress, state):
            group = state.group
            for b in raw:
                ch = state.channels.get(b.channel)
                if ch is None:
                    problems.append(BagProblem(f"messages of unknown channel {b.channel}", path))
                    continue
                info = topics.get(ch.topic)
                if info is None:
                    info = topics[ch.topic] = TopicInfo(ch.topic, ch.schema_name,
                                                        ch.schema_data)
                info.count += len(b.log_time)
                if wanted is None or wanted(ch.topic, ch.schema_name):
                    yield RawBatch(ch.topic, ch.schema_name, b.log_time, b.offset, b.size,
                                   b.buffer, group)
