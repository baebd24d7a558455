"""The whole robot along a gait: trajectory -> IK -> foot forces -> torques -> cylinders.

This is the forward path shared by the predictor (energy per cycle), the trajectory publisher
(setpoints and feed-forward torques) and the simulated sensors (cylinder lengths and forces).
Arrays carry the axes (..., n_samples, n_legs[, 2]) where ``...`` is the gait set's shape.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..equations import dynamics, hydraulics, kinematics, legs
from ..errors import UnreachableError
from ..description.params import Gait, RobotParameters, validate_gait, validate_support_model
from ..equations.support import body_foot_motion, foot_forces
from ..equations.whole_body import ground_wrench
from ..equations.trajectory import FootMotion, leg_phases


@dataclass(frozen=True)
class RobotState:
    """Everything the model knows about the robot at a set of instants."""

    motion: FootMotion           # foot targets, fields of shape (..., N, n_legs)
    theta: np.ndarray            # joint angles, (..., N, n_legs, n_joints), rad
    theta_dot: np.ndarray        # rad/s
    theta_ddot: np.ndarray       # rad/s^2
    foot_force: np.ndarray       # ground force on each foot (x, z), (..., N, n_legs, 2), N
    torque: np.ndarray           # joint torques, (..., N, n_legs, n_joints), N m
    cylinder_length: np.ndarray  # (..., N, n_legs, n_joints), m
    cylinder_velocity: np.ndarray  # (..., N, n_legs, n_joints), m/s
    cylinder_force: np.ndarray   # (..., N, n_legs, n_joints), N (Eq. 44 inverted)

    @property
    def stance(self) -> np.ndarray:
        """Stance flags, (..., N, n_legs)."""
        return self.motion.stance

    def of_legs(self, legs) -> "RobotState":
        """The same state for a subset of legs (leg axis in ``legs`` order): what
        ``robot_state(..., legs=legs)`` gives, without evaluating the legs again."""
        legs = list(legs)
        motion, force = select_legs(self.motion, self.foot_force, legs)
        return RobotState(motion=motion, foot_force=force, **{
            name: getattr(self, name)[..., legs, :] for name in
            ("theta", "theta_dot", "theta_ddot", "torque", "cylinder_length",
             "cylinder_velocity", "cylinder_force")})


def _expand(gait: Gait, extra_dims: int) -> Gait:
    g = gait.arrays()
    return Gait(*(np.asarray(getattr(g, n))[(...,) + (None,) * extra_dims]
                  for n in ("step_length", "gait_cycle", "step_height", "standing_height",
                            "duty_cycle")))


def support_state(robot: RobotParameters, gait: Gait, cycle_phase, support_model: str = "paper",
                  *, check: bool = True):
    """Foot targets of every leg and the ground forces on them at robot cycle phases.

    Returns:
        ``(motion, foot_force)``: a :class:`FootMotion` with fields (..., N, n_legs) and forces
        (..., N, n_legs, 2).
    """
    return _support_state(robot, gait, cycle_phase, support_model, check)[:2]


def _support_state(robot: RobotParameters, gait: Gait, cycle_phase, support_model: str,
                   check: bool):
    """:func:`support_state` and, where the forces needed them (``trunk``), every leg's
    sagittal joint motion ``(theta, theta_dot, theta_ddot, J)`` (else None)."""
    validate_gait(gait)
    validate_support_model(support_model)
    g2 = _expand(gait, 2)                       # fields (G..., 1, 1)
    phases = leg_phases(robot.phase_offsets, cycle_phase)   # (..., N, n_legs)
    motion, lift = body_foot_motion(support_model, g2, phases, robot.gravity)
    if check:
        ok = np.ones(np.shape(motion.x), dtype=bool)
        for kind, which in robot.kind_groups():
            ok[..., which] = kinematics.reachable(kind.leg, motion.x[..., which],
                                                  motion.z[..., which])
        if not np.all(ok):
            bad = np.argwhere(~ok)[0]
            leg = robot.leg_kinds[int(bad[-1])].leg
            raise UnreachableError(
                f"gait is unreachable: foot at x={motion.x[tuple(bad)]:.4f} m, "
                f"z={motion.z[tuple(bad)]:.4f} m lies outside the leg's workspace "
                f"(hip-to-foot distance in [{abs(leg.thigh_length - leg.shank_length):.3f}, "
                f"{leg.thigh_length + leg.shank_length:.3f}] m)", parameter="standing_height")
    wrench = joints = None
    if support_model == "trunk":       # the whole robot's Newton-Euler, the bounce included
        joints = _sagittal_motion(robot, motion)
        wrench = ground_wrench(robot, *joints[:3], lift[..., 0])   # one bounce, every leg
    force = foot_forces(robot, support_model, robot.hip_x + motion.x,
                        robot.hip_offset_z + motion.z, motion.stance,
                        np.asarray(gait.duty_cycle)[(...,) + (None,)], wrench)
    return motion, force, joints


def _sagittal_motion(robot: RobotParameters, motion: FootMotion):
    """Hip and knee pitch of every leg (IK, Eq. 1-4), each by its kind: theta, theta_dot,
    theta_ddot (..., n_legs, 2) and the foot Jacobian (..., n_legs, 2, 2)."""
    shape = np.shape(motion.x) + (2,)
    parts = tuple(np.empty(shape) for _ in range(3)) + (np.empty(shape + (2,)),)
    position, velocity, acceleration = motion.position, motion.velocity, motion.acceleration
    for kind, which in robot.kind_groups():
        one = kinematics.joint_motion(kind.leg, position[..., which, :], velocity[..., which, :],
                                      acceleration[..., which, :], check=False, knee=kind.knee)
        for whole, piece in zip(parts, one):
            whole[(..., which) + (slice(None),) * (piece.ndim - position.ndim + 1)] = piece
    return parts


def _joints_of(joints, legs):
    """The legs ``legs`` of a ``(theta, theta_dot, theta_ddot, J)`` (the leg axis is the
    third from last of J)."""
    theta, theta_dot, theta_ddot, jac = joints
    return (theta[..., legs, :], theta_dot[..., legs, :], theta_ddot[..., legs, :],
            jac[..., legs, :, :])


def select_legs(motion: FootMotion, force: np.ndarray, legs):
    """The same motion and forces for a subset of legs (leg axis in ``legs`` order)."""
    legs = list(legs)
    return (FootMotion(*(getattr(motion, f)[..., legs] for f in
                         ("x", "z", "x_dot", "z_dot", "x_ddot", "z_ddot", "stance", "phase"))),
            force[..., legs, :])


def leg_state(robot: RobotParameters, motion: FootMotion, force: np.ndarray,
              legs=None, joints=None) -> RobotState:
    """IK, inverse dynamics with the foot forces, and the cylinders for given foot motions of
    the legs ``legs`` (indices; default all), each leg by its own kind (:mod:`.legs`).
    ``joints``: the legs' sagittal joint motion of these foot motions where already solved
    (``(theta, theta_dot, theta_ddot, J)``, leg axis as ``motion``'s), so IK is not repeated."""
    groups = robot.kind_groups(legs)
    if len(groups) == 1:
        parts = _kind_state(robot, groups[0][0], motion.position, motion.velocity,
                            motion.acceleration, force, joints)
    else:
        position, velocity, acceleration = motion.position, motion.velocity, motion.acceleration
        shape = np.broadcast_shapes(position.shape, np.shape(force))[:-1] + (robot.n_joints,)
        parts = tuple(np.empty(shape) for _ in range(6))
        for kind, pos in groups:
            one = _kind_state(robot, kind, position[..., pos, :], velocity[..., pos, :],
                              acceleration[..., pos, :], np.asarray(force)[..., pos, :],
                              None if joints is None else _joints_of(joints, pos))
            for whole, piece in zip(parts, one):
                whole[..., pos, :] = piece
    theta, theta_dot, theta_ddot, torque, length, arm = parts
    return RobotState(motion=motion, theta=theta, theta_dot=theta_dot, theta_ddot=theta_ddot,
                      foot_force=force, torque=torque, cylinder_length=length,
                      cylinder_velocity=-arm * theta_dot, cylinder_force=torque / arm)


def _kind_state(robot: RobotParameters, kind, position, velocity, acceleration, force,
                joints=None):
    """(theta, theta_dot, theta_ddot, torque, cylinder length, signed moment arm) of legs of
    one kind, per joint: Eq. 1-4 on its knee's branch (or ``joints``, solved already),
    Eq. 5-16, Eq. 36 and 44 on its mounts."""
    theta, theta_dot, theta_ddot, jac = (joints if joints is not None else
                                         kinematics.joint_motion(kind.leg, position, velocity,
                                                                 acceleration, check=False,
                                                                 knee=kind.knee))
    torque = dynamics.joint_torques(kind.leg, theta, theta_dot, theta_ddot, robot.gravity,
                                    jac=jac, foot_force=force)
    # the rolling hip, when the leg has one, at 0 and free of load (precondition (a))
    theta, theta_dot, theta_ddot, torque = (kind.with_all_joints(v) for v in
                                            (theta, theta_dot, theta_ddot, torque))
    length = hydraulics.cylinder_lengths(kind.actuator, legs.mirrored(kind, theta))
    arm = legs.mirrored(kind, hydraulics.moment_arm(kind.actuator, length))
    return theta, theta_dot, theta_ddot, torque, length, arm


def robot_state(robot: RobotParameters, gait: Gait, cycle_phase, support_model: str = "paper",
                *, check: bool = True, legs=None) -> RobotState:
    """Evaluate the model at robot cycle phases (RF phase; 0 = RF touchdown).

    Args:
        robot: The robot description.
        gait: A gait or a set of gaits of shape G.
        cycle_phase: Phases of shape (N,) or G + (N,).
        support_model: one of ``SUPPORT_MODELS`` (:mod:`.support`).
        check: Raise on unreachable foot positions (else NaN propagates).
        legs: Indices of the legs to evaluate (default all); the support forces still see
            every foot. The leg axis of the result follows this order.

    Raises:
        InvalidParameterError, UnreachableError.
    """
    motion, force, joints = _support_state(robot, gait, cycle_phase, support_model, check)
    if legs is not None:
        motion, force = select_legs(motion, force, legs)
        if joints is not None:
            joints = _joints_of(joints, list(legs))
    return leg_state(robot, motion, force, legs, joints)
