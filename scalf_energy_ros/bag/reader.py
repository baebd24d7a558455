"""Open a rosbag2 bag (MCAP or sqlite3), tolerantly, and stream its messages in batches.

A bag is a directory with ``metadata.yaml`` and its storage files, or one ``.mcap``/``.db3``
file. A missing ``metadata.yaml`` (a recording that was killed), a truncated or corrupted file
are reported as problems and everything readable is still returned; a path that is not a bag
raises :class:`BagError`.

In the rosbags manner, :class:`BagReader` is the context manager to read with: it resolves
the bag (:func:`open_bag`, a description that reading leaves as it is) and owns what reading
finds (the problems, the topics and their counts) and its own type store, so two bags read in
one process (a fleet worker's) never share what one of them registered.
"""
from __future__ import annotations

import pathlib
import sqlite3
import stat
from dataclasses import dataclass, field
from typing import Callable, Dict, Iterator, List, Optional

import numpy as np
import yaml

from . import compression, layout, mcap_scan, sqlite_file
from .errors import BagError, BagProblem

STORAGE_SUFFIXES = {".mcap": "mcap", ".db3": "sqlite3"}


def _storage_suffix(path: pathlib.Path) -> Optional[str]:
    """The storage kind of a file name: ``x.mcap``, ``x.db3``, or zstd-compressed ``x.mcap.zstd``."""
    return STORAGE_SUFFIXES.get(compression.inner_suffix(path))


@dataclass
class RawBatch:
    """Serialized messages of one topic: ``buffer[offset[i]:offset[i] + size[i]]``."""

    topic: str
    msgtype: str
    log_time: np.ndarray   # ns
    offset: np.ndarray
    size: np.ndarray
    buffer: object         # bytes or memoryview
    group: int = 0         # the piece of the file it came from (chunk, id range; see merge.py)

    def __len__(self) -> int:
        return int(self.log_time.size)

    def message(self, i: int) -> bytes:
        """The serialized bytes of message i."""
        o = int(self.offset[i])
        return bytes(self.buffer[o:o + int(self.size[i])])


@dataclass
class TopicInfo:
    """A topic of the bag."""

    name: str
    msgtype: str
    msgdef: str = ""
    count: int = 0


@dataclass
class Bag:
    """A resolved bag: its storage files, the storage kind and the problems of resolving it
    (reading it changes nothing here: what reading finds is the :class:`BagReader`'s)."""

    path: pathlib.Path
    storage: str
    files: List[pathlib.Path]
    problems: List[BagProblem] = field(default_factory=list)
    size: int = 0
    compression_mode: str = ""        # "", "file" or "message" (metadata.yaml, or the names)
    listed: Dict[str, str] = field(default_factory=dict)   # topic: type, from metadata.yaml


class BagReader:
    """``with BagReader(path) as bag:`` a bag opened for reading.

    ``bag.batches(wanted, progress)`` streams its messages; the reader owns what reading finds:
    ``problems`` (those of resolving the bag first), ``topics`` (name: :class:`TopicInfo` with
    counts), ``undecompressed`` (message-compressed messages that did not decompress) and
    ``store``, its own type store (Jazzy's types and the package's; a bag's embedded schemas
    are registered into it, never into another bag's). The bag's description stays as
    :func:`open_bag` resolved it (``path``, ``storage``, ``files``, ``size``, ...).

    Raises:
        BagError: on entering, the path is not a bag at all.
    """

    def __init__(self, path, store=None) -> None:
        self._path = path
        self._store = store
        self.bag: Optional[Bag] = None
        self.problems: List[BagProblem] = []
        self.topics: Dict[str, TopicInfo] = {}
        self.undecompressed = 0
        self._open: List[Iterator] = []

    def __enter__(self) -> "BagReader":
        self.bag = open_bag(self._path)
        self.problems = list(self.bag.problems)
        if self._store is None:
            from .typestore import fresh_typestore
            self._store = fresh_typestore()
        return self

    def __exit__(self, *exc) -> None:
        for it in self._open:            # a stream left half read closes its files now
            try:
                it.close()
            except ValueError:           # running in a read-ahead thread, which closes it
                pass
        self._open.clear()

    @property
    def store(self):
        """The reader's own type store."""
        return self._store

    # the bag's description, read-only
    path = property(lambda self: self.bag.path)
    storage = property(lambda self: self.bag.storage)
    files = property(lambda self: self.bag.files)
    size = property(lambda self: self.bag.size)
    compression_mode = property(lambda self: self.bag.compression_mode)
    listed = property(lambda self: self.bag.listed)

    def batches(self, wanted: Optional[Callable[[str, str], bool]] = None,
                progress: Optional[Callable[[int], None]] = None) -> Iterator[RawBatch]:
        """Stream the messages, file by file and chunk by chunk, as :class:`RawBatch`
        (``wanted(topic, msgtype)`` selects topics; ``progress(bytes)`` is told how far it
        got); fills :attr:`topics` and :attr:`problems` as it goes."""
        if self.bag is None:
            raise RuntimeError("BagReader.batches outside its 'with' block")
        it = _batches(self, wanted, progress)
        self._open.append(it)
        return it


def open_bag(path) -> Bag:
    """Resolve ``path`` to its storage files.

    The storage files named in ``metadata.yaml`` are resolved as rosbag2 does and must lie
    inside the bag directory (no absolute paths, no ``..``, no links out of it); they are taken
    once each (see :mod:`.layout`). Without a usable ``metadata.yaml`` the storage files are
    found by name, and must be the parts of one recording.

    Raises:
        BagError: the path does not exist, is no regular file or directory (a FIFO, a
            device), holds no rosbag2 storage file (or none of those it lists), or holds
            several separate bags.
    """
    path = pathlib.Path(path)
    try:
        mode = path.stat().st_mode
    except FileNotFoundError:
        raise BagError("no such file or directory", path) from None
    except OSError as exc:
        raise BagError(f"cannot read: {exc.strerror}", path) from None
    if not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
        raise BagError("not a regular file or directory (a FIFO, socket or device?)", path)
    if stat.S_ISREG(mode):
        kind = _storage_suffix(path)
        if kind is None:
            raise BagError("not a rosbag2 bag (expected a directory, an .mcap or a .db3 file, "
                           "or one compressed with zstd)", path)
        return _sized(Bag(path=path, storage=kind, files=[path],
                          compression_mode="file" if path.suffix == ".zstd" else ""))
    return _open_directory(path)


def _open_directory(path: pathlib.Path) -> Bag:
    """A bag directory: the files metadata.yaml lists (see :mod:`.layout`), else the parts of
    one interrupted recording."""
    meta_path = path / "metadata.yaml"
    problems: List[BagProblem] = []
    meta = layout.Metadata()
    if meta_path.is_file():
        try:
            meta = layout.read_metadata(path, meta_path, problems)
        except (OSError, yaml.YAMLError, ValueError) as exc:
            problems.append(BagProblem(f"metadata.yaml is unreadable ({_why(exc)}): storage "
                                       "files found by name instead", meta_path, fatal=False))
        if meta.missing and not meta.files:
            raise BagError(f"metadata.yaml lists {_count(meta.missing, 'storage file')}, and "
                           f"none is there: {_missing(meta.missing)}", path)
        if meta.missing:
            problems.append(BagProblem(f"{_count(meta.missing, 'storage file')} listed in "
                                       f"metadata.yaml missing: {_missing(meta.missing)} (the "
                                       "other files are analysed)", path))
    files = meta.files
    if not files:
        try:
            files = sorted((p for p in path.iterdir()
                            if _storage_suffix(p) is not None and p.is_file()),
                           key=layout.part_order)
        except OSError as exc:
            raise BagError(f"cannot list the directory: {exc.strerror}", path) from None
        if not files:
            raise BagError("not a rosbag2 bag (no metadata.yaml and no .mcap or .db3 file)"
                           if not meta_path.is_file() else "not a rosbag2 bag (metadata.yaml "
                           "is unusable and there is no .mcap or .db3 file)", path)
        if not layout.one_recording(files):
            raise BagError(f"holds {len(files)} separate bags, not the parts of one recording "
                           f"({', '.join(f.name for f in files[:3])}"
                           f"{', ...' if len(files) > 3 else ''}): analyse them one by one, or "
                           "name the directory to 'analyze' as a directory of bags", path)
        if not meta_path.is_file():
            problems.append(BagProblem("metadata.yaml is missing (the recording did not "
                                       "finish?): reading the storage files directly", path,
                                       fatal=False))
    kind = meta.storage or _storage_suffix(files[0])
    info = meta.info
    mode = str(info.get("compression_mode") or "").lower()
    if any(f.suffix == ".zstd" for f in files):
        mode = "file"
    fmt = str(info.get("compression_format") or "zstd").lower()
    if mode and fmt not in compression.FORMATS:
        raise BagError(f"compressed with {fmt!r}, which rosbag2 Jazzy does not write (zstd "
                       "only)", path)
    bag = Bag(path=path, storage=kind, files=files, problems=problems, compression_mode=mode,
              listed=meta.listed_topics)
    return _sized(bag)


def _count(items, what: str) -> str:
    return f"{len(items)} {what}{'s' if len(items) != 1 else ''}"


def _missing(paths) -> str:
    shown = ", ".join(str(p) for p in paths[:2])
    return shown + (f" and {len(paths) - 2} more" if len(paths) > 2 else "")


def _why(exc: Exception) -> str:
    text = getattr(exc, "strerror", None) or (str(exc).splitlines() or [type(exc).__name__])[0]
    return text[:200]


def _sized(bag: Bag) -> Bag:
    bag.size = sum(f.stat().st_size for f in bag.files)
    return bag


def _batches(bag: "BagReader", wanted: Optional[Callable[[str, str], bool]] = None,
             progress: Optional[Callable[[int], None]] = None) -> Iterator[RawBatch]:
    """:meth:`BagReader.batches` (``bag``: the reader, whose state the parts below fill)."""
    done = 0
    for number, f in enumerate(bag.files):
        base = done
        tell = (lambda n, b=base: progress(b + n)) if progress else None
        pieces = (_file_compressed(bag, f, wanted, tell) if f.suffix == ".zstd"
                  else _uncompressed(bag, f, f, wanted, tell))
        for batch in pieces:
            batch.group = (number << 40) | batch.group      # pieces of the next file come later
            yield batch
        done += f.stat().st_size
        if progress:
            progress(done)


def _file_compressed(bag: "BagReader", f: pathlib.Path, wanted, tell) -> Iterator[RawBatch]:
    """A zstd-compressed storage file: read from a bounded temporary copy, reported as ``f``."""
    try:
        with compression.decompressed_file(f) as plain:
            yield from _uncompressed(bag, plain, f, wanted, None)
    except compression.CompressionError as exc:
        bag.problems.append(BagProblem(str(exc), f))
    except OSError as exc:
        bag.problems.append(BagProblem(f"cannot decompress: {exc.strerror or exc}", f))


def _uncompressed(bag: "BagReader", f: pathlib.Path, shown: pathlib.Path, wanted, tell
                  ) -> Iterator[RawBatch]:
    reader = _mcap_batches if f.suffix == ".mcap" else _sqlite_batches
    before = len(bag.problems)
    for batch in reader(bag, f, wanted, tell):
        if compression.is_message_compressed(batch):
            batch, bad = compression.decompress_messages(batch)
            bag.undecompressed += bad
        yield batch
    if shown != f:                  # problems name the file the user has, not the copy
        for p in bag.problems[before:]:
            p.path = str(shown)


def _mcap_batches(bag: "BagReader", path, wanted, progress) -> Iterator[RawBatch]:
    state = mcap_scan.McapScan(path=pathlib.Path(path))
    try:
        yield from _mcap_scan_batches(bag, path, wanted, progress, state)
    finally:
        bag.problems.extend(p for p in state.problems if str(p) not in map(str, bag.problems))


def _mcap_scan_batches(bag: "BagReader", path, wanted, progress, state) -> Iterator[RawBatch]:
    for state, raw in mcap_scan.scan(path, progress, state):
        group = state.group
        for b in raw:
            ch = state.channels.get(b.channel)
            if ch is None:
                bag.problems.append(BagProblem(f"messages of unknown channel {b.channel}", path))
                continue
            info = bag.topics.get(ch.topic)
            if info is None:
                info = bag.topics[ch.topic] = TopicInfo(ch.topic, ch.schema_name, ch.schema_data)
            info.count += len(b.log_time)
            if wanted is None or wanted(ch.topic, ch.schema_name):
                yield RawBatch(ch.topic, ch.schema_name, b.log_time, b.offset, b.size, b.buffer,
                               group)


SQL_BATCH = 10_000          # messages of one id range at most (cache-sized pieces)
SQL_BATCH_BYTES = 32 << 20  # and about this many bytes


def _sqlite_batches(bag: "BagReader", path, wanted, progress) -> Iterator[RawBatch]:
    notes: List[str] = []
    try:
        with sqlite_file.connect(path, notes) as conn:
            bag.problems.extend(BagProblem(n, path, fatal=False) for n in notes)
            yield from _sqlite_rows(bag, conn, path, wanted, progress)
    except OSError as exc:
        bag.problems.append(BagProblem(f"cannot read: {exc.strerror or exc}", path))


def _sqlite_rows(bag: "BagReader", conn, path, wanted, progress) -> Iterator[RawBatch]:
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
