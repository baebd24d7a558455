"""``scalf-energy dashboard``: the robot's energy on a web page, live (the energy_dashboard node)."""
from __future__ import annotations

import os
import re

NAMESPACE = re.compile(r"^/?([A-Za-z_][A-Za-z0-9_]*)(/[A-Za-z_][A-Za-z0-9_]*)*$|^/$")


def register(sub) -> None:
    """Add the sub-command."""
    from ..nodes.parameters import ENERGY_DASHBOARD, by_name
    params = by_name(ENERGY_DASHBOARD)
    p = sub.add_parser("dashboard", help="serve a live web page of the robot's energy",
                       description="Subscribe to the robot's energy topics and serve one page "
                                   "that updates live (docs/dashboard.md). Read-only; Ctrl-C "
                                   "stops it.")
    p.add_argument("--port", type=int, default=params["port"].default, metavar="PORT",
                   help=f"TCP port (default {params['port'].default}; 0: any free port)")
    p.add_argument("--bind", default=params["bind"].default, metavar="ADDRESS",
                   help="address to listen on (default 127.0.0.1: this machine only; "
                        "0.0.0.0 for a tablet on the robot's network, warned about)")
    p.add_argument("--namespace", default="/", metavar="NS",
                   help="the robot's namespace, as its nodes run in (default /)")
    p.add_argument("--update-rate", type=float, default=params["update_rate"].default,
                   metavar="HZ", help=f"updates a second to each browser (default "
                                      f"{params['update_rate'].default:g})")
    p.add_argument("--foxglove", type=int, default=None, metavar="PORT",
                   help="also serve the Foxglove WebSocket protocol on PORT, same address "
                        "(the Foxglove app opens the topics live; 0: any free port)")
    p.set_defaults(func=run)


def run(args) -> int:
    """Serve until Ctrl-C or SIGTERM."""
    from .common import fail
    if args.foxglove is not None and not 0 <= args.foxglove <= 65535:
        return fail(f"--foxglove {args.foxglove}: must be a TCP port, 0-65535")
    if not NAMESPACE.match(args.namespace) or len(args.namespace) > 200:
        return fail(f"--namespace {args.namespace[:80]!r} is not a ROS namespace (e.g. /robot1)")
    from ..nodes.energy_dashboard import EnergyDashboard
    from ..nodes.process import spin_nodes
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    ns = "/" + args.namespace.strip("/")
    ros_args = ["scalf-energy", "--ros-args", "-r", f"__ns:={ns}",
                "-p", f"port:={args.port}", "-p", f"bind:={args.bind}",
                "-p", f"update_rate:={float(args.update_rate)!r}"]
    if args.foxglove is not None:
        ros_args += ["-p", f"foxglove_port:={args.foxglove}"]

    def make():
        node = EnergyDashboard()
        print(f"energy dashboard of {ns} at {node.url} (Ctrl-C stops it)", flush=True)
        if node.foxglove_url:
            print(f"Foxglove WebSocket at {node.foxglove_url}", flush=True)
        return node
    make.NODE_NAME = EnergyDashboard.NODE_NAME
    return spin_nodes([make], args=ros_args)
