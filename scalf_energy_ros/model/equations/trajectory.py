"""Trot foot trajectory (paper Eq. 38-41) in the hip frame {O_h}, with trot phasing.

Stance (0 <= t <= beta T, Eq. 39): x = S/2 (1 - 2t/(beta T)), z = -H0.
Swing (beta T < t < T, Eq. 40-41): x is the cubic of Eq. 41, z a raised cosine of height H.
Eq. 40 as printed divides by (1 - beta T); the correct period is (1 - beta) T (docs/errata.md).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..description.params import Gait


@dataclass(frozen=True)
class FootMotion:
    """Foot targets of one or many legs: arrays broadcast to a common shape (...,)."""

    x: np.ndarray        # m
    z: np.ndarray        # m
    x_dot: np.ndarray    # m/s
    z_dot: np.ndarray    # m/s
    x_ddot: np.ndarray   # m/s^2
    z_ddot: np.ndarray   # m/s^2
    stance: np.ndarray   # bool
    phase: np.ndarray    # cycle phase in [0, 1)

    @property
    def position(self) -> np.ndarray:
        """(x, z), shape (..., 2)."""
        return np.stack([self.x, self.z], axis=-1)

    @property
    def velocity(self) -> np.ndarray:
        """(x', z'), shape (..., 2)."""
        return np.stack([self.x_dot, self.z_dot], axis=-1)

    @property
    def acceleration(self) -> np.ndarray:
        """(x'', z''), shape (..., 2)."""
        return np.stack([self.x_ddot, self.z_ddot], axis=-1)


def body_velocity(gait: Gait) -> np.ndarray:
    """v_r = 2S/T (Eq. 38), m/s."""
    return np.asarray(gait.paper_velocity())


def swing_coefficients(duty_cycle, gait_cycle):
    """a0..a3 of Eq. 41 (in time t, s), for the swing phase beta T < t <= T."""
    beta = np.asarray(duty_cycle, dtype=float)
    period = np.asarray(gait_cycle, dtype=float)
    gamma = (beta - 1.0) ** 3
    a0 = (beta ** 3 - beta ** 2 - 3 * beta - 1) / gamma
    a1 = -2 * (beta ** 3 - 3 * beta ** 2 - 3 * beta - 1) / (gamma * beta * period)
    a2 = -6 * (beta + 1) / (gamma * beta * period ** 2)
    a3 = 4 / (gamma * beta * period ** 3)
    return a0, a1, a2, a3


def foot_motion(gait: Gait, phase) -> FootMotion:
    """Foot position, velocity, acceleration and phase flag at cycle phase(s) ``phase``.

    Args:
        gait: One gait or a broadcastable set of gaits.
        phase: Phase of the leg's own cycle (t/T), any real; taken modulo 1. Broadcasts
            against the gait's fields, so ``phase`` of shape (N,) with gait fields of shape
            (G, 1) gives (G, N).
    """
    s = np.asarray(gait.step_length, dtype=float)
    period = np.asarray(gait.gait_cycle, dtype=float)
    h = np.asarray(gait.step_height, dtype=float)
    h0 = np.asarray(gait.standing_height, dtype=float)
    beta = np.asarray(gait.duty_cycle, dtype=float)
    phase = np.mod(np.asarray(phase, dtype=float), 1.0)
    shape = np.broadcast_shapes(phase.shape, s.shape, period.shape, h.shape, h0.shape,
                                beta.shape)
    # Per-gait constants first (cheap, gait-shaped), per-sample work after.
    half_s = 0.5 * s
    v_stance = -s / (beta * period)                       # Eq. 39 slope
    a0, a1, a2, a3 = swing_coefficients(beta, period)     # Eq. 41
    c0, c1, c2, c3 = half_s * a0, half_s * a1, half_s * a2, half_s * a3
    omega = 2.0 * np.pi / ((1.0 - beta) * period)        # corrected Eq. 40
    shift = 2.0 * np.pi * beta / (1.0 - beta)
    half_h = 0.5 * h
    t = phase * period
    stance = np.broadcast_to(phase <= beta, shape)

    x_st = half_s + v_stance * t                          # Eq. 39
    x_sw = ((c3 * t + c2) * t + c1) * t + c0              # Eq. 40-41
    xd_sw = (3.0 * c3 * t + 2.0 * c2) * t + c1
    xdd_sw = 6.0 * c3 * t + 2.0 * c2
    angle = omega * t - shift
    cos_a, sin_a = np.cos(angle), np.sin(angle)
    z_sw = -h0 + half_h * (1.0 - cos_a)
    zd_sw = half_h * omega * sin_a
    zdd_sw = half_h * omega ** 2 * cos_a

    return FootMotion(
        x=np.where(stance, x_st, x_sw),
        z=np.where(stance, -h0, z_sw),
        x_dot=np.where(stance, v_stance, xd_sw),
        z_dot=np.where(stance, 0.0, zd_sw),
        x_ddot=np.where(stance, 0.0, xdd_sw),
        z_ddot=np.where(stance, 0.0, zdd_sw),
        stance=stance,
        phase=np.broadcast_to(phase, shape))


def leg_phases(phase_offsets, cycle_phase) -> np.ndarray:
    """Each leg's own phase for the robot's cycle phase: shape (..., n_legs), in [0, 1).

    The robot's cycle phase is the RF leg's (0 = RF touchdown). Trot (Fig. 7): RF and LH at
    offset 0, LF and RH half a cycle later.
    """
    return np.mod(np.asarray(cycle_phase, dtype=float)[..., None]
                  - np.asarray(phase_offsets, dtype=float), 1.0)
