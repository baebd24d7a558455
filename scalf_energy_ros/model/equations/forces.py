"""Foot-force distribution by the minimum-norm solution (paper Eq. 17-33).

The balance B F_G = V (Eq. 17-21) for the stance feet, solved as F_G = B^T (B B^T)^-1 V
(Eq. 22). F_G are the ground forces *on* the feet: sum of f_z = +M g when a = 0.
"""
from __future__ import annotations

import numpy as np


def body_wrench(mass: float, gravity: float, acceleration: float = 0.0) -> np.ndarray:
    """V = [F_x, F_z, T_y] = [M a, M g, 0] that the stance feet must supply (Sec. 2.3, 4)."""
    return np.array([mass * acceleration, mass * gravity, 0.0])


def balance_matrix(foot_x, foot_z, stance=None) -> np.ndarray:
    """B of Eq. 21 for n feet, shape (..., 3, 2n); a swing foot's columns are zero.

    Args:
        foot_x, foot_z: Foot positions in the body frame {O_b}, shape (..., n), m.
        stance: Boolean (..., n); None means all feet are in stance.
    """
    foot_x = np.asarray(foot_x, dtype=float)
    foot_z = np.asarray(foot_z, dtype=float)
    shape = np.broadcast_shapes(foot_x.shape, foot_z.shape)
    on = np.ones(shape) if stance is None else np.broadcast_to(stance, shape).astype(float)
    n = shape[-1]
    b = np.zeros(shape[:-1] + (3, 2 * n))
    b[..., 0, 0::2] = on
    b[..., 1, 1::2] = on
    b[..., 2, 0::2] = foot_z * on
    b[..., 2, 1::2] = -foot_x * on
    return b


def minimum_norm_forces(foot_x, foot_z, wrench, stance=None) -> np.ndarray:
    """Minimum-norm foot forces for any set of stance feet (Eq. 22), shape (..., n, 2), N.

    Where fewer than two feet stand (a flight phase, or one foot) the balance has no solution
    with zero moment in general; the pseudo-inverse is used there (zero force when no foot
    stands), which is what Eq. 22 tends to.
    """
    b = balance_matrix(foot_x, foot_z, stance)
    wrench = np.asarray(wrench, dtype=float)
    n_stance = (np.ones(b.shape[:-2] + (b.shape[-1] // 2,)) if stance is None
                else np.broadcast_to(stance, b.shape[:-2] + (b.shape[-1] // 2,))).sum(-1)
    regular = n_stance >= 2
    forces = np.zeros(b.shape[:-2] + (b.shape[-1],))
    if np.any(regular):
        br = b[regular]
        bbt = br @ np.swapaxes(br, -1, -2)
        w = np.broadcast_to(wrench, b.shape[:-2] + (3,))[regular]
        forces[regular] = np.einsum("...ji,...j->...i", br, np.linalg.solve(bbt, w[..., None])[..., 0])
    single = n_stance == 1             # no foot down: no force (the pseudo-inverse of 0 is 0)
    if np.any(single):
        bs = b[single]
        w = np.broadcast_to(wrench, b.shape[:-2] + (3,))[single]
        forces[single] = np.einsum("...ij,...j->...i", np.linalg.pinv(bs), w)
    return forces.reshape(forces.shape[:-1] + (-1, 2))


def two_leg_forces(x_rf, z_rf, x_lh, z_lh, wrench) -> np.ndarray:
    """Closed form of Eq. 23-32 for a diagonal pair: forces on [RF, LH], shape (..., 2, 2), N.

    Only the first two columns of B^+ matter because T_y = 0 (Sec. 2.3); the moment column is
    still included here so that a non-zero T_y is handled too (it is then the pseudo-inverse).
    """
    x_rf, z_rf, x_lh, z_lh = (np.asarray(v, dtype=float) for v in (x_rf, z_rf, x_lh, z_lh))
    fx, fz, ty = (np.asarray(wrench, dtype=float)[..., k] for k in range(3))
    lam = (x_rf - x_lh) ** 2 + (z_rf - z_lh) ** 2                             # Eq. 32
    b11 = (x_rf - x_lh) ** 2 + 2 * z_lh ** 2 - 2 * z_lh * z_rf                # Eq. 24
    b12 = (x_rf + x_lh) * (z_rf - z_lh)                                       # Eq. 25
    b21 = (x_rf - x_lh) * (z_rf + z_lh)                                       # Eq. 26
    b22 = (z_rf - z_lh) ** 2 + 2 * x_lh ** 2 - 2 * x_lh * x_rf                # Eq. 27
    b31 = (x_rf - x_lh) ** 2 + 2 * z_rf ** 2 - 2 * z_lh * z_rf                # Eq. 28
    b32 = (x_rf + x_lh) * (z_lh - z_rf)                                       # Eq. 29
    b41 = (x_lh - x_rf) * (z_rf + z_lh)                                       # Eq. 30
    b42 = (z_rf - z_lh) ** 2 + 2 * x_rf ** 2 - 2 * x_lh * x_rf                # Eq. 31
    # third column of B^+ (not printed in the paper, "x" in Eq. 23): from B^T (B B^T)^-1
    c1 = 2 * (z_rf - z_lh)
    c2 = -2 * (x_rf - x_lh)
    out = np.stack([
        np.stack([(b11 * fx + b12 * fz + c1 * ty) / (2 * lam),
                  (b21 * fx + b22 * fz + c2 * ty) / (2 * lam)], -1),
        np.stack([(b31 * fx + b32 * fz - c1 * ty) / (2 * lam),
                  (b41 * fx + b42 * fz - c2 * ty) / (2 * lam)], -1)], -2)
    return out
