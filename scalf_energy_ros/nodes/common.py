"""What every node shares: robot parameters from config/, QoS profiles, time, the main loop."""
from __future__ import annotations

import gc
import os
import sys
from typing import Callable, Dict, Iterable, List, Optional

from builtin_interfaces.msg import Time
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)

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


def config_defaults() -> Dict[str, object]:
    """The flat parameters of the installed config/scalf.yaml (the nodes' defaults)."""
    return load_params()


def declare_robot_parameters(node: Node, defaults: Dict[str, object]) -> RobotParameters:
    """Declare every ``robot.*`` parameter (read-only) and build the robot from them.

    The values come from ``--params-file config/scalf.yaml`` when given, else from the
    installed config; either way :func:`robot_from_params` builds the model, as the tools do.
    """
    names = sorted(k for k in defaults if k.startswith("robot."))
    for name in names:
        node.declare_parameter(name, defaults[name],
                               describe(f"robot constant (config/scalf.yaml): {name}",
                                        read_only=True, dynamic=True))
    return robot_from_params({n: node.get_parameter(n).value for n in names})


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


def spin_nodes(factories: Iterable[Callable[[], Node]], args=None) -> int:
    """rclpy.init, create the nodes, spin one executor, and shut down cleanly."""
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    ensure_ament_prefix()
    rclpy.init(args=args)
    nodes: List[Node] = []
    executor = SingleThreadedExecutor()
    status = 0
    try:
        for make in factories:
            node = make()
            nodes.append(node)
            executor.add_node(node)
        settle_gc()
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as exc:  # invalid configuration or parameters: one line, exit 2
        print(f"error: {exc}", file=sys.stderr)
        status = 2
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
    return status
