"""A node's process: the ament prefix, SIGINT/SIGTERM without tracebacks, one executor, a
clean shutdown (exit 0) and one error line for a bad configuration (exit 2)."""
from __future__ import annotations

import faulthandler
import gc
import os
import signal
import sys
from typing import Callable, Iterable, List, Optional

from rclpy.node import Node

from ..errors import ScalfError


def ensure_ament_prefix() -> None:
    """In a plain virtualenv (no ``setup.bash``), let ament lookups find the venv's share/."""
    if "AMENT_PREFIX_PATH" not in os.environ:
        os.environ["AMENT_PREFIX_PATH"] = sys.prefix


def settle_gc() -> None:
    """After start-up, move every object alive into the collector's permanent generation.

    rclpy, numpy and the model leave ~10^5 long-lived objects; a full collection walks them
    all and stalls a callback for milliseconds (the p99 of benchmarks/live.py went from x7.6
    to x1.35 of the relay's). Objects are still freed when unreferenced; only the cycle
    collector stops re-scanning what start-up made.
    """
    gc.collect()
    gc.freeze()


def _name(factories) -> str:
    return ", ".join(getattr(f, "NODE_NAME", getattr(f, "__name__", "node")) for f in factories)


class StopSignals:
    """SIGINT and SIGTERM set a flag instead of tearing rclpy down under running callbacks.

    rclpy's own handler shuts the context down at once: a timer that fires in between then
    publishes on an invalid context, or the executor fails to build its wait set, and the node
    dies with a traceback. Here the loop sees the flag, leaves, and the nodes are destroyed
    before the context is shut down: exit 0, no traceback.

    ``deadline`` (s, None: none): how long stopping may take. The first stop signal arms
    Python's ``faulthandler`` watchdog, a thread of its own that needs neither the GIL nor the
    main thread: if the process still runs ``deadline`` s later (stuck in the middleware's
    teardown, say), it prints ``Timeout (0:00:15)!`` and every thread's stack to stderr and
    exits with status 1, instead of hanging until somebody kills it.
    """

    def __init__(self, deadline: Optional[float] = None) -> None:
        self.stopped = False
        self.signal: Optional[int] = None
        self.deadline = deadline
        self._old = {}

    def __enter__(self) -> "StopSignals":
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._old[sig] = signal.signal(sig, self._handler)
        return self

    def _handler(self, signum, frame) -> None:  # noqa: ARG002
        if not self.stopped and self.deadline is not None:
            faulthandler.dump_traceback_later(self.deadline, exit=True)
        self.stopped = True
        self.signal = signum

    def __exit__(self, *exc) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)


# How long a node may take to stop after SIGINT/SIGTERM (destroying its entities, closing a
# bag, the middleware's teardown) before the watchdog ends it (see StopSignals).
STOP_DEADLINE = 15.0


def events_executor():
    """rclpy's EventsExecutor (Jazzy's ``rclpy.experimental``): it dispatches every queued
    message and timer without rebuilding a wait set for each, where the SingleThreadedExecutor
    spends about half of a 500 Hz publisher's CPU (docs/performance.md)."""
    from rclpy.experimental import EventsExecutor
    return EventsExecutor()


def spin_nodes(factories: Iterable[Callable[[], Node]], args=None, events: bool = False,
               before_destroy: Optional[Callable[[Node], None]] = None) -> int:
    """rclpy.init, create the nodes, spin one executor until SIGINT/SIGTERM, and shut down
    cleanly (exit 0); an invalid configuration or parameter is one line and exit 2.

    ``before_destroy(node)``: called for each node after spinning, before it is destroyed
    (the context is still up: a node may still send one bounded request).

    ``events``: rclpy's EventsExecutor (Jazzy's ``rclpy.experimental``), which dispatches
    every queued message without rebuilding a wait set per callback: for a node whose timer
    work must not make its subscriptions queue up on a busy machine."""
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    ensure_ament_prefix()
    nodes: List[Node] = []
    status = 0
    with StopSignals(STOP_DEADLINE) as stop:
        try:
            rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        except Exception as exc:  # noqa: BLE001 - rcl's parser refused the command line
            # (a remap such as `-r __ns:=robot1` without its slash): rcl has logged why
            print(f"{_name(factories)}: error: invalid ROS arguments: "
                  f"{str(exc).splitlines()[0][:300]}", file=sys.stderr)
            return 2
        executor = events_executor() if events else SingleThreadedExecutor()
        try:
            for make in factories:
                node = make()
                nodes.append(node)
                executor.add_node(node)
            settle_gc()
            while not stop.stopped and rclpy.ok():
                executor.spin_once(timeout_sec=0.1)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        except ScalfError as exc:    # invalid configuration or parameters (a bug: a traceback)
            print(f"{_name(factories)}: error: {exc}", file=sys.stderr)
            status = 2
        finally:
            executor.shutdown(timeout_sec=1.0)
            for node in nodes:
                if before_destroy is not None and rclpy.ok():
                    try:
                        before_destroy(node)      # a last word on the bus (bounded by the node)
                    except Exception as exc:  # noqa: BLE001 - stopping must go on
                        print(f"{_name(factories)}: while stopping: {exc}", file=sys.stderr)
                node.destroy_node()
            rclpy.try_shutdown()
    return status
