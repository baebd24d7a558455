"""``scalf-energy record``: record the package's topics into a rosbag2 bag."""
from __future__ import annotations

import os
import pathlib

from ..bag.storage import STORAGES
from ..model.ranges import RANGES
from .common import ruled, seconds


def register(sub) -> None:
    """Add the sub-command."""
    p = sub.add_parser("record", help="record topics into a rosbag2 bag (MCAP or sqlite3)",
                       description="Record until --duration or Ctrl-C/SIGTERM; no message "
                                   "received is lost, and a hard kill loses at most 0.5 s.")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="bag directory to create (new; its parent must exist)")
    p.add_argument("--topics", nargs="*", default=None, metavar="TOPIC",
                   help="topics (default: the package's; give none for every known type)")
    p.add_argument("--duration", type=seconds(0.0, 1e7, open_low=True), default=None,
                   metavar="S", help="seconds to record, > 0 (default: until Ctrl-C or SIGTERM)")
    p.add_argument("--storage", choices=STORAGES, default="mcap",
                   help="storage plugin (default mcap)")
    p.add_argument("--flush-interval", type=ruled("flush_interval"), default=0.5,
                   metavar="S",
                   help="seconds between durability points: what a hard kill can lose, in "
                        f"{RANGES['flush_interval'].text()} (default 0.5)")
    p.set_defaults(func=run)


def run(args) -> int:
    """Record."""
    from ..nodes.bag_recorder import BagRecorder, run_recorder
    from .common import fail
    out = pathlib.Path(args.out)
    if out.exists():
        return fail(f"{out} exists already: choose a new bag directory")
    if not out.absolute().parent.is_dir():
        return fail(f"{out}: its parent directory {out.absolute().parent} does not exist "
                    "(create it first: a mistyped path would otherwise be created)")
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    topics = args.topics

    def make():
        node = BagRecorder(out=str(out), topics=[""] if topics == [] else topics,
                           storage=args.storage)
        node.set_flush_interval(args.flush_interval)
        return node

    writer = run_recorder(make, args.duration)
    counts = ", ".join(f"{t} {n}" for t, n in sorted(writer.counts.items()))
    print(f"recorded {writer.total} messages to {out} ({args.storage}): {counts or 'none'}")
    if writer.total == 0:
        import sys
        print(f"scalf-energy: warning: nothing arrived on the topics recorded (ROS_DOMAIN_ID "
              f"{os.environ.get('ROS_DOMAIN_ID', '0')}): is the robot up, on this domain and "
              "reachable (ROS_AUTOMATIC_DISCOVERY_RANGE)?", file=sys.stderr)
    return 0
