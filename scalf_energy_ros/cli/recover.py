"""``scalf-energy recover``: rebuild a complete bag from an interrupted or damaged one."""
from __future__ import annotations

import pathlib

from ..bag.storage import STORAGES
from .common import fail


def register(sub) -> None:
    """Add the sub-command."""
    p = sub.add_parser("recover", help="rebuild a complete bag from what an interrupted "
                                       "recording left on disk",
                       description="Read every readable message (no metadata.yaml, MCAP cut "
                                   "mid-chunk, uncommitted sqlite3) and write a new bag.")
    p.add_argument("bag", metavar="BAG", help="the damaged bag (directory or file)")
    p.add_argument("--out", required=True, metavar="DIR", help="new bag directory")
    p.add_argument("--storage", choices=STORAGES, default="mcap",
                   help="storage of the recovered bag (default mcap)")
    p.set_defaults(func=run)


def run(args) -> int:
    """Copy every readable message into a new bag, in log-time order."""
    from ..bag.merge import WINDOW_NS
    from ..bag.recovery import recover
    out = pathlib.Path(args.out)
    if out.exists():
        return fail(f"{out} exists already: choose a new bag directory")
    import shutil
    try:
        done = recover(args.bag, out, args.storage)   # BagError/OSError: one line in main
    except BaseException:                             # not a bag, Ctrl-C: no new bag left
        shutil.rmtree(out, ignore_errors=True)
        raise
    if done.written == 0:                             # an empty bag is no recovery
        shutil.rmtree(out, ignore_errors=True)
        why = "; ".join([str(p) for p in done.problems[:3]]
                        + ([f"topics without a definition: {', '.join(sorted(done.skipped_topics))}"]
                           if done.skipped_topics else []))
        return fail(f"{args.bag}: no complete message could be recovered"
                    + (f" ({why})" if why else " (the file holds none)"))
    for p in done.problems:
        print(f"note: {p}")
    if done.skipped_topics:
        print("note: skipped topics whose type has no definition in the bag or the package: "
              + ", ".join(sorted(done.skipped_topics)))
    if done.late:
        print(f"note: {done.late} message(s) were stored more than {WINDOW_NS * 1e-9:g} s of "
              "log time out of place: written after later ones")
    print(f"recovered {done.written} messages into {out} (in log-time order)")
    return 0
