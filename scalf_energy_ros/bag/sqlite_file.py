"""Open a rosbag2 sqlite3 file for reading without writing anything beside it.

SQLite's plain read-only mode still needs a ``-shm`` file for a database in WAL mode: on
read-only storage it fails ("unable to open database file"), on writable storage it creates
``-shm``/``-wal`` files beside the user's bag. So the file is opened with the URI parameter
``immutable=1`` (no lock, no shared memory, nothing written), its path percent-quoted (a ``#``,
``?`` or ``%`` in a file name would otherwise end the path and open another file).

``immutable`` reads the database file alone. A recording killed in WAL mode (rosbag2's
``resilient`` preset) can leave committed messages in ``<file>-wal`` only; when that file is
there and not empty, the database and its log are copied into a private temporary directory
and read there, where SQLite may apply the log (a note says so; the copy is removed).
"""
from __future__ import annotations

import contextlib
import pathlib
import shutil
import sqlite3
import tempfile
from typing import Iterator, Optional

WAL_NOTE = "the recording left a write-ahead log: read from a temporary copy with the log applied"


def uri(path: pathlib.Path) -> str:
    """The read-only, immutable URI of ``path`` (absolute, percent-quoted)."""
    return pathlib.Path(path).resolve().as_uri() + "?mode=ro&immutable=1"


def wal_of(path: pathlib.Path) -> Optional[pathlib.Path]:
    """The non-empty write-ahead log beside ``path``, if there is one."""
    wal = path.with_name(path.name + "-wal")
    try:
        return wal if wal.is_file() and wal.stat().st_size > 0 else None
    except OSError:
        return None


@contextlib.contextmanager
def connect(path: pathlib.Path, notes: list) -> Iterator[sqlite3.Connection]:
    """A connection that reads ``path`` (and its write-ahead log, see the module's doc).

    Raises:
        sqlite3.DatabaseError: not a database; OSError: the copy could not be made.
    """
    path = pathlib.Path(path)
    wal = wal_of(path)
    if wal is None:
        conn = sqlite3.connect(uri(path), uri=True)
        try:
            yield conn
        finally:
            conn.close()
        return
    with tempfile.TemporaryDirectory(prefix="scalf_db3_") as tmp:
        copy = pathlib.Path(tmp) / "bag.db3"
        shutil.copyfile(path, copy)
        shutil.copyfile(wal, copy.with_name(copy.name + "-wal"))
        notes.append(WAL_NOTE)
        conn = sqlite3.connect(str(copy))
        try:
            yield conn
        finally:
            conn.close()
