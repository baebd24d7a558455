"""The simulated SCalf: joint commands in, what its sensors read out (MuJoCo; no ROS).

Everything a reading holds is MuJoCo's: the cylinder lengths and velocities are the tendons'
``actuator_length`` and ``actuator_velocity``, the forces ``actuator_force`` (negated: the
package's sign is positive for tension, docs/errata.md), the joint effort is the torque MuJoCo's
tendon geometry makes of those forces, the body's motion and the foot contact forces come from
the integration and the contact solver.

With ``seals=True`` the cylinders have the seals' friction of the robot's config (Eq. 35,
``robot.friction``): the servo loop sets the hydraulic force F_h, and the rod passes F_h - f_f(c') on to the leg, with
c' the piston's velocity at the start of the control period (held over it, as the force is).
The load cell reads the rod's force; F_h is what the chambers' pressures make
(docs/physics.md, "The cylinders' friction and the chambers"). Arrays are (n_legs, n_joints) in the config's leg and joint
order, matched to MuJoCo's objects by name once, at start.
"""
from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass
from typing import NamedTuple, Optional

import numpy as np

from ..model.equations import legs
from ..model.description.params import RobotParameters
from .balance import BalanceController, TrunkState
from .controller import JointCommand, JointController, SetpointBuffer, finite_command
from .mjcf import build_mjcf, leg_side
from .params import PhysicsParameters


CONTACT_THRESHOLD = 1.0     # N: a foot with a smaller normal force counts as in the air


class TwinSample(NamedTuple):
    """What the sensors read over one control period starting at time t (a named tuple: one
    is made every control tick)."""

    length: np.ndarray       # (n_legs, n_joints) cylinder lengths at t, m
    theta: np.ndarray        # (n_legs, n_joints) joint angles at t, rad
    theta_dot: np.ndarray    # (n_legs, n_joints) rad/s
    force: np.ndarray        # (n_legs, n_joints) cylinder forces over the period, N (package sign)
    effort: np.ndarray       # (n_legs, n_joints) their joint torques (MuJoCo's tendon geometry), N m
    velocity: np.ndarray     # (n_legs, n_joints) piston velocities at t, m/s (extending > 0)


def roll_pitch(quaternion):
    """Roll and pitch (rad) of a (w, x, y, z) quaternion."""
    w, x, y, z = (float(v) for v in quaternion)
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    return roll, pitch


def in_contact(foot_forces) -> np.ndarray:
    """Which feet touch the ground: normal (z) force above CONTACT_THRESHOLD."""
    return np.asarray(foot_forces)[..., 2] > CONTACT_THRESHOLD


@dataclass(frozen=True)
class BodyState:
    """The trunk's measured motion in the world (odom) frame."""

    position: np.ndarray            # (3,) m
    quaternion: np.ndarray          # (4,) w, x, y, z
    linear_velocity: np.ndarray     # (3,) m/s, world frame
    angular_velocity: np.ndarray    # (3,) rad/s, world frame

    @property
    def roll_pitch(self):
        """Roll and pitch of the trunk, rad."""
        return roll_pitch(self.quaternion)


def joint_limits(robot: RobotParameters) -> np.ndarray:
    """(n_legs, n_joints, 2): per leg and joint [min, max], the joint angles its cylinders'
    strokes allow (Eq. 42, each joint's sign included)."""
    lo, hi = legs.stroke_bounds(robot)
    ends = legs.joint_angles(robot, np.stack([lo, hi]))        # (2 ends, n_legs, n_joints)
    return np.moveaxis(np.sort(ends, axis=0), 0, -1)


class CommandLimits(NamedTuple):
    """What :func:`command_problem` holds a command to: the robot's, computed once."""

    low: np.ndarray            # (n_legs, n_joints) rad, the strokes' joint range
    high: np.ndarray
    max_speed: float           # rad/s
    max_torque: np.ndarray     # (n_legs, n_joints) N m


def command_limits(robot: RobotParameters) -> CommandLimits:
    """The limits of :func:`command_problem` for ``robot`` (a node computes them once, not at
    every setpoint: the joint range alone is an IK of both stroke ends)."""
    lim = joint_limits(robot)
    # a cylinder's moment arm (its line's distance from the joint) is at most min(a_i, b_i)
    strongest = np.maximum(robot.push_force_limit, robot.pull_force_limit)
    arm = np.stack([np.minimum(k.actuator.a, k.actuator.b) for k in robot.leg_kinds])
    return CommandLimits(lim[..., 0], lim[..., 1], float(robot.limits.max_joint_speed),
                         strongest * arm)


def command_problem(robot: RobotParameters, cmd: JointCommand,
                    limits: Optional[CommandLimits] = None) -> Optional[str]:
    """Why the twin refuses a joint command (None if it takes it): the rule of its inputs.
    ``limits``: :func:`command_limits` of ``robot``, where the caller keeps them."""
    if not finite_command(cmd):
        return "non-finite setpoint"
    lim = limits if limits is not None else command_limits(robot)
    if np.any(cmd.position < lim.low) or np.any(cmd.position > lim.high):
        return "setpoint outside the joint range of the strokes"
    if np.any(np.abs(cmd.velocity) > lim.max_speed):
        return "setpoint joint speed above max_joint_speed"
    if np.any(np.abs(cmd.effort) > lim.max_torque):
        return "feed-forward torque beyond what the cylinders can give"
    return None


def import_mujoco():
    """``mujoco``, imported without its OpenGL context unless ``MUJOCO_GL`` asks for one.

    The twin never renders. MuJoCo's import otherwise loads GLFW, which starts a subprocess to
    ask for its version: about 0.1 s of every process that walks the twin. ``MUJOCO_GL`` is
    read only while ``mujoco`` is first imported, so it is set for that moment, not for the
    process's children."""
    if "mujoco" in sys.modules:
        return sys.modules["mujoco"]
    unset = "MUJOCO_GL" not in os.environ
    if unset:
        os.environ["MUJOCO_GL"] = "disable"
    try:
        import mujoco
    finally:
        if unset:
            os.environ.pop("MUJOCO_GL", None)
    return mujoco


class Twin:
    """SCalf in MuJoCo with its joint controller."""

    def __init__(self, robot: RobotParameters, physics: PhysicsParameters, *,
                 standing: float = 0.6, seals: bool = False) -> None:
        mujoco = import_mujoco()
        self._mj = mujoco
        self.robot, self.physics = robot, physics
        self.xml = build_mjcf(robot, physics, standing=standing)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        self.controller = JointController(robot, physics)
        # Eq. 35, the seals' own (None: frictionless cylinders, the twin's default)
        self.friction = robot.friction.force_of_velocity if seals else None
        self.substeps = physics.substeps
        self.dt = 1.0 / physics.control_rate
        name = lambda kind, s: mujoco.mj_name2id(self.model, kind, s)  # noqa: E731
        joints = [name(mujoco.mjtObj.mjOBJ_JOINT, j) for j in robot.joint_names_full]
        shape = robot.actuator_shape
        self.qpos_index = self.model.jnt_qposadr[joints].reshape(shape)
        self.dof_index = self.model.jnt_dofadr[joints].reshape(shape)
        self.actuator_index = np.array([name(mujoco.mjtObj.mjOBJ_ACTUATOR, a)
                                        for a in robot.actuator_names]).reshape(shape)
        self.trunk = name(mujoco.mjtObj.mjOBJ_BODY, "trunk")
        # each geom's leg (-1: not a foot), for the contacts read every control tick
        self._n_legs = len(robot.leg_names)
        self._foot_leg = [-1] * self.model.ngeom
        for i, leg in enumerate(robot.leg_names):
            self._foot_leg[name(mujoco.mjtObj.mjOBJ_GEOM, f"{leg}_foot")] = i
        self._velocity = np.zeros(6)         # mj_objectVelocity's output, reused
        mujoco.mj_forward(self.model, self.data)
        self._moment_index = self._moment_positions()
        self.command: Optional[JointCommand] = None     # used until a setpoint is buffered
        self.balance: Optional[BalanceController] = None   # the free base's reactive layer
        if physics.base == "free":
            self.balance = BalanceController(
                physics.balance, [leg_side(physics, n) for n in robot.leg_names],
                [1.0 if n in robot.front_legs else -1.0 for n in robot.leg_names],
                [k.leg for k in robot.leg_kinds],
                centre_height_offset=robot.foot_radius - robot.hip_offset_z,
                gravity=robot.gravity, knees=[k.knee for k in robot.leg_kinds])
        self.push_force = np.zeros(3)        # a push on the trunk, N (world frame)
        self.push_until = -1.0
        self.setpoints = SetpointBuffer(physics.setpoint_delay)

    def _moment_positions(self) -> np.ndarray:
        """Where each actuator's moment about its own joint sits in the sparse moment array."""
        d = self.data
        out = np.empty(self.actuator_index.shape, dtype=np.int64)
        for (i, j), act in np.ndenumerate(self.actuator_index):
            adr, nnz = int(d.moment_rowadr[act]), int(d.moment_rownnz[act])
            cols = np.asarray(d.moment_colind[adr:adr + nnz])
            hit = np.flatnonzero(cols == self.dof_index[i, j])
            if hit.size != 1:
                raise RuntimeError(f"actuator {act} has no moment about its joint")
            out[i, j] = adr + hit[0]
        return out

    # -- state ---------------------------------------------------------------------------
    def reset(self, theta) -> None:
        """Joints at ``theta`` (n_legs, n_joints), everything at rest, the trunk at standing height."""
        d = self.data
        self._mj.mj_resetData(self.model, d)
        d.qpos[self.qpos_index] = np.asarray(theta, dtype=float)
        self._mj.mj_forward(self.model, d)

    def stand_up(self, theta) -> None:
        """After a fall: the robot set back on its feet where it lies (a person lifting it),
        its joints at ``theta``, upright on its heading, at rest; the balance layer starts
        afresh. Its position over the ground is kept, so the odometry does not jump."""
        m, d = self.model, self.data
        x, y = (float(v) for v in d.xpos[self.trunk][:2])
        r = np.asarray(d.xmat[self.trunk]).reshape(3, 3)
        yaw = math.atan2(r[1, 0], r[0, 0])
        self._mj.mj_resetData(m, d)                 # the standing pose, at the origin
        if self.physics.base == "free":
            d.qpos[0:2] = (x, y)
            d.qpos[3:7] = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        else:                                        # the rig: its x slide
            d.qpos[m.jnt_qposadr[self._mj.mj_name2id(m, self._mj.mjtObj.mjOBJ_JOINT,
                                                     "rig_x")]] = x
        d.qpos[self.qpos_index] = np.asarray(theta, dtype=float)
        self._mj.mj_forward(m, d)
        if self.balance is not None:
            self.balance.heading = None

    def set_joint_angles(self, theta) -> None:
        """Place the joints (kinematics only: lengths, moments, sites) without stepping."""
        self.data.qpos[self.qpos_index] = np.asarray(theta, dtype=float)
        self._mj.mj_forward(self.model, self.data)

    def moment(self) -> np.ndarray:
        """dc/dtheta of each cylinder about its joint (MuJoCo's tendon Jacobian), m/rad."""
        return np.asarray(self.data.actuator_moment)[self._moment_index]

    def body(self) -> BodyState:
        """The trunk's pose and velocity in the world frame."""
        d = self.data
        vel = np.zeros(6)
        self._mj.mj_objectVelocity(self.model, d, self._mj.mjtObj.mjOBJ_BODY, self.trunk, vel, 0)
        return BodyState(position=np.asarray(d.xpos[self.trunk]).copy(),
                         quaternion=np.asarray(d.xquat[self.trunk]).copy(),
                         linear_velocity=vel[3:].copy(), angular_velocity=vel[:3].copy())

    def fallen(self) -> Optional[str]:
        """Why the robot counts as fallen (None while it stands): trunk low or tilted."""
        body = self.body()
        if body.position[2] < self.physics.fall_height:
            return f"trunk at {body.position[2]:.3f} m, below fall_height"
        roll, pitch = body.roll_pitch
        if max(abs(roll), abs(pitch)) > self.physics.fall_pitch:
            return f"trunk tilted (roll {roll:.2f}, pitch {pitch:.2f} rad) beyond fall_pitch"
        return None

    def foot_forces(self) -> np.ndarray:
        """Ground force on each foot in the world frame, (n_legs, 3) N (zero in the air)."""
        m, d = self.model, self.data
        out = np.zeros((self._n_legs, 3))
        f6 = np.zeros(6)
        for k in range(d.ncon):
            c = d.contact[k]
            for geom, sign in ((c.geom2, 1.0), (c.geom1, -1.0)):
                leg = self._foot_leg[int(geom)]
                if leg >= 0:
                    self._mj.mj_contactForce(m, d, k, f6)
                    # geom1's force on geom2, along the normal from geom1 to geom2
                    out[leg] += sign * (np.asarray(c.frame).reshape(3, 3).T @ f6[:3])
        return out

    # -- control -------------------------------------------------------------------------
    def control(self, t: float, reading_theta=None, reading_rate=None) -> None:
        """One control tick at time ``t`` (the setpoints' clock): the buffered setpoint of
        t - setpoint_delay (else the standing command), PD + feed-forward to forces.
        ``reading_theta``, ``reading_rate``: the joints as read at ``t`` (:meth:`tick` has them
        already), else read here."""
        cmd = self.setpoints.at(t)
        when = t - self.setpoints.delay
        # the balance controller is the walking layer: before the bus's first setpoint the
        # twin stands on its joints' position loops (free of them, the stance legs' rolling
        # hips let the legs splay, and the trunk fell sideways in 0.9 s of standing)
        balance = self.balance if cmd is not None else None
        if cmd is None:
            cmd, when = self.command, t
        if cmd is None:
            return
        if reading_theta is None:
            reading_theta = np.asarray(self.data.qpos)[self.qpos_index]
            reading_rate = np.asarray(self.data.qvel)[self.dof_index]
        if balance is not None:
            trunk, contact = self.trunk_state(), self._touching()
            cmd = balance.command(t, trunk, contact, reading_theta, cmd)
        tau = self.controller.torque(cmd, when, reading_theta, reading_rate)
        if balance is not None:
            balance.stance_torque(trunk, contact, reading_rate, tau)
        hydraulic = self.controller.cylinder_force(tau, self.moment())
        if self.friction is not None:
            velocity = self.data.actuator_velocity[self.actuator_index]
            hydraulic = hydraulic - self.friction(velocity)
        self.data.ctrl[self.actuator_index] = hydraulic
        self.data.xfrc_applied[self.trunk, :3] = self.push_force if t < self.push_until else 0.0

    def push(self, t: float, impulse, duration: float = 0.1) -> None:
        """Push the trunk from control time ``t``: ``impulse`` (N s, world frame, 3 values)
        spread over ``duration`` s, at the trunk's centre."""
        self.push_force = np.asarray(impulse, dtype=float) / duration
        self.push_until = t + duration

    def trunk_state(self) -> TrunkState:
        """The trunk's roll, heading and velocities for the balance controller (the values
        :meth:`body` gives, without its copies: this runs every control tick)."""
        d, vel = self.data, self._velocity
        self._mj.mj_objectVelocity(self.model, d, self._mj.mjtObj.mjOBJ_BODY, self.trunk, vel, 0)
        return TrunkState(d.xmat[self.trunk], vel[3:], vel[:3])

    def contacts(self) -> np.ndarray:
        """Which feet touch the ground (a contact of the foot's geom), (n_legs,) bool."""
        return np.array(self._touching())

    def _touching(self) -> list:
        """:meth:`contacts` as a list of bools (every control tick on the free base: MuJoCo's
        contact pairs read as one array, not contact by contact)."""
        out = [False] * self._n_legs
        foot_leg = self._foot_leg
        for geom in self.data.contact.geom.ravel().tolist():
            leg = foot_leg[geom]
            if leg >= 0:
                out[leg] = True
        return out

    def step(self) -> None:
        """Advance one control period (``substeps`` MuJoCo steps under the held forces)."""
        self._mj.mj_step(self.model, self.data, self.substeps)

    def tick(self, t: float) -> TwinSample:
        """One control period from time ``t``: read the sensors, control, step. The lengths and
        joint states are those at t, the forces and joint torques what MuJoCo applied after."""
        d = self.data
        length = d.actuator_length[self.actuator_index]
        velocity = d.actuator_velocity[self.actuator_index]
        theta = d.qpos[self.qpos_index]
        theta_dot = d.qvel[self.dof_index]
        self.control(t, theta, theta_dot)
        self.step()
        return TwinSample(length, theta, theta_dot, -d.actuator_force[self.actuator_index],
                          d.qfrc_actuator[self.dof_index], velocity)
