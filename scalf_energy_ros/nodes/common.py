"""What every node shares: robot parameters from config/, QoS profiles, time, the main loop."""
from __future__ import annotations

import faulthandler
import gc
import os
import signal
import sys
from typing import Callable, Dict, Iterable, List, Optional, Sequence

from builtin_interfaces.msg import Time
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)

from ..errors import ScalfError
from .parameters import Param, ParameterError, by_name
from ..model.config import load_params, robot_from_params
from ..model.params import RobotParameters

# High-rate sensor streams: best effort, volatile, a deep enough queue for bursts.
SENSOR_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=200,
                        reliability=ReliabilityPolicy.BEST_EFFORT,
                        durability=DurabilityPolicy.VOLATILE)
# Setpoints and estimates: reliable, volatile.
COMMAND_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=20,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
# Configuration (the active gait): reliable, transient local, so late joiners get it.
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)


def ensure_ament_prefix() -> None:
    """In a plain virtualenv (no ``setup.bash``), let ament lookups find the venv's share/."""
    if "AMENT_PREFIX_PATH" not in os.environ:
        os.environ["AMENT_PREFIX_PATH"] = sys.prefix


def float_range(lo: float, hi: float) -> List[FloatingPointRange]:
    """A continuous floating-point range for a descriptor."""
    return [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]


def describe(description: str, lo: Optional[float] = None, hi: Optional[float] = None,
             read_only: bool = False, dynamic: bool = False) -> ParameterDescriptor:
    """A ParameterDescriptor with an optional floating-point range."""
    d = ParameterDescriptor(description=description, read_only=read_only,
                            dynamic_typing=dynamic)
    if lo is not None and hi is not None:
        d.floating_point_range = float_range(lo, hi)
    return d


def descriptor(p: Param) -> ParameterDescriptor:
    """The ROS descriptor of a schema entry: description, range, choices, read-only."""
    d = ParameterDescriptor(description=p.description, read_only=not p.live)
    if p.type is float and p.lo is not None and p.hi is not None:
        d.floating_point_range = float_range(p.lo, p.hi)
    elif p.type is int and p.lo is not None and p.hi is not None:
        d.integer_range = [IntegerRange(from_value=int(p.lo), to_value=int(p.hi), step=1)]
    if p.choices:
        d.additional_constraints = "one of: " + ", ".join(p.choices)
    if not p.live:
        d.additional_constraints = (d.additional_constraints + "; " if p.choices else "") + \
            "read-only: restart the node to change it"
    return d


def declare_schema(node: Node, schema: Sequence[Param],
                   config: Optional[Dict[str, object]] = None,
                   overrides: Optional[Dict[str, object]] = None) -> Dict[str, object]:
    """Declare a node's parameters from its schema (``nodes.parameters``) and check the values
    it starts with (defaults, ``-p``, ``--params-file``) by the same table. ``overrides``
    replaces defaults (a node made in code, e.g. the recorder of ``scalf-energy record``).

    Returns:
        {name: value} as the node starts.

    Raises:
        ParameterError: a start-up value of the wrong type or out of range (one line).
    """
    from rclpy.exceptions import (InvalidParameterTypeException,
                                  InvalidParameterValueException,
                                  ParameterUninitializedException)
    config = config if config is not None else config_defaults()
    values = {}
    for p in schema:
        default = (overrides or {}).get(p.name)
        if default is None:
            default = p.default_from(config)
        if p.type is list and not default:
            default = Parameter.Type.STRING_ARRAY
        try:
            node.declare_parameter(p.name, default, descriptor(p))
        except (InvalidParameterValueException, InvalidParameterTypeException) as exc:
            text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise ParameterError(f"parameter {p.name}: {text}") from None
        try:
            value = node.get_parameter(p.name).value
        except ParameterUninitializedException:      # an empty list declared by its type
            value = []
        why = p.check(value)
        if why is not None:
            raise ParameterError(why)
        values[p.name] = value
    return values


def schema_check(schema: Sequence[Param], params) -> Optional[str]:
    """Why a set of ``rclpy.Parameter`` changes breaks the schema (None if it does not)."""
    table = by_name(schema)
    for param in params:
        entry = table.get(param.name)
        if entry is not None:
            why = entry.check(param.value)
            if why is not None:
                return why
    return None


def schema_validator(schema: Sequence[Param]):
    """An on-set-parameters callback that refuses what breaks the schema, with the reason."""
    def check(params) -> SetParametersResult:
        why = schema_check(schema, params)
        return result(why is None, why or "")
    return check


def config_defaults() -> Dict[str, object]:
    """The flat parameters of the installed config/scalf.yaml (the nodes' defaults)."""
    return load_params()


def declare_robot_parameters(node: Node, defaults: Dict[str, object]) -> RobotParameters:
    """Declare every ``robot.*`` parameter (read-only) and build the robot from them.

    The values come from ``--params-file config/scalf.yaml`` when given, else from the
    installed config; either way :func:`robot_from_params` builds the model, as the tools do.
    """
    return robot_from_params(declare_constants(node, defaults, "robot."))


def declare_constants(node: Node, defaults: Dict[str, object], prefix: str) -> Dict[str, object]:
    """Declare every config parameter under ``prefix`` read-only; their values as the node has
    them (``--params-file`` overrides the installed config)."""
    names = sorted(k for k in defaults if k.startswith(prefix))
    for name in names:
        node.declare_parameter(name, defaults[name],
                               describe(f"constant (config/scalf.yaml): {name}",
                                        read_only=True, dynamic=True))
    return {n: node.get_parameter(n).value for n in names}


def to_sec(stamp: Time) -> float:
    """builtin_interfaces/Time to float seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def to_stamp(t: float) -> Time:
    """Float seconds to builtin_interfaces/Time."""
    sec = int(t // 1)
    nanosec = int(round((t - sec) * 1e9))
    if nanosec >= 1_000_000_000:
        sec, nanosec = sec + 1, nanosec - 1_000_000_000
    return Time(sec=sec, nanosec=nanosec)


def ns_to_stamp(ns: int) -> Time:
    """Integer nanoseconds to builtin_interfaces/Time (exact: a sample grid stays a grid)."""
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def now_sec(node: Node) -> float:
    """The node clock in float seconds."""
    return node.get_clock().now().nanoseconds * 1e-9


def result(ok: bool, reason: str = "") -> SetParametersResult:
    """A SetParametersResult."""
    return SetParametersResult(successful=ok, reason=reason)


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


def _events_executor():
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
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        executor = _events_executor() if events else SingleThreadedExecutor()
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
        except (ScalfError, ValueError) as exc:  # invalid configuration or parameters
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
