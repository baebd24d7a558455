"""The wrench the ground must give the whole robot: Newton-Euler of the trunk and every link.

The paper's V = [M a, M g, 0] (Sec. 2.3) is the trunk's weight alone. The ground carries more:
the legs' weight, and the forces that accelerate them. A swing leg that lifts its foot at 3 g
pushes its hip down, and the stance feet take that push. At a short cycle this shifts the
load between the front and the hind foot by a fifth (docs/model.md, "The trunk's motion").

For the trunk (mass M at the body origin, no pitch, vertical acceleration z_b'') and each link
i of each leg (mass m_i, COM r_i in the body frame, absolute pitch angle phi_i, inertia I_i about
its COM), the feet's ground forces F_k at r_k must satisfy, in the sagittal plane:

    sum F_x = sum_i m_i a_ix
    sum F_z = M (g + z_b'') + sum_i m_i (g + a_iz)
    sum (z_k F_xk - x_k F_zk) = sum_i m_i (z_i a_ix - x_i (g + a_iz)) + I_i phi_i''

with a_i = (0, z_b'') + the link's acceleration relative to the trunk. The third row is the
moment about the body origin, in the sign of Eq. 21's B.

The link COMs are those of Eq. 5-16: the thigh's at l_m1 turned by epsilon1 from the thigh, the
shank's at l_m2 turned by epsilon2, with phi = theta1 + epsilon1 and theta1 + theta2 + epsilon2
(a positive angle swings the foot backwards: x = -l sin phi, z = -l cos phi below the hip pitch
axis, which is l0 below the hip).
"""
from __future__ import annotations

import numpy as np

from ..description.params import LegParameters, RobotParameters


def _point(length, phi, phi_dot, phi_ddot):
    """Position and acceleration of a point ``length`` from a joint along angle phi."""
    s, c = np.sin(phi), np.cos(phi)
    w2 = phi_dot * phi_dot
    return (-length * s, -length * c,
            -length * (c * phi_ddot - s * w2), length * (s * phi_ddot + c * w2))


def link_dynamics(leg: LegParameters, theta, theta_dot, theta_ddot):
    """For the thigh and the shank: COM (x, z) below the hip frame, their accelerations and
    the angular accelerations, each of shape (..., 2) [thigh, shank].

    Args:
        theta, theta_dot, theta_ddot: hip and knee pitch, shape (..., 2).
    """
    t1, t2 = theta[..., 0], theta[..., 1]
    w1, w2 = theta_dot[..., 0], theta_dot[..., 1]
    a1, a2 = theta_ddot[..., 0], theta_ddot[..., 1]
    x1, z1, ax1, az1 = _point(leg.thigh_com_distance, t1 + leg.thigh_com_angle, w1, a1)
    kx, kz, akx, akz = _point(leg.thigh_length, t1, w1, a1)              # the knee
    x2, z2, ax2, az2 = _point(leg.shank_com_distance, t1 + t2 + leg.shank_com_angle, w1 + w2,
                              a1 + a2)
    x = np.stack([x1, kx + x2], -1)
    z = np.stack([z1, kz + z2], -1) - leg.hip_length
    ax = np.stack([ax1, akx + ax2], -1)
    az = np.stack([az1, akz + az2], -1)
    alpha = np.stack([a1, a1 + a2], -1)
    return x, z, ax, az, alpha


def ground_wrench(robot: RobotParameters, theta, theta_dot, theta_ddot, body_z_ddot=0.0):
    """V = [F_x, F_z, T_y] the stance feet must give the robot, shape (..., 3).

    Args:
        theta, theta_dot, theta_ddot: sagittal joint motion of every leg, shape
            (..., n_legs, 2) (hip and knee pitch).
        body_z_ddot: the trunk's vertical acceleration, broadcast to (...,), m/s^2.
    """
    g = robot.gravity
    az_body = np.asarray(body_z_ddot, dtype=float)
    fx = fz = ty = 0.0
    for kind, legs in robot.kind_groups():
        leg = kind.leg
        x, z, ax, az, alpha = link_dynamics(leg, theta[..., legs, :], theta_dot[..., legs, :],
                                            theta_ddot[..., legs, :])
        x = x + robot.hip_x[legs][:, None]
        z = z + robot.hip_offset_z
        mass = np.array([leg.thigh_mass, leg.shank_mass])
        inertia = np.array([leg.thigh_inertia, leg.shank_inertia])
        up = g + az + az_body[..., None, None]
        fx = fx + (mass * ax).sum((-1, -2))
        fz = fz + (mass * up).sum((-1, -2))
        ty = ty + (mass * (z * ax - x * up) + inertia * alpha).sum((-1, -2))
    fz = fz + robot.body_mass * (g + az_body)
    fx = fx + robot.body_mass * robot.body_acceleration
    return np.stack(np.broadcast_arrays(fx, fz, ty), -1)
