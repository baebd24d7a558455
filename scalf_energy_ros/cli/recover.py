"""``scalf-energy recover``: rebuild a complete bag from an interrupted or damaged one."""
from __future__ import annotations

import pathlib

from .common import fail


def register(sub) -> None:
    """Add the sub-command."""
    p = sub.add_parser("recover", help="rebuild a complete bag from what an interrupted "
                                       "recording left on disk",
                       description="Read every readable message (no metadata.yaml, MCAP cut "
                                   "mid-chunk, uncommitted sqlite3) and write a new bag.")
    p.add_argument("bag", metavar="BAG", help="the damaged bag (directory or file)")
    p.add_argument("--out", required=True, metavar="DIR", help="new bag directory")
    p.add_argument("--storage", choices=("mcap", "sqlite3"), default="mcap")
    p.set_defaults(func=run)


def run(args) -> int:
    """Copy every readable message into a new bag."""
    from ..bag import reader
    from ..bag.errors import BagError
    from ..bag.typestore import register_embedded, typestore
    from ..bag.writer import DurableBagWriter
    out = pathlib.Path(args.out)
    if out.exists():
        return fail(f"{out} exists already: choose a new bag directory")
    try:
        bag = reader.open_bag(args.bag)
    except BagError as exc:
        return fail(str(exc))
    store = typestore()
    writer = DurableBagWriter(out, args.storage, flush_interval=1e9)
    skipped = set()
    try:
        for batch in reader.batches(bag):
            info = bag.topics[batch.topic]
            if not register_embedded(store, info.msgtype, info.msgdef):
                skipped.add(f"{batch.topic} ({info.msgtype})")
                continue
            writer.add_topic(batch.topic, info.msgtype)
            for i in range(len(batch)):
                writer.write(batch.topic, int(batch.log_time[i]), batch.message(i))
    finally:
        writer.close()
    for p in bag.problems:
        print(f"found: {p}")
    if skipped:
        print("skipped topics of unknown type: " + ", ".join(sorted(skipped)))
    print(f"recovered {writer.total} messages into {out}")
    return 0
