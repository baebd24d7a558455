"""Is a gait feasible for the robot? Reachability (Eq. 2-3) and cylinder stroke (Eq. 36).

Vectorised over gait sets (:func:`feasibility`) for sweeps and optimisation, and a checking
form (:func:`check_feasible`) that raises with a message naming the parameter and its limit.
"""
from __future__ import annotations

import numpy as np

from . import hydraulics, kinematics
from .errors import StrokeLimitError, UnreachableError
from .params import Gait, RobotParameters, validate_gait
from .trajectory import foot_motion

FEASIBILITY_SAMPLES = 400
OK = ""
UNREACHABLE = "unreachable"
STROKE = "cylinder stroke"


CHUNK_GAITS = 64  # gaits checked at once: small arrays stay in cache and in reused memory


def feasibility(robot: RobotParameters, gait: Gait, samples: int = FEASIBILITY_SAMPLES):
    """Feasibility of every gait of a set.

    The trajectory of one leg over a cycle is checked (all legs follow the same trajectory in
    their own hip frames): ``samples`` phases plus mid-stance, lift-off and mid-swing.

    Returns:
        ``(ok, reason)``: bool array of shape ``gait.shape`` and an object array of "" /
        "unreachable" / "cylinder stroke".
    """
    g = gait.arrays()
    flat = [np.ravel(v) for v in g.as_dict().values()]
    n = flat[0].size
    ok = np.empty(n, dtype=bool)
    reason = np.empty(n, dtype=object)
    for i in range(0, n, CHUNK_GAITS):
        chunk = Gait(*(v[i:i + CHUNK_GAITS] for v in flat))
        ok[i:i + CHUNK_GAITS], reason[i:i + CHUNK_GAITS] = _feasibility(robot, chunk, samples)
    return ok.reshape(g.shape), reason.reshape(g.shape)


def _feasibility(robot: RobotParameters, g: Gait, samples: int):
    beta = np.asarray(g.duty_cycle)[..., None]
    phase = np.concatenate([np.broadcast_to(np.linspace(0.0, 1.0, samples, endpoint=False),
                                            beta.shape[:-1] + (samples,)),
                            0.5 * beta, beta, 0.5 * (1.0 + beta)], axis=-1)
    expanded = Gait(*(np.asarray(v)[..., None] for v in g.as_dict().values()))
    motion = foot_motion(expanded, phase)
    reach = kinematics.reachable(robot.leg, motion.x, motion.z).all(-1)
    theta1, theta2 = kinematics.inverse_kinematics(robot.leg, motion.x, motion.z, check=False)
    length = hydraulics.cylinder_lengths(robot.actuator, np.stack([theta1, theta2], -1))
    stroke = hydraulics.length_in_range(robot.actuator, length).all(-1).all(-1)
    ok = reach & stroke
    reason = np.where(~reach, UNREACHABLE, np.where(~stroke, STROKE, OK)).astype(object)
    return ok, reason


def check_feasible(robot: RobotParameters, gait: Gait) -> None:
    """Raise if any gait of the set is out of range, unreachable or beyond the stroke.

    Raises:
        InvalidParameterError, UnreachableError, StrokeLimitError.
    """
    validate_gait(gait)
    ok, reason = feasibility(robot, gait)
    if np.all(ok):
        return
    idx = np.argwhere(~np.atleast_1d(ok))[0]
    g = gait.arrays()
    one = Gait(*(float(np.atleast_1d(v)[tuple(idx)]) for v in g.as_dict().values()))
    desc = (f"S={one.step_length:g} m, T={one.gait_cycle:g} s, H={one.step_height:g} m, "
            f"H0={one.standing_height:g} m, beta={one.duty_cycle:g}")
    samples = np.linspace(0.0, 1.0, FEASIBILITY_SAMPLES, endpoint=False)
    motion = foot_motion(one, samples)
    if np.atleast_1d(reason)[tuple(idx)] == UNREACHABLE:
        bad = ~kinematics.reachable(robot.leg, motion.x, motion.z)
        i = int(np.flatnonzero(bad)[0]) if bad.any() else 0
        reach = robot.leg.thigh_length + robot.leg.shank_length
        raise UnreachableError(
            f"gait ({desc}) is unreachable: the foot at x={motion.x[i]:.3f} m, "
            f"z={motion.z[i]:.3f} m is {np.hypot(motion.x[i], motion.z[i] + robot.leg.hip_length):.3f} m "
            f"from the hip, beyond the leg's reach of {reach:.3f} m "
            f"(standing_height + step geometry too large)", parameter="standing_height")
    theta1, theta2 = kinematics.inverse_kinematics(robot.leg, motion.x, motion.z, check=False)
    length = hydraulics.cylinder_lengths(robot.actuator, np.stack([theta1, theta2], -1))
    hydraulics.check_stroke(robot.actuator, length, what=f"gait ({desc})")
    raise StrokeLimitError(f"gait ({desc}) leaves the cylinder stroke")  # mid-swing only
