"""rclpy's QoS for a topic of the table (:data:`..topics.TABLE`): the one place where the
package's QoS words become ``QoSProfile`` objects, for publishers and subscriptions alike."""
from __future__ import annotations

from typing import Optional

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ..topics import Profile, qos_of

_RELIABILITY = {"reliable": ReliabilityPolicy.RELIABLE,
                "best_effort": ReliabilityPolicy.BEST_EFFORT}
_DURABILITY = {"volatile": DurabilityPolicy.VOLATILE,
               "transient_local": DurabilityPolicy.TRANSIENT_LOCAL}
_HISTORY = {"keep_last": HistoryPolicy.KEEP_LAST, "keep_all": HistoryPolicy.KEEP_ALL}


def rclpy_qos(profile: Profile, depth: Optional[int] = None) -> QoSProfile:
    """``profile`` as rclpy's ``QoSProfile`` (``depth`` overrides the queue: a subscriber's own
    buffer, which does not change what it matches)."""
    return QoSProfile(history=_HISTORY[profile.history],
                      depth=int(depth if depth is not None else profile.depth),
                      reliability=_RELIABILITY[profile.reliability],
                      durability=_DURABILITY[profile.durability])


def qos_for(topic: str, depth: Optional[int] = None) -> QoSProfile:
    """The QoS of ``topic`` from the table, for a publisher or a subscription on it."""
    return rclpy_qos(qos_of(topic), depth)
