"""Messages of several topics in log-time order, whatever the file's layout.

A storage file gives its messages in pieces: MCAP one batch per channel per chunk, sqlite3 one
batch per topic per id range. Consumed piece by piece, a topic's messages of a whole chunk come
before another topic's messages of the same moments, so the result would depend on the chunk
size. :class:`LogTimeMerge` restores one order, the rule of every analysis:

* messages are ordered by log time; equal log times by topic name; a topic's own messages with
  equal log times keep their order in the file;
* the merge holds the pieces of the current *group* (a chunk, an id range, a file: the reader
  numbers them) and of the last :data:`WINDOW_NS` of log time before the newest completed
  group; what is older is released. Memory: one group plus the window;
* a message that arrives after messages later than it were released (the writer put it more
  than the window out of place) is counted in :attr:`LogTimeMerge.late` and released with the
  next group: the analysis says so in a note.

The result is the same sequence of messages for every chunk size, storage and compression.
"""
from __future__ import annotations

from collections import Counter
from typing import Iterable, Iterator, List, Optional

import numpy as np

from .batch import RawBatch

WINDOW_NS = 2_000_000_000     # 2 s of log time held back past the newest completed group


class LogTimeMerge:
    """Re-orders a stream of :class:`RawBatch` by log time (see the module's doc)."""

    def __init__(self, window_ns: int = WINDOW_NS) -> None:
        self.window_ns = int(window_ns)
        self.late = 0                       # messages that came after later ones were released
        self.late_topics: Counter = Counter()
        self._held: List[RawBatch] = []
        self._group: Optional[int] = None
        self._group_max: Optional[int] = None
        self._watermark: Optional[int] = None   # newest log time of the completed groups
        self._released: Optional[int] = None    # log time of the last message released

    def merge(self, batches: Iterable[RawBatch]) -> Iterator[RawBatch]:
        """The batches' messages in log-time order, as runs of one topic each."""
        for batch in batches:
            yield from self.push(batch)
        yield from self.finish()

    def push(self, batch: RawBatch) -> Iterator[RawBatch]:
        """Take one batch; yield what can be released before it."""
        if batch.group != self._group:
            if self._group_max is not None:
                self._watermark = (self._group_max if self._watermark is None
                                   else max(self._watermark, self._group_max))
                yield from self._release(self._watermark - self.window_ns)
            self._group, self._group_max = batch.group, None
        if len(batch) == 0:
            return
        log = batch.log_time
        if log.size > 1 and (np.diff(log) < 0).any():
            order = np.argsort(log, kind="stable")
            batch = _take(batch, order)
            log = batch.log_time
        if self._released is not None:
            late = int(np.count_nonzero(log < self._released))
            if late:
                self.late += late
                self.late_topics[batch.topic] += late
        top = int(log[-1])
        self._group_max = top if self._group_max is None else max(self._group_max, top)
        self._held.append(batch)

    def finish(self) -> Iterator[RawBatch]:
        """Release everything still held (end of the data)."""
        yield from self._release(None)

    def _release(self, bound: Optional[int]) -> Iterator[RawBatch]:
        """Yield every held message with log time <= ``bound`` (all if None), in order."""
        if not self._held:
            return
        out, keep = [], []
        for b in self._held:
            n = b.log_time.size if bound is None else int(
                np.searchsorted(b.log_time, bound, side="right"))
            if n:
                out.append(_take(b, slice(0, n)))
            if n < len(b):
                keep.append(_take(b, slice(n, None)))
        self._held = keep
        if not out:
            return
        log = np.concatenate([b.log_time for b in out])
        names = sorted({b.topic for b in out})
        rank = {t: i for i, t in enumerate(names)}
        topic = np.concatenate([np.full(len(b), rank[b.topic], np.int64) for b in out])
        source = np.concatenate([np.full(len(b), i, np.int64) for i, b in enumerate(out)])
        index = np.concatenate([np.arange(len(b), dtype=np.int64) for b in out])
        order = np.lexsort((index, source, topic, log))   # last key first: log, topic, file
        src, idx, top = source[order], index[order], topic[order]
        # pieces: one source batch each; a run (what is yielded): one topic, joined pieces
        cut = (np.flatnonzero((np.diff(top) != 0) | (np.diff(src) != 0)) + 1).tolist()
        starts, ends = [0] + cut, cut + [int(src.size)]
        piece_topic, piece_src = top[starts].tolist(), src[starts].tolist()
        run: List[RawBatch] = []
        current = None
        for a, z, t, b in zip(starts, ends, piece_topic, piece_src):
            if run and t != current:
                yield join(run)
                run = []
            run.append(_take(out[b], idx[a:z]))
            current = t
        if run:
            yield join(run)
        self._released = int(log[order[-1]]) if self._released is None else max(
            self._released, int(log[order[-1]]))


def _take(batch: RawBatch, which) -> RawBatch:
    """The messages ``which`` (a slice or an index array) of a batch, sharing its buffer."""
    return RawBatch(batch.topic, batch.msgtype, batch.log_time[which], batch.offset[which],
                    batch.size[which], batch.buffer, batch.group)


def join(parts: List[RawBatch]) -> RawBatch:
    """One batch of consecutive runs of one topic (the buffer shared, or the bytes gathered)."""
    if len(parts) == 1:
        return parts[0]
    first = parts[0]
    log = np.concatenate([p.log_time for p in parts])
    size = np.concatenate([p.size for p in parts])
    if all(p.buffer is first.buffer for p in parts):
        return RawBatch(first.topic, first.msgtype, log, np.concatenate([p.offset for p in parts]),
                        size, first.buffer, first.group)
    chunks = []
    for p in parts:
        buf = np.frombuffer(p.buffer, dtype=np.uint8)
        if len(p):
            starts = np.repeat(p.offset - np.r_[0, np.cumsum(p.size)[:-1]], p.size)
            chunks.append(buf[starts + np.arange(int(p.size.sum()))])
    data = np.concatenate(chunks).tobytes() if chunks else b""
    offset = np.r_[0, np.cumsum(size)[:-1]].astype(np.int64)
    return RawBatch(first.topic, first.msgtype, log, offset, size, data, first.group)
