"""The limits a trot must keep: the one feasibility rule, without the dynamics it judges.

A gait is feasible when, over a whole cycle, the foot stays in the leg's workspace (Eq. 2-3),
the cylinders inside their stroke (Eq. 36), the swing lasts at least ``min_swing_time`` (and,
at a publisher's rate, spans ``min_swing_setpoints`` setpoints), the joints turn no faster
than ``max_joint_speed``, the pistons move no faster than the valve's ``max_velocity`` and the
cylinders need no more push or pull than the supply gives them (``p_s A_A - p_t A_B`` and
``p_s A_B - p_t A_A``: config ``robot.limits``, ``robot.actuator``, ``robot.hydraulics``).

The kinematic part is vectorised over gait sets here (:func:`feasibility`); the force limit
needs the dynamics and is judged on the energy integration's own peaks
(:func:`force_within_limits`); :func:`energy.predict_energy` combines both in one
integration, and :func:`limit_error` words the first limit a gait breaks. Nothing here
integrates: the layers run limits -> energy -> :mod:`.feasibility` (``check_feasible``, the
entry point of every caller), with no cycle.
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from . import hydraulics, kinematics, legs
from ..errors import GaitLimitError, StrokeLimitError, UnreachableError
from ..description.params import Gait, RobotParameters
from .support import body_foot_motion

FEASIBILITY_SAMPLES = 400
OK = ""
UNREACHABLE = "unreachable"
STROKE = "cylinder stroke"
SWING = "swing too short"
SPEED = "joint speed"
VELOCITY = "cylinder velocity"
FORCE = "cylinder force"


CHUNK_GAITS = 64  # gaits checked at once: small arrays stay in cache and in reused memory


def feasibility(robot: RobotParameters, gait: Gait, samples: int = FEASIBILITY_SAMPLES, *,
                rate: Optional[float] = None, support_model: str = "paper"):
    """The kinematic limits of every gait of a set (all but the force limit).

    The trajectory of one leg over a cycle is checked (all legs follow the same trajectory in
    their own hip frames): ``samples`` phases plus mid-stance, lift-off and mid-swing.

    Args:
        rate: The setpoint rate, Hz, the swing must span ``min_swing_setpoints`` of (None:
            only ``min_swing_time`` applies).
        support_model: The feet move as its trunk does (:func:`.support.body_foot_motion`:
            the ``trunk`` model's bounce).

    Returns:
        ``(ok, reason)``: bool array of shape ``gait.shape`` and an object array of reasons
        ("" where feasible; the first limit broken in the order of the module docstring).
    """
    g = gait.arrays()
    flat = [np.ravel(v) for v in g.as_dict().values()]
    n = flat[0].size
    ok = np.empty(n, dtype=bool)
    reason = np.empty(n, dtype=object)
    for i in range(0, n, CHUNK_GAITS):
        chunk = Gait(*(v[i:i + CHUNK_GAITS] for v in flat))
        ok[i:i + CHUNK_GAITS], reason[i:i + CHUNK_GAITS] = _feasibility(robot, chunk, samples,
                                                                        rate, support_model)
    return ok.reshape(g.shape), reason.reshape(g.shape)


LIMIT_ROUNDING = 1e-9     # relative: a value this close to a limit is at the limit


def swing_time_ok(robot: RobotParameters, gait: Gait, rate: Optional[float] = None) -> np.ndarray:
    """(1 - beta) T >= min_swing_time, and >= min_swing_setpoints / rate at a given rate; a
    swing equal to the limit up to rounding (``LIMIT_ROUNDING``) is at the limit, not below it
    (beta 0.8 at T 0.5 s is (1 - 0.8) 0.5 = 0.09999999999999998 s in floating point)."""
    swing = (1.0 - np.asarray(gait.duty_cycle, dtype=float)) * np.asarray(gait.gait_cycle, float)
    need = robot.limits.min_swing_time
    if rate is not None:
        need = max(need, robot.limits.min_swing_setpoints / float(rate))
    return swing >= need * (1.0 - LIMIT_ROUNDING)


def _feasibility(robot: RobotParameters, g: Gait, samples: int, rate: Optional[float],
                 support_model: str):
    beta = np.asarray(g.duty_cycle)[..., None]
    phase = np.concatenate([np.broadcast_to(np.linspace(0.0, 1.0, samples, endpoint=False),
                                            beta.shape[:-1] + (samples,)),
                            0.5 * beta, beta, 0.5 * (1.0 + beta)], axis=-1)
    expanded = Gait(*(np.asarray(v)[..., None] for v in g.as_dict().values()))
    motion, _ = body_foot_motion(support_model, expanded, phase, robot.gravity)
    reach = stroke = speed = velocity = True
    for kind in _distinct(robot.leg_kinds):      # every leg walks the same foot trajectory
        r, s, w, v = _kind_limits(robot, kind, motion)
        reach, stroke, speed, velocity = reach & r, stroke & s, speed & w, velocity & v
    swing = swing_time_ok(robot, g, rate)
    ok = reach & stroke & swing & speed & velocity
    reason = np.select([~reach, ~stroke, ~swing, ~speed, ~velocity],
                       [UNREACHABLE, STROKE, SWING, SPEED, VELOCITY], OK).astype(object)
    return ok, reason


def _distinct(kinds):
    """The kinds of leg, each once, in leg order."""
    seen = {}
    for kind in kinds:
        seen.setdefault(id(kind), kind)
    return list(seen.values())


def _kind_limits(robot: RobotParameters, kind, motion):
    """(reachable, in stroke, joint speed ok, piston speed ok) over the last axis of a foot
    motion, for legs of one kind (its links, its mounts, its knee's branch)."""
    reach = kinematics.reachable(kind.leg, motion.x, motion.z).all(-1)
    theta, theta_dot, length, piston = _kind_rates(kind, motion)
    stroke = hydraulics.length_in_range(kind.actuator, length).all(-1).all(-1)
    speed = (np.abs(theta_dot) <= robot.limits.max_joint_speed).all(-1).all(-1)
    velocity = (piston <= np.asarray(kind.actuator.max_velocity)).all(-1).all(-1)
    return reach, stroke, speed, velocity


def _kind_rates(kind, motion):
    """Joint angles and rates, cylinder lengths and piston speeds of a foot motion."""
    with np.errstate(invalid="ignore", divide="ignore"):
        theta, theta_dot, _, _ = kinematics.joint_rates(kind.leg, motion.position,
                                                        motion.velocity, check=False,
                                                        knee=kind.knee)
        theta, theta_dot = kind.with_all_joints(theta), kind.with_all_joints(theta_dot)
        length = hydraulics.cylinder_lengths(kind.actuator, legs.mirrored(kind, theta))
        piston = hydraulics.moment_arm(kind.actuator, length) * np.abs(theta_dot)
    return theta, theta_dot, length, piston


def force_within_limits(robot: RobotParameters, peak_pull, peak_push) -> np.ndarray:
    """Whether the largest tension and compression per joint, (..., n_joints) N (>= 0; NaN or inf for
    an unknown force), are within what the supply can pull and push."""
    return ((np.asarray(peak_pull) <= robot.pull_force_limit)
            & (np.asarray(peak_push) <= robot.push_force_limit)).all(-1)


def force_limit_excess(robot: RobotParameters, peak_pull, peak_push):
    """The worst force of one gait against its limit: ``(ratio, joint, "pull"|"push", force,
    limit)``, for the error message."""
    pull = np.asarray(peak_pull, dtype=float) / robot.pull_force_limit
    push = np.asarray(peak_push, dtype=float) / robot.push_force_limit
    ratios = np.stack([pull, push])                               # (pull|push, joints)
    kind, joint = np.unravel_index(int(np.argmax(np.where(np.isnan(ratios), np.inf, ratios))),
                                   ratios.shape)
    force = (peak_pull, peak_push)[kind][joint]
    limit = (robot.pull_force_limit, robot.push_force_limit)[kind][joint]
    return float(ratios[kind, joint]), int(joint), ("pull", "push")[kind], float(force), float(limit)


def _newtons(force: float) -> str:
    """A force for a message: whole newtons, or 3 significant digits where that is absurd
    (a config's 1e300 kg trunk must not print a 300-digit line)."""
    return f"{force:.0f} N" if abs(force) < 1e9 else f"{force:.3g} N"


def limit_error(robot: RobotParameters, values: tuple, reason: str, support_model: str = "paper",
                rate: Optional[float] = None, peak_pull=None, peak_push=None) -> Exception:
    """The error of one gait (``values`` = S, T, H, H0, beta) that breaks the limit ``reason``
    (a :func:`feasibility` reason, or ``FORCE`` with the integration's peaks per joint)."""
    one = Gait(*values)
    desc = (f"S={one.step_length:g} m, T={one.gait_cycle:g} s, H={one.step_height:g} m, "
            f"H0={one.standing_height:g} m, beta={one.duty_cycle:g}")
    if reason == FORCE:
        _, j, kind, force, limit = force_limit_excess(robot, peak_pull, peak_push)
        return GaitLimitError(
            f"gait ({desc}, {support_model} support) needs {_newtons(force)} of {kind} of the "
            f"{robot.actuator.cylinder_labels[j]} cylinder, beyond the {_newtons(limit)} the supply gives it "
            "(robot.hydraulics: supply pressure and areas)", parameter="step_length")
    samples = np.linspace(0.0, 1.0, FEASIBILITY_SAMPLES, endpoint=False)
    motion, _ = body_foot_motion(support_model, one, samples, robot.gravity)
    kinds = _distinct(robot.leg_kinds)
    column = {UNREACHABLE: 0, STROKE: 1, SPEED: 2, VELOCITY: 3}.get(reason)
    kind = kinds[0]
    if column is not None:          # the kind of leg that breaks it (the front one first)
        key = Gait(*(np.asarray(v)[..., None] for v in one.as_dict().values()))
        key_motion, _ = body_foot_motion(
            support_model, key, np.concatenate([samples, [0.5 * one.duty_cycle, one.duty_cycle,
                                                          0.5 * (1 + one.duty_cycle)]]),
            robot.gravity)
        kind = next((k for k in kinds
                     if not bool(_kind_limits(robot, k, key_motion)[column])), kinds[0])
    leg, act = kind.leg, kind.actuator
    if reason == UNREACHABLE:
        bad = ~kinematics.reachable(leg, motion.x, motion.z)
        i = int(np.flatnonzero(bad)[0]) if bad.any() else 0
        reach = leg.thigh_length + leg.shank_length
        return UnreachableError(
            f"gait ({desc}) is unreachable: the foot at x={motion.x[i]:.3f} m, "
            f"z={motion.z[i]:.3f} m is "
            f"{np.hypot(motion.x[i], motion.z[i] + leg.hip_length):.3f} m "
            f"from the hip, beyond the leg's reach of {reach:.3f} m "
            f"(standing_height + step geometry too large)", parameter="standing_height")
    if reason == SWING:
        swing = (1.0 - one.duty_cycle) * one.gait_cycle
        need = robot.limits.min_swing_time
        text = f"min_swing_time {need:g} s (robot.limits.min_swing_time)"
        if rate is not None and robot.limits.min_swing_setpoints / rate > need:
            need = robot.limits.min_swing_setpoints / rate
            text = (f"{robot.limits.min_swing_setpoints} setpoints at {rate:g} Hz "
                    f"(robot.limits.min_swing_setpoints)")
        return GaitLimitError(f"gait ({desc}) has a swing of {swing:.4f} s, shorter than "
                              f"{need:.4f} s: {text}", parameter="duty_cycle")
    theta, theta_dot, length, piston = _kind_rates(kind, motion)
    if reason == STROKE:
        try:
            hydraulics.check_stroke(act, length, what=f"gait ({desc})")
        except StrokeLimitError as exc:
            return exc
        return StrokeLimitError(f"gait ({desc}) leaves the cylinder stroke")  # at a key phase
    if reason == SPEED:
        w = float(np.nanmax(np.abs(theta_dot)))
        return GaitLimitError(f"gait ({desc}) turns a joint at {w:.2f} rad/s, faster than "
                              f"max_joint_speed {robot.limits.max_joint_speed:g} rad/s "
                              "(robot.limits.max_joint_speed)", parameter="gait_cycle")
    per_joint = np.nanmax(piston.reshape(-1, piston.shape[-1]), 0)
    j = int(np.nanargmax(per_joint / np.asarray(act.max_velocity)))
    return GaitLimitError(f"gait ({desc}) moves the {act.cylinder_labels[j]} piston at "
                          f"{np.nanmax(piston[..., j]):.3f} m/s, faster than its max_velocity "
                          f"{act.max_velocity[j]:g} m/s (robot.actuator.max_velocity)",
                          parameter="gait_cycle")
