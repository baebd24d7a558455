"""Hydraulic actuators: friction (Eq. 35), cylinder lengths (Eq. 36), joint angles from
lengths (Eq. 42) and joint torque from force (Eq. 44, corrected).

The actuator axis is last: the rolling hip's cylinder first when the leg has one, then hip pitch
and knee pitch (:class:`.params.ActuatorGeometry`). Lengths in m, forces in N, angles in rad.
"""
from __future__ import annotations

import numpy as np

from ..errors import StrokeLimitError
from ..description.params import ActuatorGeometry, FrictionParameters


def friction_force(friction: FrictionParameters, piston_velocity) -> np.ndarray:
    """f_f(x_p') of Eq. 35, N; f_f(0) = 0 (errata), sign of x_p' (the law is stated once, in
    :func:`kernels.friction_force_of`)."""
    return friction.force_of_velocity(np.asarray(piston_velocity, dtype=float))


def friction_power(friction: FrictionParameters, piston_velocity) -> np.ndarray:
    """Heat rate f_f(x_p') x_p' of Eq. 34, W; never negative (:func:`kernels.friction_power_of`)."""
    return friction.power_of_velocity(np.asarray(piston_velocity, dtype=float))


def mount_angle(actuator: ActuatorGeometry, theta) -> np.ndarray:
    """Triangle angle alpha_i between the mounts a_i and b_i for joint angles theta, rad
    (Eq. 36/42: alpha_1 = pi/2 - theta1 - (e1 + e2), alpha_2 = pi - theta2 - (e3 - e4);
    :attr:`.ActuatorGeometry.mount_angle_zero`)."""
    return actuator.mount_angle_zero - np.asarray(theta, dtype=float)


def cylinder_lengths(actuator: ActuatorGeometry, theta) -> np.ndarray:
    """Cylinder lengths c_i from joint angles (Eq. 36), shape (..., n_joints), m."""
    a, b = actuator.a, actuator.b
    return np.sqrt(a ** 2 + b ** 2 - 2 * a * b * np.cos(mount_angle(actuator, theta)))


def length_in_range(actuator: ActuatorGeometry, length, *, stroke: bool = True) -> np.ndarray:
    """Whether each length is finite and inside the stroke (or only the geometric range)."""
    length = np.asarray(length, dtype=float)
    lo = actuator.stroke_min if stroke else actuator.geometric_min
    hi = actuator.stroke_max if stroke else actuator.geometric_max
    out = np.empty(length.shape, dtype=bool)
    for i in range(length.shape[-1]):                 # NaN and inf fail the comparisons
        col = length[..., i]
        out[..., i] = (col >= float(lo[i])) & (col <= float(hi[i]))
    return out


def _by_joint(kernels_by_joint, length) -> np.ndarray:
    """``kernels_by_joint[i](length[..., i])`` for each joint i, one column at a time."""
    c = np.asarray(length, dtype=float)
    out = np.empty(c.shape)
    for i, kernel in enumerate(kernels_by_joint):
        out[..., i] = kernel(c[..., i])
    return out


def check_stroke(actuator: ActuatorGeometry, length, what: str = "trajectory") -> None:
    """Raise if any cylinder length leaves its stroke limits.

    Raises:
        StrokeLimitError: naming the cylinder, the worst length and the limit.
    """
    length = np.asarray(length, dtype=float)
    for i, name in enumerate(actuator.cylinder_labels):
        col = length[..., i]
        lo, hi = actuator.stroke_min[i], actuator.stroke_max[i]
        if np.any(col < lo) or np.any(col > hi) or not np.all(np.isfinite(col)):
            worst = float(np.nanmin(col)) if np.nanmin(col) < lo else float(np.nanmax(col))
            raise StrokeLimitError(
                f"{what} needs the {name} cylinder at {worst:.4f} m, outside its stroke "
                f"[{lo:.3f}, {hi:.3f}] m", parameter=f"{name} cylinder length")


def joint_angles(actuator: ActuatorGeometry, length) -> np.ndarray:
    """Joint angles theta_i from cylinder lengths (Eq. 42), rad; NaN outside |a-b|..a+b."""
    with np.errstate(invalid="ignore"):
        return joint_angles_in_range(actuator, length)


def joint_angles_in_range(actuator: ActuatorGeometry, length) -> np.ndarray:
    """:func:`joint_angles` for lengths already checked to lie in the geometric range.

    The same Eq. 42 as :func:`kernels.joint_angle_of` (the live monitor's per-sample form)."""
    return _by_joint(actuator.angle_kernels, length)


def moment_arm(actuator: ActuatorGeometry, length) -> np.ndarray:
    """Moment arm a_i sin(psi_i) of the cylinder force about the joint (corrected Eq. 44), m.

    cos psi = (a^2 + c^2 - b^2) / (2 a c); the paper prints sqrt(1 - cos(psi)) where
    sqrt(1 - cos^2(psi)) = sin(psi) is meant (docs/errata.md). Equals |dc/dtheta|.
    """
    with np.errstate(invalid="ignore", divide="ignore"):
        return moment_arm_in_range(actuator, length)


def moment_arm_in_range(actuator: ActuatorGeometry, length) -> np.ndarray:
    """:func:`moment_arm` for lengths already checked to lie in the geometric range.

    cos psi = (a^2 + c^2 - b^2) / (2 a c), evaluated as in :func:`kernels.moment_arm_of`."""
    return _by_joint(actuator.arm_kernels, length)


def joint_torque_from_force(actuator: ActuatorGeometry, length, force) -> np.ndarray:
    """tau_i = f_i a_i sin(psi_i) (corrected Eq. 44), N m."""
    return np.asarray(force, dtype=float) * moment_arm(actuator, length)


def cylinder_force_from_torque(actuator: ActuatorGeometry, length, torque) -> np.ndarray:
    """Inverse of Eq. 44: the force a sensor reads for a joint torque, N."""
    return np.asarray(torque, dtype=float) / moment_arm(actuator, length)


def cylinder_velocity(actuator: ActuatorGeometry, theta, theta_dot) -> np.ndarray:
    """Piston velocity x_p' = dc/dt = -(moment arm) theta_dot (time derivative of Eq. 36), m/s."""
    return -moment_arm(actuator, cylinder_lengths(actuator, theta)) * np.asarray(theta_dot)
