"""The ground forces on the feet from the measured joint torques: Eq. 16 solved for F_G.

Eq. 5 and the corrected Eq. 16 give the joint torques of a leg as
tau = D(q) q'' + H(q, q') q' + G(q) - J^T F_G. With tau measured (the cylinder forces through
Eq. 44) and q, q', q'' from the lengths (Eq. 42), the foot force follows,
F_G = J^-T (D q'' + H q' + G - tau), for every leg in stance or swing (a swing foot's force
comes out near zero). Only the paper's two pitch joints enter: the rolling hip, where there is
one, adds nothing in the sagittal plane.

Over whole gait cycles the robot's vertical momentum returns to where it started, so the mean of
the feet's vertical forces is the weight of everything they carry: the trunk and the four legs.
That identifies the trunk's mass (a payload included) from the torques alone, independent of
the support model, the gait, flight phases and the tracking controller.
"""
from __future__ import annotations

import numpy as np

from ..description.params import RobotParameters
from ..equations import dynamics, kinematics


def ground_forces(robot: RobotParameters, theta, theta_dot, theta_ddot, torque) -> np.ndarray:
    """[f_x, f_z] on every foot, shape (..., n_legs, 2), N, in the hip frame of Eq. 1.

    Args:
        theta, theta_dot, theta_ddot, torque: per joint, shape (..., n_legs, n_joints), in the
            model's convention (what the sensor path reports).
    """
    pitch = robot.sagittal
    q, qd, qdd, tau = (np.asarray(a, dtype=float)[..., pitch]
                       for a in (theta, theta_dot, theta_ddot, torque))
    out = np.empty(q.shape[:-1] + (2,))
    for kind, pos in robot.kind_groups():
        leg = kind.leg
        qk, qdk, qddk, tk = (a[..., pos, :] for a in (q, qd, qdd, tau))
        rhs = (kinematics.matvec(dynamics.inertia_matrix(leg, qk), qddk)
               + kinematics.matvec(dynamics.coriolis_matrix(leg, qk, qdk), qdk)
               + dynamics.gravity_vector(leg, qk, robot.gravity) - tk)
        jac = kinematics.jacobian(leg, qk[..., 0], qk[..., 1])
        # F = J^-T rhs, with the 2x2 inverse written out (kinematics.inverse_2x2)
        out[..., pos, :] = kinematics.matTvec(kinematics.inverse_2x2(jac), rhs)
    return out


def trunk_mass_from_load(robot: RobotParameters, mean_vertical_force) -> np.ndarray:
    """The trunk's mass that a mean total vertical foot force over whole cycles means, kg: the
    whole robot's less its legs (:attr:`RobotParameters.legs_mass`)."""
    return np.asarray(mean_vertical_force, dtype=float) / robot.gravity - robot.legs_mass
