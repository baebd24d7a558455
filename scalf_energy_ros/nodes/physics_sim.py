"""scalf_physics_sim: SCalf in MuJoCo on the bus, a robot whose signals the model did not compute.

Takes ``scalf/joint_setpoints`` (sensor_msgs/JointState: position, velocity, feed-forward
effort, matched by name) and tracks them with the twin's joint PD + feed-forward through
MuJoCo's cylinder moment arms (``physics.controller``). Publishes at the control rate
``scalf/cylinder_states`` (MuJoCo's actuator lengths and forces, stamped with the simulation
clock), and at ``state_rate`` ``scalf/odom`` (the trunk's measured motion), ``joint_states``
(measured position, velocity, effort), ``scalf/foot_contacts`` and, where tf2_msgs is installed,
``/tf`` (odom -> base_link). With ``seals`` its cylinders have the config's seals (Eq. 35) and it
publishes ``scalf/hydraulic_state`` every control tick (the chambers' pressures and the
supply's flow, stamped as the tick's CylinderState). It is the ROS graph's clock: ``/clock`` carries the physics time
(starting at the wall time of the node's start), every stamp is that time, and nodes follow it
with ``use_sim_time``; the simulation runs at ``real_time_factor`` of the wall clock, or slower
when the machine cannot keep up (the clock slows: no skips, no jumps). The URDF
(physics/urdf.py) is published latched on ``robot_description``. It stands in the gait's first pose until the first setpoint comes, and is put
into that setpoint's pose, at rest, when it does (once: the trajectory starts wherever the
publisher is in its cycle). A setpoint that is not finite, names unknown joints, misses one, or lies
outside the joints' stroke range is rejected and counted (``/diagnostics``); the twin keeps
its last good command.
"""
from __future__ import annotations

import math
import time
from typing import Dict

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Vector3
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from scalf_energy_msgs.msg import CylinderState, FootContacts, HydraulicState
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from .. import topics
from ..monitor.names import (MAX_NAMES, REJECT_DUPLICATE, REJECT_MISSING, REJECT_TOO_MANY,
                          NameMap, SampleError)
from .parameters import SCALF_PHYSICS_SIM
from ..physics.controller import JointCommand
from ..physics.params import physics_from_params
from ..physics.params import ticks_per
from ..physics.offline import hydraulic_readings
from ..model.sensing.sensors import add_sensor_noise
from ..physics.twin import Twin, command_limits, command_problem, in_contact
from ..physics.urdf import build_urdf
from .base import ScalfNode
from .declare import declare_constants
from .process import spin_nodes
from .stamps import ns_to_stamp, to_sec, to_stamp

TIMER_PERIOD = 0.005     # s between catch-up calls of the simulation loop
# NameMap's reasons in the words of joints (the same rules as for sensor messages)
_JOINT_WORDS = {REJECT_MISSING: "missing joints",
                REJECT_DUPLICATE: "duplicate or too many joint names",
                REJECT_TOO_MANY: "duplicate or too many joint names"}
MAX_LAG = 0.2            # s of simulation the loop catches up at most in one call
SETPOINT_QUEUE = 500     # setpoints the subscription holds (1 s at 500 Hz)


class PhysicsSim(ScalfNode):
    """The MuJoCo twin as a ROS node."""

    NODE_NAME = "scalf_physics_sim"
    SCHEMA = SCALF_PHYSICS_SIM

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        defaults, values = self.config, self.values
        self.physics = physics_from_params(declare_constants(self, defaults, "physics."))
        self._state_every = ticks_per(self.physics.control_rate, float(values["state_rate"]),
                                      "state_rate")
        self._seals = bool(values["seals"])
        self.twin = Twin(self.robot, self.physics, standing=float(values["standing_height"]),
                         seals=self._seals)
        self._stand(defaults, float(values["standing_height"]), float(values["start_cycles"]))
        seed = int(values["seed"])
        self.rng = np.random.default_rng(seed if seed else None)
        self._base, self._odom_frame = values["base_frame"], values["odom_frame"]
        self._names = NameMap(self.robot.joint_names_full, len(self.robot.leg_names))
        self._known = frozenset(self.robot.joint_names_full)
        self._limits = command_limits(self.robot)       # a setpoint's rule, computed once
        self.rejected: Dict[str, int] = {}
        self._started = False
        self._waiting_since = None            # wall time the clock began to wait for setpoints
        self._last_clock = None               # the last /clock published, s
        self.waited_out = 0                   # waits that ended without the setpoints
        self._latency: list = []              # arrival - stamp of the setpoints since the last report
        self.accepted = 0
        self.lag_skipped = 0.0                # s of stamps skipped (wall-clock stamps only)
        self.fell = None                      # the last fall's reason (None: never fell)
        self.falls = 0                        # falls so far (the twin is set up again each time)
        self.pub_cyl = self.publisher(CylinderState, topics.CYLINDER_STATES)
        self.pub_odom = self.publisher(Odometry, topics.ODOM)
        self.pub_joints = self.publisher(JointState, topics.JOINT_STATES)
        self.pub_feet = self.publisher(FootContacts, topics.FOOT_CONTACTS)
        self.pub_hydraulic = (self.publisher(HydraulicState, topics.HYDRAULIC_STATE)
                              if self._seals else None)
        self._hydraulic_pending: list = []    # (stamp, velocity, force) of this call's ticks
        self.pub_diag = self.publisher(DiagnosticArray, topics.DIAGNOSTICS)
        self._sim_clock = bool(values["publish_clock"])
        self._clock_every = ticks_per(self.physics.control_rate, float(values["clock_rate"]),
                                      "clock_rate")
        self.pub_clock = (self.publisher(Clock, topics.CLOCK)
                          if self._sim_clock else None)
        if values["publish_robot_description"]:
            self.pub_description = self.publisher(String, topics.ROBOT_DESCRIPTION)
            self.pub_description.publish(String(data=build_urdf(self.robot, self.physics)))
        self.pub_tf = self._tf_publisher()
        # reliable, like the publisher, and deep enough that a busy simulation loop does not
        # let the reader's history overwrite setpoints (1 s at 500 Hz)
        self.subscribe(JointState, topics.JOINT_SETPOINTS, self._on_setpoint,
                       depth=SETPOINT_QUEUE)
        self._origin_ns = time.time_ns()     # the wall time of simulation time 0 (never /clock)
        self._dt_ns = int(round(self.twin.dt * 1e9))
        self._wall0 = time.monotonic()       # moves on when lag is skipped
        self._wall_start = self._wall0
        self._k = 0
        self.create_timer(TIMER_PERIOD, self._run)
        self.create_timer(1.0, self._diagnose)
        self._diag_name = f"{self.get_fully_qualified_name().lstrip('/')}: setpoints"

    def _stand(self, params, h0: float, start_cycles: float) -> None:
        """Stand on the gait's first pose: the default gait at t = 0 (as the publisher starts,
        from stepping in place where it ramps)."""
        from ..monitor.schedule import GaitSchedule
        from ..model.description.config import gait_from_params, support_from_params
        gait = gait_from_params(params).replace(standing_height=h0)
        state = GaitSchedule(self.robot, gait, support_from_params(params), 0.0,
                             start_cycles=start_cycles).state_at(np.array([0.0]))
        self.twin.reset(state.theta[0])
        # stand on that pose (its feed-forward, no motion) until the first setpoint arrives
        self.twin.command = JointCommand(-math.inf, state.theta[0], np.zeros_like(state.theta[0]),
                                         state.torque[0])

    # -- commands --------------------------------------------------------------------------
    def _reject(self, reason: str) -> None:
        self.rejected[reason] = self.rejected.get(reason, 0) + 1

    def _on_setpoint(self, msg: JointState) -> None:
        names = list(msg.name)
        # a command naming a joint the robot lacks is refused (a sensor message's extra names
        # are only counted): a controller set up for another robot must not drive this one
        if len(names) <= MAX_NAMES and not self._known.issuperset(names):
            return self._reject("unknown joint name")
        zeros = [0.0] * len(names)       # JointState may leave velocity and effort empty
        try:
            (pos, vel, eff), _ = self._names.pick(names, msg.position, msg.velocity or zeros,
                                                  msg.effort or zeros)
        except SampleError as exc:       # the package's one rule of names and sizes
            return self._reject(_JOINT_WORDS.get(exc.reason, exc.reason))
        cmd = JointCommand(to_sec(msg.header.stamp), pos, vel, eff)
        why = command_problem(self.robot, cmd, self._limits)
        if why is not None:
            return self._reject(why)
        if not self.twin.setpoints.add(cmd):
            return self._reject("setpoint stamp not after the previous one")
        self.accepted += 1
        self._latency.append(self.sim_now() - cmd.t)
        if not self._started:      # stand in the first setpoint's pose, at rest (once)
            self.twin.reset(cmd.position)
            self.twin.command = cmd
            self._started = True

    # -- simulation loop ---------------------------------------------------------------------
    def _tf_publisher(self):
        """/tf (odom -> base_link) where tf2_msgs is installed (it is not on PyPI)."""
        try:
            from tf2_msgs.msg import TFMessage
        except ImportError:
            self.get_logger().info("tf2_msgs is not installed: no /tf; the trunk's pose is in "
                                   f"{topics.ODOM} ({self._odom_frame} -> {self._base})")
            return None
        self._tf_message = TFMessage
        return self.publisher(TFMessage, topics.TF)

    def sim_now(self) -> float:
        """The physics clock, s (the stamps' and /clock's time)."""
        return (self._origin_ns + self._k * self._dt_ns) * 1e-9

    def _run(self) -> None:
        rtf = float(self.get_parameter("real_time_factor").value)
        dt = self.twin.dt
        target = (time.monotonic() - self._wall0) * rtf
        behind = target - self._k * dt
        if behind > MAX_LAG:            # the machine could not keep up: do not burst
            late = behind - MAX_LAG
            self._wall0 += late / rtf   # on /clock the physics clock slows (nothing jumps);
            target -= late              # on the wall clock the stamps jump over what was not
            if not self._sim_clock:     # simulated (a gap, as a real sensor bus would show)
                self.lag_skipped += late
                self._origin_ns += int(round(late * 1e9))
        try:
            while (self._k + 1) * dt <= target:
                if not self._setpoint_ready():
                    self._wall0 = time.monotonic() - self._k * dt / rtf    # the clock waits
                    return
                self._tick()
        finally:
            if self._hydraulic_pending:
                self._publish_hydraulics()

    def _setpoint_ready(self) -> bool:
        """On /clock, once setpoints flow: whether the controller has answered the last
        /clock before the next one goes out. A controller on simulation time can only send the
        setpoints of the time it was told; waiting for them (at most ``wait_for_setpoints``
        wall seconds at a time) keeps the twin from extrapolating a late one: a busy machine
        slows the simulation instead of changing what it simulates."""
        if not (self._sim_clock and self._started and self._k % self._clock_every == 0
                and self._last_clock is not None):
            return True
        newest = self.twin.setpoints.newest
        if newest is not None and newest >= self._last_clock - 0.5 * self.twin.setpoints.delay:
            self._waiting_since = None
            return True
        limit = float(self.get_parameter("wait_for_setpoints").value)
        now = time.monotonic()
        if self._waiting_since is None:
            self._waiting_since = now
        if now - self._waiting_since >= limit:
            self._waiting_since = None
            self.waited_out += 1
            return True                 # the controller is gone or stuck: go on without it
        return False

    def _tick(self) -> None:
        ns = self._origin_ns + self._k * self._dt_ns
        sample = self.twin.tick(ns * 1e-9)
        length, force = add_sensor_noise(self.rng, sample.length, sample.force,
                                         float(self.get_parameter("length_noise").value),
                                         float(self.get_parameter("force_noise").value))
        stamp = ns_to_stamp(ns)
        if self.pub_clock is not None and self._k % self._clock_every == 0:
            self.pub_clock.publish(Clock(clock=stamp))
            self._last_clock = ns * 1e-9
        msg = CylinderState()
        msg.header.stamp = stamp
        msg.header.frame_id = self._base
        msg.name = list(self.robot.actuator_names)
        msg.length = length.ravel().tolist()
        msg.force = force.ravel().tolist()
        self.pub_cyl.publish(msg)
        if self.pub_hydraulic is not None:
            self._hydraulic_pending.append((stamp, sample.velocity.copy(), sample.force.copy()))
        if self._k % self._state_every == 0:
            self._publish_state(sample, stamp)
        self._k += 1

    def _publish_hydraulics(self) -> None:
        """The chambers and the supply of the ticks this call simulated, computed at once (the
        offline twin's readings; one sample at a time cost 0.25 ms a tick, a quarter of a core
        at 1 kHz) and published with their own stamps, at most one timer period late."""
        stamps, velocity, force = zip(*self._hydraulic_pending)
        self._hydraulic_pending.clear()
        h = hydraulic_readings(self.robot, np.arange(len(stamps)), np.stack(velocity),
                               np.stack(force), self.rng,
                               float(self.get_parameter("pressure_noise").value))
        if not self.heard(self.pub_hydraulic):     # computed all the same: the noise's
            return                                  # draws do not depend on who listens
        names = list(self.robot.actuator_names)
        for i, stamp in enumerate(stamps):
            msg = HydraulicState()
            msg.header.stamp = stamp
            msg.header.frame_id = self._base
            msg.name = names
            msg.pressure_a = h.pressure_a[i].ravel().tolist()
            msg.pressure_b = h.pressure_b[i].ravel().tolist()
            msg.supply_pressure = float(h.supply_pressure[i])
            msg.supply_flow = float(h.supply_flow[i])
            self.pub_hydraulic.publish(msg)

    def _publish_state(self, sample, stamp) -> None:
        """The trunk's odometry (and /tf), the joint states and the foot contacts, each where
        someone hears it (:meth:`heard`)."""
        twin = self.twin
        tf = self.pub_tf is not None and self.heard(self.pub_tf)
        if tf or self.heard(self.pub_odom):
            body = twin.body()
            odom = Odometry()
            odom.header.stamp = stamp
            odom.header.frame_id = self._odom_frame
            odom.child_frame_id = self._base
            p, q = body.position, body.quaternion
            odom.pose.pose.position.x, odom.pose.pose.position.y, odom.pose.pose.position.z = (
                float(p[0]), float(p[1]), float(p[2]))
            o = odom.pose.pose.orientation
            o.w, o.x, o.y, o.z = (float(v) for v in q)
            odom.twist.twist.linear = _vector(body.linear_velocity)
            odom.twist.twist.angular = _vector(body.angular_velocity)
            self.pub_odom.publish(odom)
            if tf:
                self._publish_tf(odom)
        if self.heard(self.pub_joints):
            joints = JointState()
            joints.header.stamp = stamp
            joints.name = list(self.robot.joint_names_full)
            joints.position = sample.theta.ravel().tolist()
            joints.velocity = sample.theta_dot.ravel().tolist()
            joints.effort = sample.effort.ravel().tolist()
            self.pub_joints.publish(joints)
        if self.heard(self.pub_feet):
            forces = twin.foot_forces()
            feet = FootContacts()
            feet.header.stamp = stamp
            feet.header.frame_id = self._odom_frame
            feet.leg_name = list(self.robot.leg_names)
            feet.force = [_vector(f) for f in forces]
            feet.contact = in_contact(forces).tolist()
            self.pub_feet.publish(feet)
        why = twin.fallen()
        if why:
            # a fall: counted and said (the energy_optimizer fails the trial on it), and the
            # robot set back on its feet under the setpoint in force, as a person would
            self.fell, self.falls = why, self.falls + 1
            self.get_logger().error(f"the twin fell at {self._k * twin.dt:.2f} s: {why}; set "
                                    f"on its feet again (fall {self.falls})")
            cmd = twin.setpoints.at(self.sim_now()) or twin.command      # the control clock
            if cmd is not None:
                twin.stand_up(cmd.position)

    def _publish_tf(self, odom: Odometry) -> None:
        from geometry_msgs.msg import TransformStamped
        tf = TransformStamped()
        tf.header = odom.header
        tf.child_frame_id = odom.child_frame_id
        p = odom.pose.pose.position
        tf.transform.translation = Vector3(x=p.x, y=p.y, z=p.z)
        tf.transform.rotation = odom.pose.pose.orientation
        self.pub_tf.publish(self._tf_message(transforms=[tf]))

    def _diagnose(self) -> None:
        status = DiagnosticStatus(name=self._diag_name, hardware_id="mujoco")
        total = sum(self.rejected.values())
        status.level = DiagnosticStatus.WARN if total or self.fell else DiagnosticStatus.OK
        status.message = (f"fell {self.falls} time(s), last: {self.fell}" if self.fell else
                          (f"{total} setpoints rejected" if total else "tracking"))
        status.values = [KeyValue(key="accepted", value=str(self.accepted)),
                         KeyValue(key="rejected", value=str(total)),
                         KeyValue(key="simulated_s", value=f"{self._k * self.twin.dt:.3f}"),
                         KeyValue(key="lag_skipped_s", value=f"{self.lag_skipped:.3f}"),
                         KeyValue(key="setpoint_waits_given_up", value=str(self.waited_out)),
                         KeyValue(key="falls", value=str(self.falls))]
        if self._latency:
            lat = np.asarray(self._latency)
            status.values += [KeyValue(key="setpoint_latency_median_s", value=f"{np.median(lat):.4f}"),
                              KeyValue(key="setpoint_latency_max_s", value=f"{lat.max():.4f}")]
            if np.median(lat) > self.physics.setpoint_delay:
                status.level = DiagnosticStatus.WARN
                status.message = (f"setpoints arrive {np.median(lat) * 1e3:.0f} ms late, more "
                                  f"than physics.setpoint_delay: the twin extrapolates them")
            self._latency.clear()
        status.values += [KeyValue(key=k, value=str(v)) for k, v in sorted(self.rejected.items())]
        msg = DiagnosticArray()
        msg.header.stamp = to_stamp(self.sim_now())
        msg.status = [status]
        self.pub_diag.publish(msg)


    def run_figures(self) -> dict:
        """How the run went: simulated against wall seconds, setpoints, lag skipped."""
        wall = time.monotonic() - self._wall_start
        simulated = self._k * self.twin.dt
        return {"simulated_s": simulated, "wall_s": wall,
                "real_time_factor": simulated / wall if wall > 0 else 0.0,
                "lag_skipped_s": self.lag_skipped,
                # what the clock fell behind real_time_factor x wall time (on /clock: by a busy
                # machine or by waiting for the controller)
                "clock_slowed_s": max(0.0, wall * float(self.get_parameter(
                    "real_time_factor").value) - simulated - self.lag_skipped),
                "accepted": self.accepted,
                "rejected": sum(self.rejected.values()), "fell": self.fell}

    def destroy_node(self) -> None:
        """One closing line on stdout (what a log or a benchmark reads), then destroy."""
        f = self.run_figures()
        print(f"{self.NODE_NAME}: simulated {f['simulated_s']:.3f} s in {f['wall_s']:.3f} s "
              f"({f['real_time_factor']:.3f}x real time), lag skipped {f['lag_skipped_s']:.3f} s, "
              f"clock slowed {f['clock_slowed_s']:.3f} s, "
              f"setpoints accepted {f['accepted']}, rejected {f['rejected']}"
              + (f", fell: {f['fell']}" if f["fell"] else ""), flush=True)
        super().destroy_node()


def _vector(v) -> Vector3:
    return Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def main(args=None) -> int:
    """``ros2 run scalf_energy_ros scalf_physics_sim``."""
    return spin_nodes([PhysicsSim], args=args, events=True)


if __name__ == "__main__":
    raise SystemExit(main())
