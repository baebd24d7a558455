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
Its feet are round (``robot.foot_radius``): a foot's contact rolls forward as its shank turns
through the stance, so the body moves (S + r dphi) / beta per cycle (:func:`stance_roll`),
where the level models' point feet give S / beta.
"""
from __future__ import annotations

import numpy as np

from .forces import body_wrench, minimum_norm_forces, two_leg_forces
from .kinematics import inverse_kinematics
from .trajectory import FootMotion, foot_motion
from .trunk import vertical_motion
from ..description.params import Gait, RobotParameters, trot_pairs, validate_support_model


def load_factor(support_model: str, duty_cycle) -> np.ndarray:
    """Multiplier of M g the stance feet carry on average: 1/(2 beta) in flight trots (physical)."""
    beta = np.asarray(duty_cycle, dtype=float)
    if support_model == "paper":
        return np.ones_like(beta)
    return 1.0 / np.minimum(1.0, 2.0 * beta)


def stance_roll(robot: RobotParameters, gait: Gait) -> np.ndarray:
    """How far a round foot's contact rolls forward over one stance, r dphi, m.

    Over the stance (Eq. 39) the foot goes from x = S/2 to -S/2 at z = -H0 in the hip frame
    (the ``trunk`` model's bounce is zero at touchdown and lift-off), and its shank's pitch
    phi = theta1 + theta2 (Eq. 1) turns by dphi = phi(-S/2) - phi(S/2) (Eq. 2-3). A sphere of
    radius r that rolls without slipping moves its centre r dphi along the ground, so the hip
    travels S + r dphi a stance, not S. Legs of different kinds turn differently; the trunk
    takes the mean over the four legs. Broadcasts over the gait's fields.
    """
    s = np.asarray(gait.step_length, dtype=float)
    z = -np.asarray(gait.standing_height, dtype=float)
    ends = np.stack(np.broadcast_arrays(0.5 * s, -0.5 * s))          # touchdown, lift-off
    turn = 0.0
    for kind, legs in robot.kind_groups():
        theta1, theta2 = inverse_kinematics(kind.leg, ends, z, check=False, knee=kind.knee)
        phi = theta1 + theta2
        turn = turn + len(legs) / len(robot.leg_names) * (phi[1] - phi[0])
    return robot.foot_radius * turn


def distance_per_cycle(robot: RobotParameters, support_model: str, gait: Gait) -> np.ndarray:
    """Body travel over one gait cycle, m: 2S (paper, Eq. 38), S/beta (physical, Eq. 39) or
    (S + r dphi)/beta (trunk: its round feet roll, :func:`stance_roll`)."""
    validate_support_model(support_model)
    s = np.asarray(gait.step_length, dtype=float)
    if support_model == "paper":
        return 2.0 * s
    if support_model == "trunk":
        s = s + stance_roll(robot, gait)
    return s / np.asarray(gait.duty_cycle, dtype=float)


def law_velocity(robot: RobotParameters, support_model: str, gait: Gait) -> np.ndarray:
    """The body speed the support model's law gives for ``gait``: distance per cycle / T, m/s."""
    return distance_per_cycle(robot, support_model, gait) / np.asarray(gait.gait_cycle, float)


ROLL_ITERATIONS = 30    # the fixed point of step_length_for contracts by r dphi'(S), ~0.04


def step_length_for(robot: RobotParameters, support_model: str, velocity, gait_cycle,
                    duty_cycle, standing_height) -> np.ndarray:
    """S that gives ``velocity``: the inverse of :func:`distance_per_cycle` / T (Eq. 38 for
    paper, v = 2S/T; Eq. 39 for physical, v = S/(beta T); trunk, v = (S + r dphi(S))/(beta T),
    solved by its fixed point S = v beta T - r dphi(S), which contracts by about 0.04 a step).
    Broadcasts over its arguments."""
    validate_support_model(support_model)
    if support_model == "paper":
        return 0.5 * np.asarray(velocity, dtype=float) * np.asarray(gait_cycle, dtype=float)
    travel = (np.asarray(velocity, dtype=float) * np.asarray(duty_cycle, dtype=float)
              * np.asarray(gait_cycle, dtype=float))
    if support_model != "trunk" or robot.foot_radius == 0.0:
        return travel
    h0 = np.asarray(standing_height, dtype=float)
    s = travel
    for _ in range(ROLL_ITERATIONS):
        gait = Gait(s, 1.0, 0.0, h0, 0.5)      # only S and H0 enter the roll
        nxt = travel - stance_roll(robot, gait)
        if np.all(np.abs(nxt - s) <= 1e-12 * np.maximum(1.0, np.abs(travel))):
            return nxt
        s = nxt
    return s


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
