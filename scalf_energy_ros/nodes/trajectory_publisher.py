"""trajectory_publisher: the trot foot trajectory and joint setpoints of all four legs.

Publishes at ``publish_rate`` the foot targets (Eq. 38-41) on scalf/foot_trajectory, the joint
setpoints (IK Eq. 1-4, feed-forward torque Eq. 5-33) on scalf/joint_setpoints and the positions
on scalf/joint_commands; the active gait on scalf/gait_parameters (transient local). Gait
parameters change live through the parameter services: validated as a whole, applied at the
next cycle boundary and blended over one cycle (``monitor.schedule``).
"""
from __future__ import annotations

import math
import numpy as np
from geometry_msgs.msg import Point, Twist, Vector3
from rclpy.parameter import Parameter
from scalf_energy_msgs.msg import FootTrajectory, GaitParameters
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from .. import topics
from ..monitor.schedule import GaitSchedule
from ..monitor.speed import StepLengthForSpeed
from ..model.errors import ModelError
from ..model.prediction.feasibility import check_feasible
from ..model.description.params import GAIT_PARAMETER_NAMES, Gait
from .parameters import TRAJECTORY_PUBLISHER, by_name
from .base import ScalfNode
from .declare import result
from .process import spin_nodes
from .stamps import now_sec, to_stamp
from .gait_msgs import segment_to_msg

CATCH_UP = 25     # ticks published at most in one timer call (50 ms at 500 Hz)

class TrajectoryPublisher(ScalfNode):
    """The trajectory and setpoint source (a thin adapter over ``monitor.schedule``)."""

    NODE_NAME = "trajectory_publisher"
    SCHEMA = TRAJECTORY_PUBLISHER

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        values = self.values
        gait = self._gait_from_parameters({})
        check_feasible(self.robot, gait, values["support_model"],
                       rate=float(values["publish_rate"]))
        step = by_name(self.SCHEMA)["step_length"]
        self._speed = StepLengthForSpeed(self.robot, step.lo, step.hi)
        self._base_frame = values["base_frame"]
        self._hip_frames = [values["hip_frame_format"].format(leg=leg)
                            for leg in self.robot.leg_names]
        start = now_sec(self)
        # on simulation time the clock reads 0 until the first /clock: the gait then begins
        # at the first tick (a timer on ROS time fires only once the clock runs)
        self._clock_pending = start == 0.0 and bool(self.get_parameter("use_sim_time").value)
        self._start_cycles = float(values["start_cycles"])    # the walk's start ramp
        self.schedule = GaitSchedule(self.robot, gait, self.get_parameter("support_model").value,
                                     start, start_cycles=self._start_cycles)
        self._origin = start
        self._rate = float(self.get_parameter("publish_rate").value)
        self._last_tick = -1
        self._cache_ticks = np.empty(0, dtype=np.int64)
        self._cache = None

        self.pub_feet = self.publisher(FootTrajectory, topics.FOOT_TRAJECTORY)
        self.pub_joints = self.publisher(JointState, topics.JOINT_SETPOINTS)
        self.pub_commands = self.publisher(Float64MultiArray, topics.JOINT_COMMANDS)
        self.pub_gait = self.publisher(GaitParameters, topics.GAIT_PARAMETERS)
        self.subscribe(Twist, topics.CMD_VEL, self._on_cmd_vel)
        self.timer = self.create_timer(1.0 / self._rate, self._tick)
        if not self._clock_pending:
            self.pub_gait.publish(segment_to_msg(self.schedule.current, start, self._base_frame,
                                                 robot=self.robot))
        self.get_logger().info(
            f"trot S={gait.step_length} T={gait.gait_cycle} H={gait.step_height} "
            f"H0={gait.standing_height} beta={gait.duty_cycle} at {self._rate:g} Hz")

    # -- parameters -----------------------------------------------------------------------------
    def _gait_from_parameters(self, changes) -> Gait:
        values = {n: float(self.get_parameter(n).value) for n in GAIT_PARAMETER_NAMES}
        values.update({k: float(v) for k, v in changes.items() if k in values})
        return Gait(**values)

    def validate_parameters(self, params):
        """The schema's rules, and a changed gait must be feasible at the publishing rate."""
        checked = super().validate_parameters(params)
        if not checked.successful:
            return checked
        changes = {p.name: p.value for p in params}
        if any(n in changes for n in GAIT_PARAMETER_NAMES + ("support_model", "publish_rate")):
            support = changes.get("support_model", self.get_parameter("support_model").value)
            rate = changes.get("publish_rate", self.get_parameter("publish_rate").value)
            try:
                check_feasible(self.robot, self._gait_from_parameters(changes), support,
                               rate=float(rate))
            except (ModelError, TypeError) as exc:
                return result(False, str(exc))
        return result(True)

    def apply_parameters(self, params) -> None:
        names = {p.name for p in params}
        if "publish_rate" in names:
            self._rate = float(self.get_parameter("publish_rate").value)
            self.timer.cancel()
            self.destroy_timer(self.timer)
            self._origin = now_sec(self)
            self._last_tick = -1
            self._cache = None
            self.timer = self.create_timer(1.0 / self._rate, self._tick)
        if names & (set(GAIT_PARAMETER_NAMES) | {"support_model"}):
            now = now_sec(self)
            seg = self.schedule.request(self._gait_from_parameters({}), now,
                                        self.get_parameter("support_model").value,
                                        float(self.get_parameter("blend_cycles").value))
            self._cache = None   # ticks after the change begins must be recomputed
            self.pub_gait.publish(segment_to_msg(seg, now, self._base_frame,
                                                 robot=self.robot))
            g = seg.gait
            self.get_logger().info(
                f"gait change at t={seg.begin:.3f} (in {seg.begin - now:.3f} s): "
                f"S={g.step_length} T={g.gait_cycle} H={g.step_height} H0={g.standing_height} "
                f"beta={g.duty_cycle} {seg.support_model}")

    def _on_cmd_vel(self, msg: Twist) -> None:
        if not self.get_parameter("enable_cmd_vel").value:
            return
        v = msg.linear.x
        if not math.isfinite(v):
            self.get_logger().warn("ignoring /cmd_vel with a non-finite linear.x",
                                   throttle_duration_sec=2.0)
            return
        target = self._speed.step_length(v, self._gait_from_parameters({}),
                                         self.get_parameter("support_model").value,
                                         float(self.get_parameter("publish_rate").value))
        if target is None:
            self.get_logger().warn("/cmd_vel: no feasible step length for this gait",
                                   throttle_duration_sec=2.0)
            return
        if abs(target - float(self.get_parameter("step_length").value)) < 1e-9:
            return
        res = self.set_parameters([Parameter("step_length", value=float(target))])[0]
        if not res.successful:
            self.get_logger().warn(f"/cmd_vel: {res.reason}", throttle_duration_sec=2.0)

    # -- publishing -----------------------------------------------------------------------------
    def _tick(self) -> None:
        now = now_sec(self)
        if self._clock_pending:
            if now == 0.0:
                return
            self._clock_pending = False       # the clock runs: the gait begins now
            self.schedule = GaitSchedule(self.robot, self.schedule.current.gait,
                                         self.schedule.current.support_model, now,
                                         start_cycles=self._start_cycles)
            self._origin = now
            self._cache = None
            self.pub_gait.publish(segment_to_msg(self.schedule.current, now, self._base_frame,
                                                 robot=self.robot))
        k = int(math.floor((now - self._origin) * self._rate))
        if k <= self._last_tick:
            return
        # the ticks since the last call, a few at most: a timer on simulation time fires when
        # /clock moves, which may be by more than a tick; older ones are skipped (setpoints are
        # for "now", a consumer plays them back by their stamps)
        first = max(self._last_tick + 1, k - CATCH_UP + 1)
        self._last_tick = k
        for tick in range(first, k + 1):
            state, i = self._state_for(tick)
            self._publish(self._origin + tick / self._rate, state, i)

    def _state_for(self, k: int):
        """Model state of tick k, computed in blocks of ~50 ms of ticks (one numpy call)."""
        if self._cache is None or not (self._cache_ticks[0] <= k <= self._cache_ticks[-1]):
            block = max(1, int(self._rate / 20))
            self._cache_ticks = np.arange(k, k + block)
            self._cache = self.schedule.state_at(self._origin + self._cache_ticks / self._rate)
        return self._cache, int(k - self._cache_ticks[0])

    def _publish(self, t: float, state, i: int) -> None:
        """The setpoints of tick ``i`` of ``state``, on each stream that someone hears."""
        stamp = to_stamp(t)
        if self.heard(self.pub_feet):
            m = state.motion
            feet = FootTrajectory()
            feet.header.stamp = stamp
            feet.header.frame_id = self._base_frame
            feet.leg_name = list(self.robot.leg_names)
            feet.frame_id = self._hip_frames
            feet.position = [Point(x=float(m.x[i, j]), y=0.0, z=float(m.z[i, j]))
                             for j in range(len(feet.leg_name))]
            feet.velocity = [Vector3(x=float(m.x_dot[i, j]), y=0.0, z=float(m.z_dot[i, j]))
                             for j in range(len(feet.leg_name))]
            feet.acceleration = [Vector3(x=float(m.x_ddot[i, j]), y=0.0,
                                         z=float(m.z_ddot[i, j]))
                                 for j in range(len(feet.leg_name))]
            feet.stance = [bool(v) for v in m.stance[i]]
            feet.cycle_phase = [float(v) for v in m.phase[i]]
            self.pub_feet.publish(feet)

        position = state.theta[i].ravel().tolist()
        if self.heard(self.pub_joints):
            joints = JointState()
            joints.header.stamp = stamp
            joints.name = list(self.robot.joint_names_full)
            joints.position = position
            joints.velocity = state.theta_dot[i].ravel().tolist()
            joints.effort = state.torque[i].ravel().tolist()
            self.pub_joints.publish(joints)

        if self.heard(self.pub_commands):
            commands = Float64MultiArray()
            commands.layout.dim = [MultiArrayDimension(label="joints", size=len(position),
                                                       stride=len(position))]
            commands.data = position
            self.pub_commands.publish(commands)


def main(args=None) -> int:
    """``ros2 run scalf_energy_ros trajectory_publisher``."""
    return spin_nodes([TrajectoryPublisher], args=args, events=True)


if __name__ == "__main__":
    raise SystemExit(main())
