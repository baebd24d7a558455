"""What every storage reader is: one storage file of a bag, read for the
:class:`.reader.BagReader` that owns what reading finds (the rosbags manner: one reader class
per storage behind one context manager)."""
from __future__ import annotations

from typing import Callable, Iterator, Optional

from .batch import RawBatch

STORAGES = ("mcap", "sqlite3")                     # rosbag2's storage plugins read and written
Wanted = Optional[Callable[[str, str], bool]]      # (topic, msgtype) -> read it?
Progress = Optional[Callable[[int], None]]         # told the bytes read so far


class StorageReader:
    """Reads one storage file for ``owner``, filling ``owner.problems`` (a list of
    :class:`.errors.BagProblem`) and ``owner.topics`` (name -> :class:`.batch.TopicInfo`, with
    counts); ``suffix`` is the file name's ending it reads, ``storage`` rosbag2's name of the
    storage (metadata.yaml's ``storage_identifier``)."""

    suffix = ""
    storage = ""

    def __init__(self, owner) -> None:
        self.owner = owner

    def batches(self, path, wanted: Wanted, progress: Progress) -> Iterator[RawBatch]:
        """The file's messages as :class:`RawBatch` (``wanted`` selects topics)."""
        raise NotImplementedError
