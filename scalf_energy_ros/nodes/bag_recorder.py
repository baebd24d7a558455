"""bag_recorder: record the package's topics (and any other known type) into a rosbag2 bag.

Serialized messages are written as received (rclpy raw subscriptions) by ``bag.writer``, MCAP
(with chunk CRCs) by default, with every schema stored. The subscription QoS follows the
publishers (a transient-local publisher, such as /scalf/gait_parameters, is recorded with
transient local), and the QoS they offered is stored with the topic so that a player can offer it
again. A write that fails (a full disk, a removed directory) is one error line; the recording
stops, closes what it can and exits 2.
The writer is made durable every ``flush_interval`` s, so a hard kill loses at most that much
(``scalf-energy recover``); SIGINT and SIGTERM drain the subscriptions and close the bag.
"""
from __future__ import annotations

import signal
import time
from typing import Dict, List, Optional

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from ..topics import RECORDED, in_namespace
from ..bag import qos as bag_qos
from ..bag.typestore import typestore
from ..bag.writer import DurableBagWriter
from ..errors import ScalfError
from .parameters import BAG_RECORDER
from .base import ScalfNode
from .msg_types import ros_type
from .stamps import now_sec

DEFAULT_TOPICS = list(RECORDED)   # relative: resolved in the recorder's namespace


class BagRecorder(ScalfNode):
    """Records topics into a bag; ``topics`` [''] means every topic of a known type."""

    NODE_NAME = "bag_recorder"
    SCHEMA = BAG_RECORDER

    def __init__(self, out: Optional[str] = None, topics: Optional[List[str]] = None,
                 storage: Optional[str] = None, **kwargs) -> None:
        super().__init__(with_robot=False, config={}, overrides={
            "out": out, "topics": topics, "storage": storage}, **kwargs)
        g = self.values.__getitem__
        out = g("out") or f"scalf_{time.strftime('%Y%m%d_%H%M%S')}"
        ns = self.get_namespace()
        self._requested = bool(g("topics"))      # the user named them (else: the defaults)
        self.topics = [in_namespace(t, ns) for t in (g("topics") or DEFAULT_TOPICS) if t]
        self.error: Optional[OSError] = None
        try:
            self.writer = DurableBagWriter(out, g("storage"), float(g("flush_interval")))
        except OSError as exc:
            raise RecordingError(f"{out}: cannot create the bag: {exc.strerror}") from None
        self.subs: Dict[str, object] = {}
        self.store = typestore()
        self._discover()
        self.timer = self.create_timer(float(g("discovery_period")), self._discover)
        self.flush_timer = self.create_timer(float(g("flush_interval")), self._flush)
        self._missing_timer = self.create_timer(float(g("report_missing_after")),
                                                self._report_missing)
        self.missing_reported: List[str] = []
        self.get_logger().info(f"recording to {self.writer.path} ({self.writer.storage})")

    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in self.subs or (self.topics and topic not in self.topics):
                continue
            msgtype = types[0]
            if msgtype not in self.store.types or ros_type(msgtype) is None:
                continue
            pubs = self.get_publishers_info_by_topic(topic)
            if not pubs:
                continue
            latched = any(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                          for p in pubs)
            reliable = all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in pubs)
            qos = QoSProfile(depth=int(self.get_parameter("queue_depth").value),
                             reliability=ReliabilityPolicy.RELIABLE if reliable
                             else ReliabilityPolicy.BEST_EFFORT,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                             else DurabilityPolicy.VOLATILE)
            offered = [bag_qos.of_rclpy(p.qos_profile) for p in pubs]
            if not self._guard(self.writer.add_topic, topic, msgtype, offered):
                return
            self.subs[topic] = self.create_subscription(
                ros_type(msgtype), topic,
                lambda data, t=topic: self._guard(self.writer.write, t,
                                                  self.get_clock().now().nanoseconds, data),
                qos, raw=True)

    def _guard(self, write, *args) -> bool:
        """Run a write; an OSError (full disk, ...) is logged once and stops the recording."""
        if self.error is not None:
            return False
        try:
            write(*args)
            return True
        except OSError as exc:
            self.error = exc
            self.get_logger().error(f"cannot write {self.writer.path}: "
                                    f"{exc.strerror or exc}; stopping the recording")
            return False

    def _flush(self) -> None:
        self._guard(self.writer.flush)

    def _report_missing(self) -> None:
        """Once, after the discovery period: the requested topics no publisher offers yet."""
        self.destroy_timer(self._missing_timer)
        self._discover()
        self.missing_reported = [t for t in self.topics if t not in self.subs]
        if not self.missing_reported:
            return
        text = ("not recording yet (no publisher seen): " + ", ".join(self.missing_reported)
                + "; they are added as soon as they appear")
        if self._requested:
            self.get_logger().warn(text)
        else:                     # the defaults: a robot without odometry or contacts is normal
            self.get_logger().debug(text)

    def apply_parameters(self, params) -> None:
        for p in params:
            if p.name == "flush_interval":
                self.set_flush_interval(float(p.value))
            elif p.name == "discovery_period":
                self.destroy_timer(self.timer)
                self.timer = self.create_timer(float(p.value), self._discover)

    def set_flush_interval(self, seconds: float) -> None:
        """Change the time between durability points."""
        self.writer.flush_interval = float(seconds)
        self.destroy_timer(self.flush_timer)
        self.flush_timer = self.create_timer(float(seconds), self._flush)

    def close(self) -> None:
        """Finish the bag (metadata.yaml, MCAP summary); a failure is kept in ``error``."""
        try:
            self.writer.close()
        except OSError as exc:
            self.error = self.error or exc


class RecordingError(ScalfError):
    """The bag could not be created or written."""


def run_recorder(make, duration: Optional[float] = None, domain_id: Optional[int] = None,
                 args=None, on_start=None) -> DurableBagWriter:
    """Record until ``duration`` elapses or SIGINT/SIGTERM; drain, close, return the writer."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from .process import ensure_ament_prefix, events_executor, settle_gc
    ensure_ament_prefix()
    stop = {"flag": False}

    def handler(signum, frame):  # noqa: ARG001
        stop["flag"] = True

    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    rclpy.init(args=args, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        node = make()
        executor = events_executor()      # every queued message without a wait set each
        executor.add_node(node)
        if on_start:
            on_start(node)
        settle_gc()
        t0 = now_sec(node)
        while not stop["flag"] and node.error is None and \
                (duration is None or now_sec(node) - t0 < duration):
            executor.spin_once(timeout_sec=0.05)
        drain_end = time.monotonic() + 0.5           # what DDS already delivered is written
        while node.error is None and time.monotonic() < drain_end:
            executor.spin_once(timeout_sec=0.01)
    finally:
        if node is not None:
            node.close()
            if node.error is None:
                node.get_logger().info(f"closed {node.writer.path}: {node.writer.total} messages")
            node.destroy_node()
        rclpy.try_shutdown()
        for s, h in old.items():
            signal.signal(s, h)
    if node.error is not None:
        raise RecordingError(f"{node.writer.path}: {node.error.strerror or node.error} "
                             f"({node.writer.total} messages were written before)")
    return node.writer


def main(args=None) -> int:
    """``ros2 run scalf_energy_ros bag_recorder --ros-args -p out:=DIR``."""
    import sys
    try:
        run_recorder(BagRecorder, args=args)
    except ScalfError as exc:
        print(f"bag_recorder: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
