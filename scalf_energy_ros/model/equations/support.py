"""Support models: which feet carry the body and with what load (Sec. 2.3, errata).

``paper``: every diagonal pair in stance carries the whole body wrench V by the two-leg
minimum-norm solution (Eq. 22-32), for every duty cycle; the distance per cycle is 2S (Eq. 38).
That is how the paper's tables were computed.

``physical``: at each instant all stance feet share V by the minimum-norm solution (four feet
in the overlaps when beta > 0.5); when beta < 0.5 the trot has flight phases, so the stance
pairs carry M g / (2 beta) on average (vertical impulse over a cycle = M g T); the body moves
S / beta per cycle, the stance speed of Eq. 39 times T.

``trunk``: the ground carries the whole robot through the trunk's motion: below beta = 0.5 the
trunk bounces (:mod:`.trunk`: flight, then the stance force), and the feet in the body frame
follow the bounce, so the legs shorten in stance as the trunk dips; the wrench is the whole
robot's Newton-Euler (:mod:`.whole_body`: the trunk's weight and bounce, every link's weight
and acceleration, their moment), shared among the stance feet by the minimum-norm solution.
Distance and velocity as ``physical``.
"""
from __future__ import annotations

import numpy as np

from .forces import body_wrench, minimum_norm_forces, two_leg_forces
from .trajectory import FootMotion, foot_motion
from .trunk import vertical_motion
from ..description.params import Gait, RobotParameters, trot_pairs, validate_support_model


def load_factor(support_model: str, duty_cycle) -> np.ndarray:
    """Multiplier of M g the stance feet carry on average: 1/(2 beta) in flight trots (physical)."""
    beta = np.asarray(duty_cycle, dtype=float)
    if support_model == "paper":
        return np.ones_like(beta)
    return 1.0 / np.minimum(1.0, 2.0 * beta)


def distance_per_cycle(support_model: str, gait: Gait) -> np.ndarray:
    """Body travel over one gait cycle, m: 2S (paper, Eq. 38) or S/beta (physical, Eq. 39)."""
    validate_support_model(support_model)
    s = np.asarray(gait.step_length, dtype=float)
    if support_model == "paper":
        return 2.0 * s
    return s / np.asarray(gait.duty_cycle, dtype=float)


def step_length_for(support_model: str, velocity, gait_cycle, duty_cycle) -> np.ndarray:
    """S that gives ``velocity``: the inverse of :func:`distance_per_cycle` / T (Eq. 38 for
    paper, v = 2S/T; Eq. 39 for physical, v = S/(beta T))."""
    validate_support_model(support_model)
    if support_model == "paper":
        return 0.5 * np.asarray(velocity, dtype=float) * np.asarray(gait_cycle, dtype=float)
    return (np.asarray(velocity, dtype=float) * np.asarray(duty_cycle, dtype=float)
            * np.asarray(gait_cycle, dtype=float))


def body_foot_motion(support_model: str, gait: Gait, phase, gravity: float):
    """Foot targets in the hip frame as the support model's trunk moves, and the trunk's
    vertical acceleration at those instants, m/s^2.

    ``paper`` and ``physical`` hold the trunk level: the feet follow Eq. 38-41 and the
    acceleration is None. ``trunk`` subtracts the trunk's bounce
    (:func:`.trunk.vertical_motion`) from every foot.

    Args:
        phase: Each leg's own phase, broadcast against the gait's fields.
    """
    motion = foot_motion(gait, phase)
    if support_model != "trunk":
        return motion, None
    bounce = vertical_motion(gait.duty_cycle, gait.gait_cycle, phase, gravity)
    return FootMotion(x=motion.x, z=motion.z - bounce.dz, x_dot=motion.x_dot,
                      z_dot=motion.z_dot - bounce.dz_dot, x_ddot=motion.x_ddot,
                      z_ddot=motion.z_ddot - bounce.dz_ddot, stance=motion.stance,
                      phase=motion.phase), bounce.dz_ddot


def foot_forces(robot: RobotParameters, support_model: str, foot_x, foot_z, stance,
                duty_cycle, wrench=None) -> np.ndarray:
    """Ground forces on every foot, shape (..., n_legs, 2) [f_x, f_z], N.

    Args:
        foot_x, foot_z: Foot positions in the body frame {O_b}, shape (..., n_legs), m.
        stance: Boolean (..., n_legs).
        duty_cycle: beta, broadcastable to the leading shape (...,).
        wrench: ``trunk`` only: the wrench of each instant (..., 3),
            :func:`.whole_body.ground_wrench`.
    """
    validate_support_model(support_model)
    foot_x, foot_z, stance = np.broadcast_arrays(np.asarray(foot_x, float),
                                                 np.asarray(foot_z, float), stance)
    if support_model == "trunk":
        return minimum_norm_forces(foot_x, foot_z, wrench, stance)
    wrench = body_wrench(robot.body_mass, robot.gravity, robot.body_acceleration)
    forces = np.zeros(foot_x.shape + (2,))
    if support_model == "paper":
        for i, j in trot_pairs(robot):
            pair = two_leg_forces(foot_x[..., i], foot_z[..., i], foot_x[..., j],
                                  foot_z[..., j], wrench)
            on = stance[..., i, None]  # the pair moves together
            forces[..., i, :] = np.where(on, pair[..., 0, :], 0.0)
            forces[..., j, :] = np.where(on, pair[..., 1, :], 0.0)
        return forces
    scale = load_factor(support_model, duty_cycle)
    scaled = np.asarray(scale)[..., None] * wrench
    scaled = np.broadcast_to(scaled, foot_x.shape[:-1] + (3,))
    return minimum_norm_forces(foot_x, foot_z, scaled, stance)


def equivalent_legs(robot: RobotParameters):
    """Map each leg to a representative leg with the same energy per cycle.

    In a trot, LF repeats RF half a cycle later and RH repeats LH: their hips have the same
    x, their phase offsets differ by half a cycle, they are legs of one kind (links, mounts,
    knee), and their diagonal partners do the same. The
    support forces are symmetric under that exchange for both support models, so the energy per
    cycle is equal. Returns ``(representatives, mapping)``: leg indices to evaluate and, for
    every leg, the index into ``representatives`` whose energy it shares.
    """
    hip_x = robot.hip_x
    kinds = robot.leg_kinds
    offsets = np.mod(np.asarray(robot.phase_offsets, dtype=float), 1.0)
    partner = {}
    for i, j in trot_pairs(robot):
        partner[i], partner[j] = j, i
    reps, mapping = [], []
    for i in range(len(robot.leg_names)):
        for k, r in enumerate(reps):
            half = np.isclose(np.mod(offsets[i] - offsets[r], 1.0), 0.5)
            if (half and np.isclose(hip_x[i], hip_x[r])
                    and np.isclose(hip_x[partner[i]], hip_x[partner[r]])
                    and kinds[i] is kinds[r] and kinds[partner[i]] is kinds[partner[r]]):
                mapping.append(k)
                break
        else:
            mapping.append(len(reps))
            reps.append(i)
    return reps, mapping
