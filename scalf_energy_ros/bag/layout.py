"""What a bag directory holds: its ``metadata.yaml``, the storage files it lists, and whether
loose storage files are the parts of one recording.

* Listed paths are resolved as rosbag2 resolves them: relative to the bag directory from
  metadata version 4 on, relative to its parent before (such paths start with the bag's own
  directory name). A path that does not exist there is looked for by its file name in the bag
  directory (as rosbags reads it, and as reindexed bags need); a file found neither way is
  missing and named by the path rosbag2 would open.
* Without ``metadata.yaml`` (a recording that was killed), the storage files are one recording
  only if they look like its parts: one storage kind and rosbag2's names ``<name>_<n>.<ext>``
  with one ``<name>``. Other loose files (two bags copied into one folder, rosbag2's own
  ``only_topics.mcap`` beside ``only_services.mcap``) are separate bags, never merged.
"""
from __future__ import annotations

import pathlib
import re
from dataclasses import dataclass, field
from typing import Dict, List, Optional

from ..yamlio import safe_load
from .errors import BagProblem

MAX_METADATA_BYTES = 16 << 20   # a metadata.yaml larger than this is not read
STORAGE_IDS = {"mcap": "mcap", "sqlite3": "sqlite3"}
SERIALIZATION = "cdr"
_PART = re.compile(r"^(?P<name>.*)_(?P<index>\d+)\.(?P<ext>mcap|db3)(?:\.zstd)?$")


@dataclass
class Metadata:
    """What ``metadata.yaml`` says, checked."""

    storage: Optional[str] = None
    files: List[pathlib.Path] = field(default_factory=list)     # resolved, existing
    missing: List[pathlib.Path] = field(default_factory=list)   # resolved as rosbag2 would
    info: dict = field(default_factory=dict)
    listed_topics: Dict[str, str] = field(default_factory=dict)  # topic: type


def read_metadata(path: pathlib.Path, meta: pathlib.Path, problems: List[BagProblem]) -> Metadata:
    """Parse and resolve ``meta`` of the bag directory ``path``.

    Raises:
        OSError, yaml.YAMLError, ValueError: the file cannot be used at all.
    """
    if meta.stat().st_size > MAX_METADATA_BYTES:
        raise ValueError(f"larger than {MAX_METADATA_BYTES >> 20} MiB")
    doc = safe_load(meta.read_text(errors="replace"))
    info = doc.get("rosbag2_bagfile_information") if isinstance(doc, dict) else None
    if not isinstance(info, dict):
        raise ValueError("no rosbag2_bagfile_information mapping")
    listed = info.get("relative_file_paths", [])
    if not isinstance(listed, list) or not all(isinstance(f, str) for f in listed):
        raise ValueError("relative_file_paths is not a list of file names")
    version = info.get("version")
    version = version if isinstance(version, int) else 9
    out = Metadata(storage=STORAGE_IDS.get(info.get("storage_identifier")), info=info,
                   listed_topics=_listed_topics(info))
    root = path.resolve()
    base = root if version >= 4 else root.parent
    seen, outside = set(), []
    for name in listed:
        candidate = pathlib.Path(name)
        if candidate.is_absolute():
            outside.append(name)
            continue
        resolved = (base / candidate).resolve()
        by_name = (root / candidate.name).resolve()
        found = next((p for p in (resolved, by_name) if p.is_relative_to(root) and p.is_file()),
                     None)
        if found is None and not resolved.is_relative_to(root):
            outside.append(name)
            continue
        target = found or resolved
        if target in seen:
            continue                    # listed twice: read once
        seen.add(target)
        (out.files if found else out.missing).append(target)
    if outside:
        shown = outside[0] if len(outside[0]) <= 80 else outside[0][:80] + "..."
        problems.append(BagProblem(f"metadata.yaml names {len(outside)} file(s) outside the bag "
                                   f"directory (e.g. {shown!r}): ignored", meta, fatal=False))
    formats = sorted({f for f in _serialization_formats(info) if f != SERIALIZATION})
    if formats:
        problems.append(BagProblem(
            f"metadata.yaml gives serialization_format {', '.join(map(repr, formats))}, not "
            f"{SERIALIZATION!r}: read as CDR (what does not decode is counted)", meta,
            fatal=False))
    return out


def one_recording(files: List[pathlib.Path]) -> bool:
    """Whether loose storage files (no metadata.yaml) are the parts of one recording."""
    if len(files) <= 1:
        return True
    parts = [_PART.match(f.name) for f in files]
    return (all(parts) and len({(m["name"], m["ext"]) for m in parts}) == 1
            and len({int(m["index"]) for m in parts}) == len(parts))


def part_order(path: pathlib.Path):
    """Sort key of a recording's parts: by index (``x_10`` after ``x_9``), then by name."""
    m = _PART.match(path.name)
    return (int(m["index"]) if m else -1, path.name)


def _listed_topics(info: dict) -> Dict[str, str]:
    """{topic: type} of metadata.yaml's topics_with_message_count (ignoring what is malformed)."""
    out: Dict[str, str] = {}
    for meta in _topic_metadata(info):
        if isinstance(meta.get("name"), str):
            out[meta["name"]] = str(meta.get("type", ""))
    return out


def _serialization_formats(info: dict) -> List[str]:
    return [str(m["serialization_format"]) for m in _topic_metadata(info)
            if m.get("serialization_format") not in (None, "")]


def _topic_metadata(info: dict) -> List[dict]:
    entries = info.get("topics_with_message_count") or []
    if not isinstance(entries, list):
        return []
    return [e["topic_metadata"] for e in entries
            if isinstance(e, dict) and isinstance(e.get("topic_metadata"), dict)]
