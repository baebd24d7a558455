"""The leg-axis forms of the per-leg formulas: each leg with its own kind (links, cylinder
mounts, knee direction, :class:`.params.LegKind`).

Arrays carry the leg axis second to last: (..., n_legs, n_joints). Every function evaluates each kind
of leg once on its slice of the leg axis (a loop over kinds, at most one per leg, never over
samples); a robot whose legs are all of one kind (SCalf) takes one call, the numbers of the
one-kind formulas exactly.
"""
from __future__ import annotations

from typing import Callable, Optional, Sequence

import numpy as np

from . import hydraulics
from ..description.params import LegKind, RobotParameters


def by_kind(robot: RobotParameters, fn: Callable[..., np.ndarray], arrays: Sequence,
            legs: Optional[Sequence[int]] = None, dtype=float) -> np.ndarray:
    """``fn(kind, *slices)`` on each kind's slice of the leg axis of ``arrays`` (each shaped
    (..., n, n_joints) for the legs ``legs``, default all), assembled in leg order."""
    groups = robot.kind_groups(legs)
    if len(groups) == 1:
        return fn(groups[0][0], *arrays)
    arrays = [np.asarray(a, dtype=float) for a in arrays]
    shape = np.broadcast_shapes(*(a.shape for a in arrays))
    out = np.empty(shape, dtype=dtype)
    for kind, pos in groups:
        out[..., pos, :] = fn(kind, *(a[..., pos, :] for a in arrays))
    return out


def mirrored(kind: LegKind, values):
    """``values`` (..., n_joints) in the convention of Eq. 36/42 for legs of ``kind`` (each
    joint's sign, :attr:`.LegKind.mirror`)."""
    return values * kind.mirror if kind.mirrored else values


def cylinder_lengths(robot: RobotParameters, theta, legs=None) -> np.ndarray:
    """Eq. 36 for every leg: lengths (..., n, n_joints) from joint angles, m."""
    return by_kind(robot, lambda k, th: hydraulics.cylinder_lengths(k.actuator, mirrored(k, th)),
                   [theta], legs)


def signed_moment_arm(robot: RobotParameters, length, legs=None) -> np.ndarray:
    """The moment arm with the sign of the knee's mirror (corrected Eq. 44): tau = f arm and
    x_p' = -arm theta_dot for every leg, m."""
    return by_kind(robot, lambda k, c: mirrored(k, hydraulics.moment_arm(k.actuator, c)),
                   [length], legs)


def joint_angles(robot: RobotParameters, length, legs=None, *, in_range: bool = False
                 ) -> np.ndarray:
    """Eq. 42 for every leg: joint angles from cylinder lengths, rad (``in_range``: the
    lengths are already checked to lie in the geometric range)."""
    angles = hydraulics.joint_angles_in_range if in_range else hydraulics.joint_angles
    return by_kind(robot, lambda k, c: mirrored(k, angles(k.actuator, c)), [length], legs)


def largest_moment_arm(robot: RobotParameters) -> np.ndarray:
    """(n_legs, n_joints): each cylinder's largest moment arm over its stroke (Eq. 44), m; times a
    force limit, the largest torque it can stand for at its joint."""
    return np.stack([hydraulics.moment_arm(k.actuator, np.linspace(k.actuator.stroke_min,
                                                                   k.actuator.stroke_max,
                                                                   257)).max(0)
                     for k in robot.leg_kinds])


def stroke_bounds(robot: RobotParameters, stroke: bool = True):
    """(lo, hi), each (n_legs, n_joints): the stroke (or only the geometric range) of every cylinder."""
    def pick(kind: LegKind):
        act = kind.actuator
        return (np.asarray(act.stroke_min if stroke else act.geometric_min, dtype=float),
                np.asarray(act.stroke_max if stroke else act.geometric_max, dtype=float))
    pairs = [pick(k) for k in robot.leg_kinds]
    return np.stack([p[0] for p in pairs]), np.stack([p[1] for p in pairs])


def length_in_range(robot: RobotParameters, length, legs=None, *, stroke: bool = True
                    ) -> np.ndarray:
    """Whether each length of (..., n, n_joints) is finite and inside its cylinder's stroke."""
    return by_kind(robot, lambda k, c: hydraulics.length_in_range(k.actuator, c, stroke=stroke),
                   [length], legs, dtype=bool)
