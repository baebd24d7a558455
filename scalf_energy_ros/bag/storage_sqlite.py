"""The sqlite3 storage reader: one ``.db3`` file of a bag (rosbag2's sqlite3 storage), read in
id ranges with the blobs concatenated by SQLite; a damaged file is read range by range and what
cannot be read is reported.

A storage reader in the rosbags manner: :class:`..reader.BagReader` makes one per storage file
and gives it itself as the ``owner`` whose ``problems`` and ``topics`` (with counts) it fills.
"""
from __future__ import annotations

import sqlite3
from typing import Iterator, List, Optional

import numpy as np

from . import sqlite_file
from .batch import RawBatch, TopicInfo
from .errors import BagProblem
from .storage import Progress, StorageReader, Wanted

SQL_BATCH = 2_000           # messages of one id range at most (cache-sized pieces: at 10,000
                            # twelve-cylinder messages the analysis peaked at 186 MiB, at 2,000
                            # at 111 MiB, in no more CPU; benchmarks/bag.py)
SQL_BATCH_BYTES = 32 << 20  # and about this many bytes


class SqliteStorage(StorageReader):
    """Reads one sqlite3 file for its ``owner`` (see :class:`.storage.StorageReader`)."""

    suffix = ".db3"
    storage = "sqlite3"

    def batches(self, path, wanted: Wanted, progress: Progress) -> Iterator[RawBatch]:
        """The file's messages: a :class:`RawBatch` per topic and id range, in recording order."""
        bag = self.owner
        notes: List[str] = []
        try:
            with sqlite_file.connect(path, notes) as conn:
                bag.problems.extend(BagProblem(n, path, fatal=False) for n in notes)
                yield from self._rows(conn, path, wanted, progress)
        except OSError as exc:
            bag.problems.append(BagProblem(f"cannot read: {exc.strerror or exc}", path))

    def _rows(self, conn, path, wanted, progress) -> Iterator[RawBatch]:
        bag = self.owner
        try:
            conn.text_factory = bytes            # group_concat of blobs comes back as bytes
            topics = conn.execute("SELECT id, name, type FROM topics").fetchall()
        except sqlite3.DatabaseError as exc:
            bag.problems.append(BagProblem(f"not a readable sqlite3 bag file: {exc}", path))
            return
        try:
            defs = {}
            try:
                defs = {_text(k): _text(v) for k, v in conn.execute(
                    "SELECT topic_type, encoded_message_definition FROM message_definitions")}
            except sqlite3.DatabaseError:
                pass
            by_id = {}
            for tid, name, msgtype in topics:
                name, msgtype = _text(name), _text(msgtype)
                bag.topics.setdefault(name, TopicInfo(name, msgtype, defs.get(msgtype, "")))
                by_id[tid] = (name, msgtype)
            chosen = [(tid, name, msgtype) for tid, (name, msgtype) in by_id.items()
                      if wanted is None or wanted(name, msgtype)]
            bulk = _text(conn.execute("PRAGMA encoding").fetchone()[0]).upper() == "UTF-8"
            total = max(1, path.stat().st_size)
            count = conn.execute("SELECT COUNT(*) FROM messages").fetchone()[0]
            lo, hi = conn.execute("SELECT MIN(id), MAX(id) FROM messages").fetchone()
            if not count or not chosen:
                return
            # step through id ranges (recording order; the topics interleave in it) of at most
            # `span` rows each, found by the ids themselves (holes in the ids cost nothing: ids 1
            # and 2^62 are two rows, not 2^62 / span ranges); each topic's messages of a range come
            # as one batch
            span = max(1, min(SQL_BATCH, int(SQL_BATCH_BYTES * count / total)))
            fetch = _sqlite_range_bulk if bulk else _sqlite_range_rows
            bad: List[str] = []         # unreadable ranges: skipped, reported once at the end
            done = 0
            group = 0
            try:
                a = lo
                while a is not None:
                    b = _next_range_start(conn, a, span)
                    last = b - 1 if b is not None else hi          # ids a..last, inclusive
                    for tid, name, msgtype in chosen:
                        try:
                            batch = fetch(conn, name, msgtype, tid, a, last)
                        except sqlite3.DatabaseError as exc:
                            bad.append(f"rows {a}..{last} of {name}: {exc}")
                            continue
                        if batch is None:
                            continue
                        batch.group = group
                        bag.topics[name].count += len(batch)
                        yield batch
                    done += span
                    group += 1
                    if progress:
                        progress(int(total * min(1.0, done / count)))
                    a = b
            finally:
                if bad:
                    more = f" and {len(bad) - 1} more range(s)" if len(bad) > 1 else ""
                    bag.problems.append(BagProblem(
                        f"corrupted sqlite3 data, skipped: {bad[0]}{more}", path))
        except sqlite3.DatabaseError as exc:
            bag.problems.append(BagProblem(f"corrupted sqlite3 bag file: {exc}", path))


def _next_range_start(conn, a: int, span: int) -> Optional[int]:
    """The id `span` rows after id ``a`` (None past the last row); on a damaged index, the id
    `span` past ``a`` (the damaged part is then skipped range by range)."""
    try:
        row = conn.execute("SELECT id FROM messages WHERE id >= ? ORDER BY id LIMIT 1 OFFSET ?",
                           (a, span)).fetchone()
    except sqlite3.DatabaseError:
        row = conn.execute("SELECT MIN(id) FROM messages WHERE id >= ?", (a + span,)).fetchone()
        return row[0] if row and row[0] is not None else None
    return row[0] if row else None


def _text(value) -> str:
    return value.decode("utf-8", "replace") if isinstance(value, bytes) else value


def _sqlite_range_bulk(conn, name, msgtype, tid, a, b) -> Optional[RawBatch]:
    """Messages a <= id <= b of one topic in one row: the blobs concatenated by SQLite
    (``group_concat`` keeps a blob's bytes as they are in a UTF-8 database), the stamps and,
    unless every message has one size, the sizes as text. Python makes no object per message."""
    (data, stamps, n, nbytes, smin, smax), = conn.execute(
        "SELECT group_concat(data, ''), group_concat(timestamp, ','), COUNT(*), "
        "SUM(LENGTH(data)), MIN(LENGTH(data)), MAX(LENGTH(data)) FROM "
        "(SELECT data, timestamp FROM messages WHERE topic_id=? AND id>=? AND id<=? ORDER BY id)",
        (tid, a, b)).fetchall()
    if not n:
        return None
    if smin == smax:
        sizes = np.full(n, smin, dtype=np.int64)
    else:
        (text,), = conn.execute(
            "SELECT group_concat(LENGTH(data), ',') FROM (SELECT data FROM messages "
            "WHERE topic_id=? AND id>=? AND id<=? ORDER BY id)", (tid, a, b)).fetchall()
        sizes = _integers(text)
    log_time = _integers(stamps)
    if data is None:
        data = b""
    if len(data) != nbytes or sizes.size != n or log_time.size != n:
        return _sqlite_range_rows(conn, name, msgtype, tid, a, b)    # never expected
    offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
    return RawBatch(name, msgtype, log_time, offsets, sizes, data)


def _integers(text: bytes) -> np.ndarray:
    """Comma-separated integers (a group_concat) as int64, parsed in C."""
    return np.fromstring(text.decode("ascii"), dtype=np.int64, sep=",")


def _sqlite_range_rows(conn, name, msgtype, tid, a, b) -> Optional[RawBatch]:
    """The same batch, one row per message (a database not in UTF-8, or rows the bulk query
    could not account for: in a damaged file, a NULL or non-integer time takes the row
    before's, NULL data becomes an empty message, which the decoder counts as undecodable)."""
    rows = conn.execute("SELECT timestamp, data FROM messages WHERE topic_id=? AND id>=? "
                        "AND id<=? ORDER BY id", (tid, a, b)).fetchall()
    if not rows:
        return None
    times, last = [], 0
    for r in rows:
        last = r[0] if isinstance(r[0], int) else last
        times.append(last)
    stamps = np.array(times, dtype=np.int64)
    datas = [bytes(r[1]) if isinstance(r[1], (bytes, bytearray, memoryview)) else b""
             for r in rows]
    sizes = np.fromiter((len(d) for d in datas), dtype=np.int64, count=len(rows))
    offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
    return RawBatch(name, msgtype, stamps, offsets, sizes, b"".join(datas))
