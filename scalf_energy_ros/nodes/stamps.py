"""Time on the wire: builtin_interfaces/Time to and from seconds, and a node's clock."""
from __future__ import annotations

from builtin_interfaces.msg import Time
from rclpy.node import Node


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
