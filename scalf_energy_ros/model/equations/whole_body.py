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


def _point(length, s, c, phi_dot, phi_ddot):
    """Position and acceleration of a point ``length`` from a joint along the angle phi whose
    sine and cosine are ``s`` and ``c``."""
    w2 = phi_dot * phi_dot
    return (-length * s, -length * c,
            -length * (c * phi_ddot - s * w2), length * (s * phi_ddot + c * w2))


def _turned(s, c, angle):
    """sin and cos of phi + angle from those of phi (angle a constant)."""
    sa, ca = np.sin(angle), np.cos(angle)
    return s * ca + c * sa, c * ca - s * sa


def link_dynamics(leg: LegParameters, theta, theta_dot, theta_ddot):
    """For the thigh and then the shank: ``(x, z, a_x, a_z, phi_ddot)``, the COM below the hip
    frame, its acceleration relative to the hip and the link's angular acceleration.

    Args:
        theta, theta_dot, theta_ddot: hip and knee pitch, shape (..., 2).
    """
    t1, t12 = theta[..., 0], theta[..., 0] + theta[..., 1]
    w1, w12 = theta_dot[..., 0], theta_dot[..., 0] + theta_dot[..., 1]
    a1, a12 = theta_ddot[..., 0], theta_ddot[..., 0] + theta_ddot[..., 1]
    s1, c1 = np.sin(t1), np.cos(t1)
    s12, c12 = np.sin(t12), np.cos(t12)
    x1, z1, ax1, az1 = _point(leg.thigh_com_distance, *_turned(s1, c1, leg.thigh_com_angle),
                              w1, a1)
    kx, kz, akx, akz = _point(leg.thigh_length, s1, c1, w1, a1)              # the knee
    x2, z2, ax2, az2 = _point(leg.shank_com_distance, *_turned(s12, c12, leg.shank_com_angle),
                              w12, a12)
    return ((x1, z1 - leg.hip_length, ax1, az1, a1),
            (kx + x2, kz + z2 - leg.hip_length, akx + ax2, akz + az2, a12))


def ground_wrench(robot: RobotParameters, theta, theta_dot, theta_ddot, body_z_ddot=0.0):
    """V = [F_x, F_z, T_y] the stance feet must give the robot, shape (..., 3).

    Args:
        theta, theta_dot, theta_ddot: sagittal joint motion of every leg, shape
            (..., n_legs, 2) (hip and knee pitch).
        body_z_ddot: the trunk's vertical acceleration, broadcast to (...,), m/s^2.
    """
    g = robot.gravity
    up_body = g + np.asarray(body_z_ddot, dtype=float)[..., None]
    fx = fz = ty = 0.0
    for kind, legs in robot.kind_groups():
        leg = kind.leg
        hip_x = robot.hip_x[legs]
        links = link_dynamics(leg, theta[..., legs, :], theta_dot[..., legs, :],
                              theta_ddot[..., legs, :])
        for (x, z, ax, az, alpha), mass, inertia in zip(
                links, (leg.thigh_mass, leg.shank_mass), (leg.thigh_inertia, leg.shank_inertia)):
            up = up_body + az
            fx = fx + mass * ax.sum(-1)
            fz = fz + mass * up.sum(-1)
            ty = ty + (mass * ((z + robot.hip_offset_z) * ax - (x + hip_x) * up)
                       + inertia * alpha).sum(-1)
    fz = fz + robot.body_mass * up_body[..., 0]
    fx = fx + robot.body_mass * robot.body_acceleration
    return np.stack(np.broadcast_arrays(fx, fz, ty), -1)
