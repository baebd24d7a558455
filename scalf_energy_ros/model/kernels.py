"""Element-wise formulas of the sensor path.

Each ``*_of`` factory binds one joint's constants (plain floats) and the math functions of
``xp`` (:data:`NUMPY`) into a function of one argument. The sensor path (the live monitor's
blocks and the bag analyser's alike) evaluates them on a block of samples, one joint column at
a time: a scalar constant broadcasts over a long inner loop, where a per-joint array of two
would make numpy's inner loop two elements long.

The constants are rearranged once from the paper's geometry (:class:`JointConstants`,
:class:`FrictionConstants`); :mod:`.hydraulics` keeps the equations in the paper's form and the
tests check these against them.
"""
from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

NUMPY = SimpleNamespace(acos=np.arccos, sqrt=np.sqrt, exp=np.exp, sign=np.sign)


@dataclass(frozen=True)
class JointConstants:
    """One joint's cylinder geometry rearranged for Eq. 42 and the corrected Eq. 44.

    theta = base - acos(p - q c^2), with p = (a^2 + b^2) / 2ab, q = 1 / 2ab and base the
    triangle's angle offset (Eq. 42); the moment arm a sin(psi) with
    cos psi = (a^2 + c^2 - b^2) / 2ac = r / c + s c, r = (a^2 - b^2) / 2a, s = 1 / 2a (Eq. 44).
    """

    angle_p: float
    angle_q: float
    angle_base: float
    arm_a: float
    arm_r: float
    arm_s: float

    @classmethod
    def of(cls, a: float, b: float, base: float) -> "JointConstants":
        """From the mounts a, b (m) and base = alpha_base - offset (rad)."""
        a, b = float(a), float(b)
        return cls(angle_p=(a * a + b * b) / (2 * a * b), angle_q=1.0 / (2 * a * b),
                   angle_base=float(base), arm_a=a, arm_r=(a * a - b * b) / (2 * a),
                   arm_s=1.0 / (2 * a))


def joint_angle_of(k: JointConstants, xp=NUMPY):
    """The function c -> theta_i of Eq. 42 for one joint, rad (c inside the geometric range).

    Constants and math functions are bound once: the live monitor calls it per float, the
    analyser once per column of a block.
    """
    base, p, q, acos = k.angle_base, k.angle_p, k.angle_q, xp.acos

    def theta(c):
        return base - acos(p - q * (c * c))
    return theta


def moment_arm_of(k: JointConstants, xp=NUMPY):
    """The function c -> a_i sin(psi_i), the moment arm of the cylinder force (corrected
    Eq. 44), m, for one joint."""
    a, r, s, sqrt = k.arm_a, k.arm_r, k.arm_s, xp.sqrt

    def arm(c):
        cos_psi = r / c + s * c
        return a * sqrt(1.0 - cos_psi * cos_psi)
    return arm


@dataclass(frozen=True)
class FrictionConstants:
    """Eq. 35's two branches as mean +- half difference, selected by sign(x_p').

    For s = sign(v): B_s = viscous + s viscous_diff, and the same for the Coulomb and static
    forces and for -1/Cs (``decay``). At s = 0 the power is 0 whatever the constants.
    """

    viscous: float
    viscous_diff: float
    coulomb: float
    coulomb_diff: float
    static: float
    static_diff: float
    decay: float
    decay_diff: float

    @classmethod
    def of(cls, f) -> "FrictionConstants":
        """From :class:`params.FrictionParameters`."""
        def split(plus, minus):
            return 0.5 * (plus + minus), 0.5 * (plus - minus)
        v, vd = split(f.viscous_extend, f.viscous_retract)
        c, cd = split(f.coulomb_extend, f.coulomb_retract)
        s, sd = split(f.static_extend, f.static_retract)
        d, dd = split(-1.0 / f.stribeck_velocity_extend, -1.0 / f.stribeck_velocity_retract)
        return cls(v, vd, c, cd, s, sd, d, dd)


def friction_force_of(k: FrictionConstants, xp=NUMPY):
    """The function x_p' -> f_f(x_p') of Eq. 35, N: the one statement of the friction law.

    Extension (x_p' > 0): B+ v + Fc0+ + Fs0+ e^(-v/Cs+); retraction (x_p' < 0):
    B- v - (Fc0- + Fs0- e^(v/Cs-)). Both are B_s v + s (Fc_s + Fs_s e^(-|v|/Cs_s)) for
    s = sign(v), which gives f_f(0) = 0 (errata) without a branch.
    """
    vb, vd, cb, cd = k.viscous, k.viscous_diff, k.coulomb, k.coulomb_diff
    sb, sd, db, dd = k.static, k.static_diff, k.decay, k.decay_diff
    sign, exp = xp.sign, xp.exp

    def force(v):
        s = sign(v)
        return (v * (vb + s * vd)
                + s * ((cb + s * cd) + (sb + s * sd) * exp(abs(v) * (db + s * dd))))
    return force


def friction_power_of(k: FrictionConstants, xp=NUMPY):
    """The function x_p' -> f_f(x_p') x_p' of Eq. 34, W: :func:`friction_force_of` times the
    velocity, never negative (s v = |v|)."""
    force = friction_force_of(k, xp)

    def power(v):
        return force(v) * v
    return power

