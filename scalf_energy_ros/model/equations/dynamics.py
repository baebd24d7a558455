"""Planar two-link leg dynamics (paper Eq. 5-16), with the errata's corrections.

Corrections (docs/errata.md): H is [[H11, H12], [H21, H22]] (Eq. 10 prints it transposed);
the knee gravity term uses sin (Eq. 15 prints cos); tau = D q'' + H q' + G - J^T F_G with F_G the
ground force on the foot (Eq. 16 prints the sign of the contact term the other way round).
I1, I2 are about each link's centre of mass (Table 1's caption says "about the joint shafts").
"""
from __future__ import annotations

import numpy as np

from .kinematics import matTvec, matvec
from ..description.params import LegParameters


def inertia_matrix(leg: LegParameters, theta) -> np.ndarray:
    """D(theta) of Eq. 6-9, shape (..., 2, 2), kg m^2."""
    theta = np.asarray(theta, dtype=float)
    m2, l1, lm1, lm2 = leg.shank_mass, leg.thigh_length, leg.thigh_com_distance, leg.shank_com_distance
    cos_e2 = np.cos(theta[..., 1] + leg.shank_com_angle)
    d11 = (leg.thigh_inertia + leg.shank_inertia + leg.thigh_mass * lm1 ** 2
           + m2 * (l1 ** 2 + lm2 ** 2 + 2 * l1 * lm2 * cos_e2))            # Eq. 7
    d12 = m2 * lm2 ** 2 + m2 * l1 * lm2 * cos_e2 + leg.shank_inertia       # Eq. 8
    d22 = np.full_like(d11, m2 * lm2 ** 2 + leg.shank_inertia)             # Eq. 9
    return np.stack([np.stack([d11, d12], -1), np.stack([d12, d22], -1)], -2)


def coriolis_matrix(leg: LegParameters, theta, theta_dot) -> np.ndarray:
    """H(theta, theta_dot) of Eq. 10-14 in its corrected layout [[H11, H12], [H21, H22]]."""
    theta = np.asarray(theta, dtype=float)
    theta_dot = np.asarray(theta_dot, dtype=float)
    h = leg.shank_mass * leg.thigh_length * leg.shank_com_distance * np.sin(
        theta[..., 1] + leg.shank_com_angle)
    w1, w2 = theta_dot[..., 0], theta_dot[..., 1]
    h11 = -w2 * h                 # Eq. 11
    h12 = -(w1 + w2) * h          # Eq. 12
    h21 = w1 * h                  # Eq. 13
    h22 = np.zeros_like(h11)      # Eq. 14
    return np.stack([np.stack([h11, h12], -1), np.stack([h21, h22], -1)], -2)


def gravity_vector(leg: LegParameters, theta, gravity: float) -> np.ndarray:
    """G(theta) of Eq. 15 (row 2 with sin, the errata's correction), shape (..., 2), N m."""
    theta = np.asarray(theta, dtype=float)
    t1 = theta[..., 0]
    t12e = t1 + theta[..., 1] + leg.shank_com_angle
    g1 = (leg.thigh_mass * gravity * leg.thigh_com_distance * np.sin(t1 + leg.thigh_com_angle)
          + leg.shank_mass * gravity * (leg.thigh_length * np.sin(t1)
                                        + leg.shank_com_distance * np.sin(t12e)))
    g2 = leg.shank_mass * gravity * leg.shank_com_distance * np.sin(t12e)
    return np.stack([g1, g2], axis=-1)


def joint_torques(leg: LegParameters, theta, theta_dot, theta_ddot, gravity: float,
                  jac=None, foot_force=None) -> np.ndarray:
    """Joint torques tau = D q'' + H q' + G - J^T F_G (Eq. 5 and corrected Eq. 16), N m.

    Args:
        theta, theta_dot, theta_ddot: shape (..., 2).
        gravity: g, m/s^2.
        jac: Foot Jacobian J (Eq. 4), shape (..., 2, 2); needed with ``foot_force``.
        foot_force: Ground reaction force on the foot [f_x, f_z], shape (..., 2), N; None in swing.
    """
    theta_dot = np.asarray(theta_dot, dtype=float)
    d = inertia_matrix(leg, theta)
    h = coriolis_matrix(leg, theta, theta_dot)
    tau = (matvec(d, np.asarray(theta_ddot, dtype=float)) + matvec(h, theta_dot)
           + gravity_vector(leg, theta, gravity))
    if foot_force is not None:
        tau = tau - matTvec(jac, np.asarray(foot_force, dtype=float))
    return tau
