"""energy_monitor: live joint power and energy cost from the hydraulic cylinder sensors.

Subscribes to scalf/cylinder_states (sensor-data QoS) and, optionally, scalf/odom,
scalf/gait_parameters and a sensor_msgs/JointState topic with velocity and effort (any electric
robot); publishes scalf/energy (EnergyEstimate) and /diagnostics. All physics is in the model
core (``monitor.monitor`` over ``model.sensors``); this node only converts messages.
"""
from __future__ import annotations

import time
from typing import Optional

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message
from scalf_energy_msgs.msg import CylinderState, EnergyEstimate, GaitParameters
from sensor_msgs.msg import JointState

from .. import topics
from ..errors import ScalfError
from ..monitor.fields import NAMES as FIELD_NAMES
from ..monitor.monitor import EnergyMonitorCore, MonitorConfig
from ..model.sensing.rules import SensorPathConfig
from .parameters import ENERGY_MONITOR
from .qos import qos_for
from .base import ScalfNode
from .process import spin_nodes
from .stamps import now_sec, to_sec, to_stamp
from .gait_msgs import msg_to_segment


class EnergyMonitor(ScalfNode):
    """A thin adapter over :class:`EnergyMonitorCore`."""

    NODE_NAME = "energy_monitor"
    SCHEMA = ENERGY_MONITOR

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        v = self.values
        config = MonitorConfig(
            sensor=SensorPathConfig(derivative_half_window=int(v["derivative_half_window"]),
                                    torque_half_window=int(v["torque_half_window"]),
                                    fit_half_width=float(v["fit_half_width"]),
                                    torque_half_width=float(v["torque_half_width"]),
                                    max_gap=float(v["max_gap"]),
                                    max_future=float(v["max_future"]),
                                    clock_jump_samples=int(v["clock_jump_samples"])),
            cost_window_cycles=int(v["cost_window_cycles"]),
            use_odometry=bool(v["use_odometry"]),
            odometry_wait=float(v["odometry_wait"]))
        # what the layout reader of monitor.wire cannot parse is deserialized by rclpy
        self.core = EnergyMonitorCore(self.robot, config, fallback=_deserialize_cylinder_state)
        # receive times for the future-stamp rule: the node's clock (the system clock unless
        # use_sim_time, read directly then: ~0.05 us instead of ~2 us through rclpy)
        self._receive_time = (time.time if not self.get_parameter("use_sim_time").value
                              else self._sim_receive_time)
        self._reported_rejections = 0
        self._reported_jumps = 0
        self._reported_beyond = 0
        # /diagnostics is global: statuses carry the node's full name ("robot1/energy_monitor")
        self._diag_prefix = self.get_fully_qualified_name().lstrip("/")
        self._base_frame = v["base_frame"]
        self.pub_energy = self.publisher(EnergyEstimate, topics.ENERGY)
        self.pub_diag = self.publisher(DiagnosticArray, topics.DIAGNOSTICS)
        # raw: the bytes wait in a block and are decoded together (monitor.wire), with no
        # Python message per sample; the callback only hands them on with their receive time
        self._warned_rejected = 0
        self.subscribe(CylinderState, topics.CYLINDER_STATES, self._on_cylinder_bytes,
                       depth=int(v["sensor_queue_depth"]), raw=True)
        self.subscribe(Odometry, topics.ODOM, self._on_odom)
        self.subscribe(GaitParameters, topics.GAIT_PARAMETERS, self._on_gait)
        self._joint_sub = None
        self._subscribe_joints(v["joint_state_topic"])
        self._timer = None
        self._start_timer(float(v["publish_rate"]), float(v["diagnostics_rate"]))

    # -- live parameters ------------------------------------------------------------------------
    def _start_timer(self, publish_rate: float, diagnostics_rate: float) -> None:
        """One timer for both outputs (fewer entities: a lighter executor on the hot path)."""
        if self._timer is not None:
            self.destroy_timer(self._timer)
        self._diag_every = max(1, round(publish_rate / diagnostics_rate))
        self._ticks = 0
        self._timer = self.create_timer(1.0 / publish_rate, self._on_timer)

    def _subscribe_joints(self, topic: str) -> None:
        if self._joint_sub is not None:
            self.destroy_subscription(self._joint_sub)
            self._joint_sub = None
        if topic:
            self._joint_sub = self.create_subscription(JointState, topic, self._on_joints,
                                                       qos_for(topics.JOINT_STATES))

    def apply_parameters(self, params) -> None:
        names = {p.name for p in params}
        g = lambda n: self.get_parameter(n).value  # noqa: E731
        if names & {"publish_rate", "diagnostics_rate"}:
            self._start_timer(float(g("publish_rate")), float(g("diagnostics_rate")))
        if "joint_state_topic" in names:
            self._subscribe_joints(g("joint_state_topic"))
        if "use_odometry" in names:
            self.core.set_use_odometry(bool(g("use_odometry")))

    # -- inputs ---------------------------------------------------------------------------------
    def _on_cylinder_bytes(self, data: bytes) -> None:
        self.core.add_cylinder_message(data, self._receive_time())

    def _warn_rejections(self) -> None:
        """One throttled warning for the CylinderState samples rejected since the last one."""
        total = self.core.cylinder_rejected
        if total > self._warned_rejected:
            reasons = ", ".join(f"{why}: {n}" for why, n in sorted(self.core.rejections.items()))
            self.get_logger().warn(f"rejected CylinderState: {total - self._warned_rejected} "
                                   f"sample(s) ({total} so far; {reasons})"[:400],
                                   throttle_duration_sec=2.0)
            self._warned_rejected = total

    def _on_joints(self, msg: JointState) -> None:
        why = self.core.add_joint_state(to_sec(msg.header.stamp), msg.name, msg.velocity,
                                        msg.effort, self._receive_time())
        if why is not None:
            self.get_logger().warn(f"rejected JointState: {why}", throttle_duration_sec=2.0)

    def _on_odom(self, msg: Odometry) -> None:
        self.core.add_odometry(to_sec(msg.header.stamp), msg.pose.pose.position.x)

    def _sim_receive_time(self) -> Optional[float]:
        """The node's clock on simulation time; None (unknown: no future check) until the
        first /clock has come, when ROS time still reads 0."""
        t = now_sec(self)
        return t if t > 0.0 else None

    def _on_gait(self, msg: GaitParameters) -> None:
        try:
            self.core.set_gait(msg_to_segment(msg, self.robot, supply=True))
        except ScalfError as exc:
            self.get_logger().error(f"ignoring invalid GaitParameters: {exc}")

    # -- outputs --------------------------------------------------------------------------------
    def _on_timer(self) -> None:
        self.core.process()            # the samples that wait for a block, first
        self._warn_rejections()
        self._publish()
        self._ticks += 1
        if self._ticks % self._diag_every == 0:
            self._diagnose()

    def _publish(self) -> None:
        msg = EnergyEstimate()
        snap = self.core.snapshot()
        t = self.core.acc.last_time    # the estimate holds up to the last integrated sample
        msg.header.stamp = to_stamp(t) if t is not None else self.get_clock().now().to_msg()
        msg.header.frame_id = self._base_frame
        for key in FIELD_NAMES:        # the one table of the fields (monitor/fields.py)
            setattr(msg, key, snap[key])
        self.pub_energy.publish(msg)

    def _diagnose(self) -> None:
        now = now_sec(self)
        core = self.core
        statuses = []
        last = core.last_sample_time
        if last is None:
            stale = DiagnosticStatus(level=DiagnosticStatus.WARN, message="no cylinder sample yet")
        elif now - last > float(self.get_parameter("stale_timeout").value):
            stale = DiagnosticStatus(level=DiagnosticStatus.ERROR,
                                     message=f"stale sensor: last sample {now - last:.2f} s ago")
        else:
            stale = DiagnosticStatus(level=DiagnosticStatus.OK, message="receiving")
        stale.name = f"{self._diag_prefix}: cylinder sensors"
        stale.values = [KeyValue(key="samples_used", value=str(core.samples_used)),
                        KeyValue(key="gaps", value=str(core.path.gaps))]
        statuses.append(stale)

        clock = core.path.clock
        jumps = clock.jumps - self._reported_jumps
        self._reported_jumps = clock.jumps
        jump = DiagnosticStatus(name=f"{self._diag_prefix}: sensor clock", level=DiagnosticStatus.OK,
                                message="no clock jump")
        if clock.last_jump is not None:
            j = clock.last_jump
            jump.values = [KeyValue(key="clock_jumps", value=str(clock.jumps)),
                           KeyValue(key="last_jump_s", value=f"{j.jump:+.6f}"),
                           KeyValue(key="last_jump_at", value=f"{j.t:.6f}")]
            jump.message = (f"sensor clock jumped by {j.jump:+.3f} s; integration resumed on "
                            f"the new time base" if jumps else
                            f"{clock.jumps} clock jump(s) so far, last {j.jump:+.3f} s")
            jump.level = DiagnosticStatus.WARN if jumps else DiagnosticStatus.OK
        statuses.append(jump)

        new_rej = core.total_rejected - self._reported_rejections
        self._reported_rejections = core.total_rejected
        rej = DiagnosticStatus(name=f"{self._diag_prefix}: rejected samples",
                               level=DiagnosticStatus.WARN if new_rej else DiagnosticStatus.OK,
                               message=(f"{new_rej} rejected since last report" if new_rej
                                        else "none rejected since last report"))
        rej.values = [KeyValue(key=k, value=str(v)) for k, v in sorted(core.rejections.items())]
        rej.values.append(KeyValue(key="total", value=str(core.total_rejected)))
        if core.unknown_names:       # bounded: NameTally keeps 32 names of <= 64 characters
            rej.values.append(KeyValue(key="unknown actuator names (ignored)",
                                       value=core.unknown_names.describe()))
        statuses.append(rej)
        if core.silent_names:        # the description's cylinders the bus does not give
            silent = DiagnosticStatus(
                name=f"{self._diag_prefix}: silent cylinders", level=DiagnosticStatus.WARN,
                message=("cylinders of the robot description absent from the samples (those "
                         "samples are rejected, never counted as 0 J): "
                         + core.silent_names.describe())[:400])
            silent.values = [KeyValue(key="missing actuator samples",
                                      value=str(core.rejections.get("missing actuator", 0)))]
            statuses.append(silent)

        snap = core.snapshot()
        tol = float(self.get_parameter("cost_tolerance").value)
        ratio = snap["energy_cost_ratio"]
        if core.prediction_problem is not None:     # the model refuses the gait walked
            cost = DiagnosticStatus(level=DiagnosticStatus.WARN,
                                    message="no prediction: the model refuses the gait: "
                                            f"{core.prediction_problem}"[:400])
        elif ratio <= 0:
            cost = DiagnosticStatus(level=DiagnosticStatus.OK,
                                    message="no whole cycle or no prediction yet")
        elif abs(ratio - 1.0) > tol:
            cost = DiagnosticStatus(level=DiagnosticStatus.WARN,
                                    message=f"energy cost {snap['energy_cost']:.1f} J/m is "
                                            f"{100 * (ratio - 1):+.1f} % off the prediction "
                                            f"{snap['predicted_energy_cost']:.1f} J/m")
        else:
            cost = DiagnosticStatus(level=DiagnosticStatus.OK,
                                    message=f"energy cost within {100 * tol:.0f} % of the model")
        cost.name = f"{self._diag_prefix}: energy cost"
        cost.values = [KeyValue(key="energy_cost", value=f"{snap['energy_cost']:.3f}"),
                       KeyValue(key="predicted_energy_cost",
                                value=f"{snap['predicted_energy_cost']:.3f}")]
        statuses.append(cost)
        statuses.append(self._supply_status(snap))
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status = statuses
        self.pub_diag.publish(arr)


    def _supply_status(self, snap: dict) -> DiagnosticStatus:
        """"force beyond supply": samples whose force the supply pressure cannot give (a
        load the cylinder cannot hold, a cavitating chamber); counted, their energy bounded."""
        beyond = int(snap["samples_beyond_supply"])
        new = beyond - self._reported_beyond
        self._reported_beyond = beyond
        status = DiagnosticStatus(name=f"{self._diag_prefix}: hydraulic supply",
                                  level=DiagnosticStatus.WARN if new else DiagnosticStatus.OK)
        status.message = (f"force beyond supply: {new} sample(s) since last report "
                          f"({beyond} in all)" if new else
                          f"{snap['supply_mode']}: efficiency "
                          f"{100 * snap['hydraulic_efficiency']:.1f} %")
        status.values = [KeyValue(key="samples_beyond_supply", value=str(beyond)),
                         KeyValue(key="supply_mode", value=snap["supply_mode"]),
                         KeyValue(key="supply_power", value=f"{snap['supply_power']:.1f}"),
                         KeyValue(key="supply_energy_cost",
                                  value=f"{snap['supply_energy_cost']:.3f}"),
                         KeyValue(key="hydraulic_efficiency",
                                  value=f"{snap['hydraulic_efficiency']:.4f}")]
        return status


def _deserialize_cylinder_state(data: bytes) -> CylinderState:
    return deserialize_message(data, CylinderState)


def main(args=None) -> int:
    """``ros2 run scalf_energy_ros energy_monitor``."""
    # the EventsExecutor dispatches each queued sample without rebuilding a wait set: 4 kHz of
    # CylinderState lossless where the SingleThreadedExecutor lost 44 % (docs/performance.md)
    return spin_nodes([EnergyMonitor], args=args, events=True)


if __name__ == "__main__":
    raise SystemExit(main())
