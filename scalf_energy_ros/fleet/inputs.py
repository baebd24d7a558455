"""What the BAG arguments of ``scalf-energy analyze`` name, in the order given.

A BAG is a bag (a directory with ``metadata.yaml`` or the storage files of one recording, or
an ``.mcap``/``.db3`` file), a directory of bags (searched below, depth-first in name order,
not into a bag and not through symbolic links to directories; loose storage files of several
recordings are a bag each), a glob (``fleet/*/2026-12-*``, ``**`` recursive) or ``@FILE``,
a list of BAGs one per line (blank lines and ``#`` comments skipped; relative paths are
relative to the list file's directory). A bag named twice is analysed once. Every rule is
bounded: a tired operator's ``@`` list of the whole disk ends with a clear message, not a hang.
"""
from __future__ import annotations

import glob
import os
import pathlib
from dataclasses import dataclass, field
from typing import List

from ..bag.reader import storage_of
from ..errors import ScalfError

MAX_BAGS = 100_000           # bags in one run
MAX_DEPTH = 8                # directory levels searched below a BAG directory
MAX_LIST_BYTES = 16 << 20    # an @list file
MAX_LINE = 4096              # characters of one line of an @list file
GLOB_CHARS = set("*?[")


class InputError(ScalfError):
    """A BAG argument that names nothing analysable (one line, exit 2)."""


@dataclass(frozen=True)
class BagRef:
    """One bag: its name as the reports show it (as given, or found below what was given) and
    its absolute path (what a worker in another directory opens)."""

    name: str
    path: str


@dataclass
class Inputs:
    """The bags to analyse, in order, with notes about what was skipped."""

    bags: List[BagRef] = field(default_factory=list)
    notes: List[str] = field(default_factory=list)


def is_storage_file(path: pathlib.Path) -> bool:
    """An ``.mcap`` or ``.db3`` file (zstd-compressed or not): the bag reader's rule."""
    return storage_of(path) is not None


def is_bag_dir(path: pathlib.Path) -> bool:
    """A rosbag2 bag directory: ``metadata.yaml``, or storage files directly in it that are
    the parts of one recording (other loose storage files are bags each, see bag/layout.py)."""
    from ..bag.layout import one_recording
    try:
        if (path / "metadata.yaml").is_file():
            return True
        files = [p for p in path.iterdir() if p.is_file() and is_storage_file(p)]
    except OSError:
        return False
    return bool(files) and one_recording(files)


def expand(args: List[str], cwd: pathlib.Path | None = None) -> Inputs:
    """The bags named by ``args`` (see the module's doc).

    Raises:
        InputError: an argument that exists as nothing analysable, a glob matching nothing, an
            unreadable or oversized list, a directory with no bag in it, more than MAX_BAGS.
    """
    out = Inputs()
    seen = set()
    cwd = pathlib.Path(cwd or os.getcwd())

    def add(path: pathlib.Path, quiet: bool = False) -> None:
        absolute = path if path.is_absolute() else cwd / path
        key = os.path.realpath(absolute)
        if key in seen:
            if not quiet:               # a glob through a link finds a bag many times
                out.notes.append(f"{path}: named twice, analysed once")
            return
        if len(out.bags) >= MAX_BAGS:
            raise InputError(f"more than {MAX_BAGS} bags: split the run")
        seen.add(key)
        out.bags.append(BagRef(str(path), os.path.normpath(str(absolute))))

    for arg in args:
        if arg.startswith("@"):
            for entry, base in _list_file(pathlib.Path(arg[1:]), cwd, arg):
                _one(entry, base, cwd, add, from_list=arg)
        else:
            _one(arg, None, cwd, add, notes=out.notes)
    return out


def _one(arg: str, base, cwd: pathlib.Path, add, from_list: str = "", notes=None) -> None:
    """``base``: the list file's directory (as given) for an entry of a list, else None."""
    where = f"{from_list}: " if from_list else ""
    path = pathlib.Path(arg) if base is None or os.path.isabs(arg) else base / arg
    full = path if path.is_absolute() else cwd / path
    if not os.path.lexists(full) and GLOB_CHARS & set(arg):
        matches = []
        for m in glob.iglob(str(full), recursive=True):
            matches.append(m)
            if len(matches) > 10 * MAX_BAGS:
                raise InputError(f"{where}{arg}: matches more than {10 * MAX_BAGS} paths")
        if not matches:
            raise InputError(f"{where}{arg}: matches no file or directory")
        found, skipped = 0, 0
        for m in sorted(matches):
            rel = pathlib.Path(m)
            if not path.is_absolute():
                rel = rel.relative_to(cwd)
            try:
                _path(rel, cwd, lambda p, quiet=True: add(p, quiet=True), where)
                found += 1
            except InputError:
                skipped += 1            # a README beside the bags: not what the glob meant
        if not found:
            raise InputError(f"{where}{arg}: matches no rosbag2 bag")
        if skipped and notes is not None:
            notes.append(f"{arg}: {skipped} of its {len(matches)} matches are not bags, skipped")
        return
    _path(path, cwd, add, where)


def _path(path: pathlib.Path, cwd: pathlib.Path, add, where: str) -> None:
    """A bag as itself; a directory of bags as the bags below it; anything else as itself
    (``analyze_bag`` then says what is wrong with it, in its row)."""
    full = path if path.is_absolute() else cwd / path
    if full.is_dir() and not is_bag_dir(full):
        found = list(_bags_below(full, str(path), where))
        if not found:
            raise InputError(f"{where}{path}: not a rosbag2 bag, nor a directory of bags (no "
                             f"metadata.yaml, .mcap or .db3 file within {MAX_DEPTH} levels)")
        for bag in found:
            add(path / bag.relative_to(full), quiet=True)
        return
    add(path)


def _bags_below(root: pathlib.Path, given: str, where: str, depth: int = 0):
    try:
        children = sorted(root.iterdir(), key=lambda p: p.name)
    except OSError as exc:
        raise InputError(f"{where}{given}: cannot list {root}: {exc.strerror}") from None
    for child in children:
        if child.is_symlink() and child.is_dir():
            continue                        # no loops through links
        if child.is_file() and is_storage_file(child):
            yield child
        elif child.is_dir():
            if is_bag_dir(child):
                yield child
            elif depth + 1 < MAX_DEPTH:
                yield from _bags_below(child, given, where, depth + 1)


def _list_file(listed: pathlib.Path, cwd: pathlib.Path, given: str):
    """(entry, directory it is relative to, as given) of each line of an @list file."""
    path = listed if listed.is_absolute() else cwd / listed
    try:
        if not path.is_file():
            raise InputError(f"{given}: no such list file" if not path.exists()
                             else f"{given}: not a regular file")
        if path.stat().st_size > MAX_LIST_BYTES:
            raise InputError(f"{given}: larger than {MAX_LIST_BYTES >> 20} MiB")
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{given}: not UTF-8 text") from None
    except OSError as exc:
        raise InputError(f"{given}: cannot read: {exc.strerror}") from None
    base = listed.parent
    for number, line in enumerate(text.splitlines(), 1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        if len(line) > MAX_LINE or "\0" in line:
            raise InputError(f"{given}:{number}: not a path (over {MAX_LINE} characters or NUL)")
        if line.startswith("@"):
            raise InputError(f"{given}:{number}: a list inside a list is not followed")
        yield line, base
