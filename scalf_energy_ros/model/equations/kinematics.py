"""Planar leg kinematics of one leg (paper Eq. 1-4), in the hip frame {O_h}.

All functions broadcast over any leading shape (time samples, gaits, legs).
"""
from __future__ import annotations

import math
from typing import Tuple

import numpy as np

from ..errors import UnreachableError
from ..description.params import LegParameters


def forward_kinematics(leg: LegParameters, theta1, theta2) -> Tuple[np.ndarray, np.ndarray]:
    """Foot position (x, z) in {O_h} from the joint angles (Eq. 1), m.

    Args:
        leg: Leg lengths (l0, l1, l2).
        theta1: Hip pitch angle, rad.
        theta2: Knee pitch angle, rad.
    """
    theta12 = np.asarray(theta1) + theta2
    x = -leg.shank_length * np.sin(theta12) - leg.thigh_length * np.sin(theta1)
    z = -leg.shank_length * np.cos(theta12) - leg.thigh_length * np.cos(theta1) - leg.hip_length
    return x, z


def reachable(leg: LegParameters, x, z) -> np.ndarray:
    """Whether Eq. 2-3 have a real solution at (x, z): |l1 - l2| <= xi <= l1 + l2, below l0."""
    depth = -np.asarray(z, dtype=float) - leg.hip_length
    xi = np.hypot(depth, x)
    lo = abs(leg.thigh_length - leg.shank_length)
    hi = leg.thigh_length + leg.shank_length
    return np.isfinite(xi) & (xi >= lo) & (xi <= hi) & (depth > 0)


def inverse_kinematics(leg: LegParameters, x, z, *, check: bool = True, knee: float = 1.0
                       ) -> Tuple[np.ndarray, np.ndarray]:
    """Joint angles (theta1, theta2) for a foot position (Eq. 2-3), rad.

    The knee branch is data: ``knee`` +1 is Eq. 2's theta2 in [0, pi] (the knee points forward,
    SCalf's), -1 the mirror image theta2 in [-pi, 0] (the knee points backward), the same foot
    position reached with the thigh turned the other way about the hip-to-foot line. Points
    with -z - l0 <= 0 are outside the model's workspace (the arctan of Eq. 2 would switch
    branch).

    Raises:
        UnreachableError: if ``check`` and any point is outside the workspace.
    """
    x = np.asarray(x, dtype=float)
    depth = -np.asarray(z, dtype=float) - leg.hip_length
    if check:
        ok = reachable(leg, x, z)
        if not np.all(ok):
            i = np.flatnonzero(~np.broadcast_to(ok, np.broadcast_shapes(x.shape, depth.shape)))[0]
            xb = np.broadcast_to(x, ok.shape).ravel()[i]
            zb = np.broadcast_to(np.asarray(z, float), ok.shape).ravel()[i]
            reach = leg.thigh_length + leg.shank_length
            raise UnreachableError(
                f"foot position (x={xb:.4f} m, z={zb:.4f} m) is unreachable: the hip-to-foot "
                f"distance must lie in [{abs(leg.thigh_length - leg.shank_length):.3f}, "
                f"{reach:.3f}] m below the hip")
    xi = np.hypot(depth, x)
    l1, l2 = leg.thigh_length, leg.shank_length
    cos_phi = np.clip((l1 ** 2 + xi ** 2 - l2 ** 2) / (2 * l1 * xi), -1.0, 1.0)
    cos_knee = np.clip((l1 ** 2 + l2 ** 2 - xi ** 2) / (2 * l1 * l2), -1.0, 1.0)
    phi = np.arccos(cos_phi)
    theta1 = -knee * phi - np.arctan2(x, depth)  # arctan(x / (-z - l0)) with depth > 0
    theta2 = knee * (np.pi - np.arccos(cos_knee))
    return theta1, theta2


def forward_kinematics_float(leg: LegParameters, theta1: float, theta2: float
                             ) -> Tuple[float, float]:
    """:func:`forward_kinematics` (Eq. 1) of one leg in Python floats: for the twin's per-tick
    controllers, where numpy's call costs more than the arithmetic (tests hold the two equal)."""
    theta12 = theta1 + theta2
    x = -leg.shank_length * math.sin(theta12) - leg.thigh_length * math.sin(theta1)
    z = (-leg.shank_length * math.cos(theta12) - leg.thigh_length * math.cos(theta1)
         - leg.hip_length)
    return x, z


def inverse_kinematics_float(leg: LegParameters, x: float, z: float, knee: float = 1.0
                             ) -> Tuple[float, float]:
    """:func:`inverse_kinematics` (Eq. 2-3, ``check=False``) of one leg in Python floats, for
    the same controllers; a point at the hip's depth or above has no answer (NaN, NaN)."""
    depth = -z - leg.hip_length
    if not depth > 0.0:
        return math.nan, math.nan
    xi = math.hypot(depth, x)
    l1, l2 = leg.thigh_length, leg.shank_length
    cos_phi = min(1.0, max(-1.0, (l1 * l1 + xi * xi - l2 * l2) / (2 * l1 * xi)))
    cos_knee = min(1.0, max(-1.0, (l1 * l1 + l2 * l2 - xi * xi) / (2 * l1 * l2)))
    theta1 = -knee * math.acos(cos_phi) - math.atan2(x, depth)
    theta2 = knee * (math.pi - math.acos(cos_knee))
    return theta1, theta2


def jacobian(leg: LegParameters, theta1, theta2) -> np.ndarray:
    """Foot Jacobian d(x, z)/d(theta1, theta2) (Eq. 4), shape (..., 2, 2), m/rad."""
    theta1 = np.asarray(theta1, dtype=float)
    theta12 = theta1 + theta2
    l1, l2 = leg.thigh_length, leg.shank_length
    c1, s1, c12, s12 = np.cos(theta1), np.sin(theta1), np.cos(theta12), np.sin(theta12)
    jac = np.empty(theta12.shape + (2, 2))
    jac[..., 0, 0] = -l1 * c1 - l2 * c12
    jac[..., 0, 1] = -l2 * c12
    jac[..., 1, 0] = l1 * s1 + l2 * s12
    jac[..., 1, 1] = l2 * s12
    return jac


def jacobian_dot_qdot(leg: LegParameters, theta1, theta2, theta1_dot, theta2_dot
                      ) -> np.ndarray:
    """J_dot(theta, theta_dot) @ theta_dot, shape (..., 2), m/s^2 (time derivative of Eq. 4)."""
    theta12 = np.asarray(theta1, dtype=float) + theta2
    w12 = np.asarray(theta1_dot) + theta2_dot
    l1, l2 = leg.thigh_length, leg.shank_length
    ax = l1 * np.sin(theta1) * theta1_dot ** 2 + l2 * np.sin(theta12) * w12 ** 2
    az = l1 * np.cos(theta1) * theta1_dot ** 2 + l2 * np.cos(theta12) * w12 ** 2
    return np.stack(np.broadcast_arrays(ax, az), axis=-1)


def joint_motion(leg: LegParameters, position, velocity, acceleration, *, check: bool = True,
                 knee: float = 1.0):
    """Joint angles, rates and accelerations for a foot motion (Eq. 2-4 and their derivatives).

    Args:
        position, velocity, acceleration: Foot (x, z) and its derivatives, shape (..., 2).

    Returns:
        ``(theta, theta_dot, theta_ddot, J)`` with shapes (..., 2), (..., 2), (..., 2),
        (..., 2, 2).
    """
    theta, theta_dot, jac, inv = joint_rates(leg, position, velocity, check=check, knee=knee)
    bias = jacobian_dot_qdot(leg, theta[..., 0], theta[..., 1], theta_dot[..., 0],
                             theta_dot[..., 1])
    theta_ddot = matvec(inv, np.asarray(acceleration, dtype=float) - bias)
    return theta, theta_dot, theta_ddot, jac


def joint_rates(leg: LegParameters, position, velocity, *, check: bool = True,
                knee: float = 1.0):
    """Joint angles and rates for a foot position and velocity (Eq. 2-4), without the
    accelerations :func:`joint_motion` adds (the limits of :mod:`.limits` need none).

    Returns:
        ``(theta, theta_dot, J, J^-1)`` with shapes (..., 2), (..., 2), (..., 2, 2), (..., 2, 2).
    """
    position = np.asarray(position, dtype=float)
    theta1, theta2 = inverse_kinematics(leg, position[..., 0], position[..., 1], check=check,
                                        knee=knee)
    jac = jacobian(leg, theta1, theta2)
    inv = inverse_2x2(jac)
    theta_dot = matvec(inv, np.asarray(velocity, dtype=float))
    return np.stack([theta1, theta2], axis=-1), theta_dot, jac, inv


def matvec(m: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Stacked 2x2 matrix times stacked 2-vector, (..., 2, 2) @ (..., 2) -> (..., 2), written
    out (about twice as fast as ``einsum`` on the model's many small matrices)."""
    out = np.empty(np.broadcast_shapes(m.shape[:-1], v.shape))
    v0, v1 = v[..., 0], v[..., 1]
    np.multiply(m[..., 0, 0], v0, out=out[..., 0])
    out[..., 0] += m[..., 0, 1] * v1
    np.multiply(m[..., 1, 0], v0, out=out[..., 1])
    out[..., 1] += m[..., 1, 1] * v1
    return out


def matTvec(m: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Stacked transposed 2x2 matrix times 2-vector, (..., 2, 2)^T @ (..., 2) -> (..., 2)."""
    return matvec(np.swapaxes(m, -1, -2), v)


def inverse_2x2(m: np.ndarray) -> np.ndarray:
    """Closed-form inverse of stacked 2x2 matrices (NaN where singular: a straight knee)."""
    det = m[..., 0, 0] * m[..., 1, 1] - m[..., 0, 1] * m[..., 1, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        inv_det = np.where(det != 0.0, 1.0 / det, np.nan)
    out = np.empty_like(m)
    out[..., 0, 0] = m[..., 1, 1] * inv_det
    out[..., 0, 1] = -m[..., 0, 1] * inv_det
    out[..., 1, 0] = -m[..., 1, 0] * inv_det
    out[..., 1, 1] = m[..., 0, 0] * inv_det
    return out
