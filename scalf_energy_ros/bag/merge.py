"""Messages of several topics in log-time order, whatever the file's layout.

A storage file gives its messages in pieces: MCAP one batch per channel per chunk, sqlite3 one
batch per topic per id range. Consumed piece by piece, a topic's messages of a whole chunk come
before another topic's messages of the same moments, so the result would depend on the chunk
size. :class:`LogTimeMerge` restores one order, the rule of every analysis:

* messages are ordered by log time; equal log times by topic name; a topic's own messages with
  equal log times keep their order in the file;
* the merge holds the pieces of the current *group* (a chunk, an id range, a file: the reader
  numbers them) and of the last :data:`WINDOW_NS` of log time before the newest completed
  group; what is older is released (once the bound moved a quarter of the window, or
  :data:`MAX_HELD_BATCHES` are held). Memory: one group plus 1.25 windows;
* a message that arrives after messages later than it were released (the writer put it more
  than the window out of place) is counted in :attr:`LogTimeMerge.late` and released with the
  next group: the analysis says so in a note.

The result is the same sequence of messages for every chunk size, storage and compression.

A consumer that needs the order only *around* some messages (the analysis: every sample logged
before a gait message must be counted before that message) names them with ``barrier``: then
the messages come in *spans*, cut at every barrier message and every :data:`SPAN_NS` of log
time; within a span, first the topics ``leading`` names, then the others, each topic as one run
in its own log-time order; every barrier message after everything logged before it. That is the
same information in far fewer pieces where topics interleave message by message, and no topic
runs more than a span ahead of another (odometry, say, of the samples it measures).

Work: each held batch is touched when it is released (a heap keyed by its first log time), so
the merge is linear in the number of chunks; pieces that are already in sequence (one topic, or
chunks whose time ranges do not overlap) pass through without a sort. :attr:`LogTimeMerge.work`
counts the batches touched, for tests that hold the merge to that.
"""
from __future__ import annotations

import heapq
from collections import Counter
from typing import Callable, Iterable, Iterator, List, Optional, Tuple

import numpy as np

from .batch import RawBatch

WINDOW_NS = 2_000_000_000     # 2 s of log time held back past the newest completed group
SPAN_NS = 2_000_000_000       # with a barrier: the longest span of runs by topic
MAX_HELD_BATCHES = 512        # held batches that force a release (else every window / 4)

Barrier = Optional[Callable[[RawBatch], bool]]


class LogTimeMerge:
    """Re-orders a stream of :class:`RawBatch` by log time (see the module's doc).

    Args:
        window_ns: Log time held back past the newest completed group.
        barrier: ``callable(batch) -> bool``, true for a batch of order-sensitive messages; None:
            every run in exact log-time order (what ``recover`` writes).
        leading: with ``barrier``, ``callable(batch) -> bool``: the topics that come first in a
            span.
    """

    def __init__(self, window_ns: int = WINDOW_NS, barrier: Barrier = None,
                 leading: Barrier = None) -> None:
        self.window_ns = int(window_ns)
        self.barrier = barrier
        self.leading = leading or (lambda b: False)
        self.late = 0                       # messages that came after later ones were released
        self.late_topics: Counter = Counter()
        self.work = 0                       # held batches touched by releases (see the doc)
        self._heap: List[Tuple[int, int, RawBatch]] = []   # (first log time, arrival, batch)
        self._arrivals = 0
        self._group: Optional[int] = None
        self._group_max: Optional[int] = None
        self._watermark: Optional[int] = None   # newest log time of the completed groups
        self._released: Optional[int] = None    # log time of the last message released
        self._bound: Optional[int] = None       # the bound of the last release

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
                bound = self._watermark - self.window_ns
                # small groups (tiny chunks) are released a few at a time: a release costs
                # about the same for 1 message or 10,000
                if (self._bound is None or bound - self._bound >= self.window_ns // 4
                        or len(self._heap) > MAX_HELD_BATCHES):
                    self._bound = bound
                    yield from self._release(bound)
            self._group, self._group_max = batch.group, None
        if len(batch) == 0:
            return
        log = batch.log_time
        if log.size > 1 and (np.diff(log) < 0).any():
            batch = _take(batch, np.argsort(log, kind="stable"))
            log = batch.log_time
        if self._released is not None and log[0] < self._released:
            late = int(np.count_nonzero(log < self._released))
            self.late += late
            self.late_topics[batch.topic] += late
        top = int(log[-1])
        self._group_max = top if self._group_max is None else max(self._group_max, top)
        heapq.heappush(self._heap, (int(log[0]), self._arrivals, batch))
        self._arrivals += 1

    def finish(self) -> Iterator[RawBatch]:
        """Release everything still held (end of the data)."""
        yield from self._release(None)

    def _release(self, bound: Optional[int]) -> Iterator[RawBatch]:
        """Yield every held message with log time <= ``bound`` (all if None), in order."""
        out = self._pop(bound)
        if not out:
            return
        out.sort(key=lambda a: (int(a[1].log_time[0]), a[1].topic, a[0]))
        last = max(int(b.log_time[-1]) for _, b in out)
        self._released = last if self._released is None else max(self._released, last)
        pieces = [b for _, b in out]
        one_topic = all(b.topic == pieces[0].topic for b in pieces)
        if (self.barrier is None or one_topic) and _in_sequence(out):
            yield from pieces                    # nothing to re-order
            return
        yield from _interleave(pieces, self.barrier, self.leading)

    def _pop(self, bound: Optional[int]) -> List[Tuple[int, RawBatch]]:
        """The held messages up to ``bound``, as (arrival, batch); the rest stays held."""
        heap, out = self._heap, []
        while heap and (bound is None or heap[0][0] <= bound):
            _, seq, b = heapq.heappop(heap)
            self.work += 1
            n = len(b) if bound is None or b.log_time[-1] <= bound else int(
                np.searchsorted(b.log_time, bound, side="right"))
            if n == len(b):
                out.append((seq, b))
            else:
                out.append((seq, _take(b, slice(0, n))))
                rest = _take(b, slice(n, None))
                heapq.heappush(heap, (int(rest.log_time[0]), seq, rest))
        return out


def _in_sequence(out: List[Tuple[int, RawBatch]]) -> bool:
    """Whether batches sorted by (first log time, topic, arrival) are already in merge order:
    each ends before the next begins (or at the same log time, with the order's tie rule)."""
    for (sa, a), (sb, b) in zip(out, out[1:]):
        end, start = int(a.log_time[-1]), int(b.log_time[0])
        if end > start or (end == start and (a.topic, sa) > (b.topic, sb)):
            return False
    return True


def _interleave(out: List[RawBatch], barrier: Barrier, leading) -> Iterator[RawBatch]:
    """Batches whose time ranges overlap, merged message by message (vectorised); with a
    barrier, regrouped into spans (see the module's doc)."""
    log = np.concatenate([b.log_time for b in out])
    names = sorted({b.topic for b in out})
    rank = {t: i for i, t in enumerate(names)}
    topic = np.concatenate([np.full(len(b), rank[b.topic], np.int64) for b in out])
    source = np.concatenate([np.full(len(b), i, np.int64) for i, b in enumerate(out)])
    index = np.concatenate([np.arange(len(b), dtype=np.int64) for b in out])
    order = np.lexsort((index, source, topic, log))   # last key first: log, topic, file
    if barrier is not None:
        # spans: cut at each barrier message (a span of its own) and each SPAN_NS of log time;
        # within a span, the leading topics first, each topic's messages together
        flag = np.array([barrier(b) for b in out])[source[order]]
        lead = np.array([not leading(b) for b in out])[source[order]]
        bucket = log[order] // SPAN_NS
        change = np.ones(order.size, dtype=bool)
        change[1:] = (bucket[1:] != bucket[:-1]) | flag[1:] | flag[:-1]
        span = np.cumsum(change)
        order = order[np.lexsort((np.arange(order.size), topic[order], lead, span))]
    src, idx, top = source[order], index[order], topic[order]
    cut = (np.flatnonzero((np.diff(top) != 0) | (np.diff(src) != 0)) + 1).tolist()
    for a, z in zip([0] + cut, cut + [int(src.size)]):
        b = out[int(src[a])]
        i = idx[a:z]
        yield _take(b, slice(int(i[0]), int(i[-1]) + 1) if i[-1] - i[0] == z - a - 1 else i)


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
