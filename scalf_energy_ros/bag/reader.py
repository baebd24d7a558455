"""Open a rosbag2 bag (MCAP or sqlite3), tolerantly, and stream its messages in batches.

A bag is a directory with ``metadata.yaml`` and its storage files, or one ``.mcap``/``.db3``
file. A missing ``metadata.yaml`` (a recording that was killed), a truncated or corrupted file
are reported as problems and everything readable is still returned; a path that is not a bag
raises :class:`BagError`.

In the rosbags manner, :class:`BagReader` is the context manager to read with: it resolves
the bag (:func:`open_bag`, a description that reading leaves as it is) and owns what reading
finds (the problems, the topics and their counts) and its own type store, so two bags read in
one process (a fleet worker's) never share what one of them registered. Each storage file is
read by the reader of its storage (:class:`.storage_mcap.McapStorage`,
:class:`.storage_sqlite.SqliteStorage`, picked by the file's suffix once a ``.zstd`` is
decompressed), which fills the ``BagReader``'s problems and topics.
"""
from __future__ import annotations

import pathlib
import stat
from dataclasses import dataclass, field
from typing import Callable, Dict, Iterator, List, Optional

import yaml

from . import compression, layout
from .batch import RawBatch, TopicInfo
from .errors import BagError, BagProblem
from .storage_mcap import McapStorage
from .storage_sqlite import SqliteStorage

# one reader per storage, by a file's suffix once any .zstd is removed
STORAGE_READERS = {r.suffix: r for r in (McapStorage, SqliteStorage)}
__all__ = ["Bag", "BagReader", "RawBatch", "TopicInfo", "open_bag"]


def storage_of(path: pathlib.Path) -> Optional[str]:
    """The storage of a file name (``"mcap"``, ``"sqlite3"``; None: not a storage file):
    ``x.mcap``, ``x.db3``, or zstd-compressed ``x.mcap.zstd``."""
    storage = STORAGE_READERS.get(compression.inner_suffix(path))
    return storage.storage if storage is not None else None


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
        """The reader's own type store, made when first asked for: the analysis decodes with
        the shared store of known types and never needs it (a second store costs ~8 ms to build)."""
        if self._store is None:
            from .typestore import fresh_typestore
            self._store = fresh_typestore()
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
        kind = storage_of(path)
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
                            if storage_of(p) is not None and p.is_file()),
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
    kind = meta.storage or storage_of(files[0])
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
    storage = STORAGE_READERS[f.suffix](bag)
    before = len(bag.problems)
    for batch in storage.batches(f, wanted, tell):
        if compression.is_message_compressed(batch):
            batch, bad = compression.decompress_messages(batch)
            bag.undecompressed += bad
        yield batch
    if shown != f:                  # problems name the file the user has, not the copy
        for p in bag.problems[before:]:
            p.path = str(shown)
