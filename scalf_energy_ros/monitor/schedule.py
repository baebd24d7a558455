"""Which gait is active when: live gait changes start at a cycle boundary and blend over a cycle.

A change requested at time ``now`` starts at the next cycle boundary of the active gait (RF
touchdown) and blends from the old to the new foot trajectory over one cycle of the new gait with
a C2 "smootherstep" weight, so foot positions, velocities and accelerations, and hence the joint
setpoints, never jump. Foot forces are blended with the same weight; the stance flags switch to
the new gait at half the blend.

A walk's first segment may blend too: from stepping in place (the same gait at the rule table's
least stride), over ``start_cycles`` of its own cycles from its begin. That is the start ramp of
a robot that stands and then walks: the trunk is brought to speed over those cycles instead of
at the first step (a free base thrown into a long-flight trot at full stride fell within a
cycle, docs/physics.md). Its travel counts the ramp (:meth:`GaitSchedule.travel`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Optional

import numpy as np

from ..model.prediction.feasibility import judged
from ..model.description.params import (Gait, RobotParameters, validate_gait, validate_start_cycles,
                                        validate_support_model)
from ..model.prediction.robot_model import RobotState, leg_state, support_state
from ..model.equations.support import law_velocity
from ..model.equations.trajectory import FootMotion
from ..model.ranges import RANGES


@dataclass(frozen=True)
class GaitSegment:
    """A gait in effect from ``begin``; its phase 0 (RF touchdown) is at ``begin``."""

    gait: Gait
    support_model: str
    begin: float               # s
    blend_duration: float      # s of blending from the previous segment (0: none)

    def velocity(self, robot: RobotParameters) -> float:
        """Body velocity by the support model's law for ``robot``, m/s
        (:func:`..model.equations.support.law_velocity`)."""
        return float(law_velocity(robot, self.support_model, self.gait))

    def phase(self, t) -> np.ndarray:
        """Robot cycle phase (unwrapped: cycles since ``begin``)."""
        return (np.asarray(t, dtype=float) - self.begin) / self.gait.gait_cycle

    @classmethod
    def starting(cls, gait: Gait, support_model: str, begin: float,
                 start_cycles: float = 0.0) -> "GaitSegment":
        """A walk's first segment: ``gait`` from ``begin``, reached from stepping in place over
        ``start_cycles`` of its cycles (0: at full stride from the first step)."""
        return cls(gait, support_model, float(begin),
                   validate_start_cycles(start_cycles) * gait.gait_cycle)

    def standing(self) -> "GaitSegment":
        """What a first segment's blend starts from: this gait stepping in place (the least
        stride of the rule table, 0.01 m), from the same begin."""
        gait = self.gait.replace(step_length=RANGES["step_length"].lo)
        return GaitSegment(gait, self.support_model, self.begin, 0.0)


def segment_from_message(msg, robot: Optional[RobotParameters] = None, *,
                         supply: bool = False) -> GaitSegment:
    """The gait segment a GaitParameters message announces: an rclpy message live, a rosbags
    one offline (same fields).

    With ``robot``, the gait must also be feasible for it (the one rule of
    :mod:`model.feasibility`: a gait whose swing lasts 1 ms is refused, not integrated), judged
    by the integration that also gives its prediction (``supply``: with the pump's side, as the
    monitor and the analysis want it), so the gait is validated and integrated once.

    Raises:
        ModelError: an invalid or infeasible gait, an unknown support model.
    """
    gait = Gait(float(msg.step_length), float(msg.gait_cycle), float(msg.step_height),
                float(msg.standing_height), float(msg.duty_cycle))
    if robot is not None:
        judged(robot, gait, msg.support_model, supply=supply)
    else:
        validate_gait(gait)
        validate_support_model(msg.support_model)
    begin = msg.cycle_start.sec + 1e-9 * msg.cycle_start.nanosec
    return GaitSegment(gait, msg.support_model, begin, max(0.0, float(msg.blend_duration)))


def smootherstep(s):
    """w(s) = 6s^5 - 15s^4 + 10s^3 on [0, 1] and its first two derivatives in s."""
    s = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
    w = s ** 3 * (s * (6 * s - 15) + 10)
    dw = 30 * s ** 2 * (s - 1) ** 2
    ddw = 60 * s * (s - 1) * (2 * s - 1)
    return w, dw, ddw


class GaitSchedule:
    """The sequence of gait segments, evaluated at any time since the first."""

    def __init__(self, robot: RobotParameters, gait: Gait, support_model: str, start: float,
                 *, history: int = 64, start_cycles: float = 0.0) -> None:
        """``start_cycles``: the walk starts from stepping in place and reaches ``gait`` over
        that many of its cycles (0: at full stride from the first step)."""
        validate_gait(gait)
        validate_support_model(support_model)
        self.robot = robot
        self.history = history
        self.segments: List[GaitSegment] = [
            GaitSegment.starting(gait, support_model, start, start_cycles)]
        self._velocities: dict = {}

    @classmethod
    def of_segment(cls, robot: RobotParameters, segment: GaitSegment, *,
                   history: int = 64) -> "GaitSchedule":
        """A schedule that begins with ``segment``: valid already (a segment is made by
        :func:`segment_from_message` or :meth:`request`, which validate where it enters)."""
        schedule = cls.__new__(cls)
        schedule.robot, schedule.history, schedule.segments = robot, history, [segment]
        schedule._velocities = {}
        return schedule

    @property
    def current(self) -> GaitSegment:
        """The latest segment (possibly starting in the future)."""
        return self.segments[-1]

    def segment_at(self, t: float) -> GaitSegment:
        """The segment in effect at time t."""
        for seg in reversed(self.segments):
            if t >= seg.begin:
                return seg
        return self.segments[0]

    def next_boundary(self, t: float) -> float:
        """The first cycle boundary of the segment in effect at/after t, after any blend."""
        seg = self.current
        earliest = max(t, seg.begin + seg.blend_duration)
        cycles = math.ceil((earliest - seg.begin) / seg.gait.gait_cycle - 1e-9)
        return seg.begin + max(cycles, 0) * seg.gait.gait_cycle

    def request(self, gait: Gait, now: float, support_model: Optional[str] = None,
                blend_cycles: float = 1.0) -> GaitSegment:
        """Schedule a new gait: it begins at the next cycle boundary and blends over a cycle.

        A request made while another one is still waiting to begin replaces it.
        """
        validate_gait(gait)
        support_model = support_model or self.current.support_model
        validate_support_model(support_model)
        if len(self.segments) > 1 and self.current.begin > now:
            self.segments.pop()          # replace the one not yet begun
        begin = self.next_boundary(now)
        seg = GaitSegment(gait, support_model, begin, blend_cycles * gait.gait_cycle)
        self.add(seg)
        return seg

    def add(self, seg: GaitSegment) -> None:
        """Append a segment (e.g. received from /scalf/gait_parameters)."""
        while self.segments and self.segments[-1].begin >= seg.begin:
            self.segments.pop()
        self.segments.append(seg)
        del self.segments[:-self.history]

    def state_at(self, t) -> RobotState:
        """Model state of all legs at times t (N,), blending where a transition is under way."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        n_legs = len(self.robot.leg_names)
        idx_all = np.arange(t.size)
        order = np.full(t.size, -1)
        for k, seg in enumerate(self.segments):
            end = self.segments[k + 1].begin if k + 1 < len(self.segments) else np.inf
            sel = (t >= (seg.begin if k else -np.inf)) & (t < end)
            if np.any(sel):
                order[sel] = k
        states = []
        for k in np.unique(order):
            sel = order == k
            states.append((idx_all[sel], self._segment_state(k, t[sel])))
        if len(states) == 1:
            return states[0][1]
        return _concat_states(states, t.size, n_legs)

    def _motion(self, seg: GaitSegment, t):
        phase = np.mod(seg.phase(t), 1.0)
        return support_state(self.robot, seg.gait, phase, seg.support_model, check=False)

    def _segment_state(self, k: int, t) -> RobotState:
        seg = self.segments[k]
        motion, force = self._motion(seg, t)
        if seg.blend_duration <= 0:
            return leg_state(self.robot, motion, force)
        s = (t - seg.begin) / seg.blend_duration
        blending = s < 1.0
        if not np.any(blending):
            return leg_state(self.robot, motion, force)
        old_motion, old_force = self._motion(self._before(k), t)
        w, dw, ddw = smootherstep(s)
        dw, ddw = dw / seg.blend_duration, ddw / seg.blend_duration ** 2
        w, dw, ddw = (v[:, None] for v in (w, dw, ddw))
        blended = _blend(old_motion, motion, w, dw, ddw)
        force = old_force + w[..., None] * (force - old_force)
        return leg_state(self.robot, blended, force)

    def _before(self, k: int) -> GaitSegment:
        """What segment ``k`` blends from: the one before it, or for the first, standing."""
        return self.segments[k - 1] if k else self.segments[0].standing()

    def segment_index(self, t) -> np.ndarray:
        """Index of the segment in effect at each time (0 before the first begins)."""
        begins = np.array([seg.begin for seg in self.segments])
        return np.maximum(np.searchsorted(begins, np.asarray(t, dtype=float), side="right") - 1, 0)

    def stance_flags(self, t) -> np.ndarray:
        """Stance flags (N, n_legs) at times t without evaluating the dynamics (the rule of
        :meth:`state_at`: during a blend the old gait's flags hold for its first half)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        begin, period, beta = self._flag_gait(t)
        phase = np.mod(((t - begin) / period)[:, None] - self._offsets, 1.0)
        return phase <= beta[:, None]

    def _flag_gait(self, t):
        """(begin, period, beta) per time of the gait whose stance flags hold there: during a
        blend the old gait's for its first half."""
        k = self.segment_index(t)
        blend = np.array([seg.blend_duration for seg in self.segments])
        begin = np.array([seg.begin for seg in self.segments])
        use_old = (k > 0) & (blend[k] > 0) & (t - begin[k] < 0.5 * blend[k])
        k_flags = np.where(use_old, k - 1, k)
        period = np.array([seg.gait.gait_cycle for seg in self.segments])[k_flags]
        beta = np.array([seg.gait.duty_cycle for seg in self.segments])[k_flags]
        return begin[k_flags], period, beta

    def stance_fractions(self, t_start, t_end) -> np.ndarray:
        """The share of each step [t_start, t_end] that each leg spends in stance, (N, n_legs):
        a step that crosses a touchdown or a lift-off is split at it, by the gait in force at
        its end (the rule of :meth:`stance_flags`), so the energy of a step is not all given to
        the phase it ends in. A step of no length takes its end's flag."""
        t1 = np.atleast_1d(np.asarray(t_end, dtype=float))
        t0 = np.broadcast_to(np.asarray(t_start, dtype=float), t1.shape)
        begin, period, beta = self._flag_gait(t1)
        beta = beta[:, None]
        p1 = ((t1 - begin) / period)[:, None] - self._offsets
        p0 = ((t0 - begin) / period)[:, None] - self._offsets
        share = (np.mod(p1, 1.0) <= beta).astype(float)
        cross = np.flatnonzero(share != (np.mod(p0, 1.0) <= beta))
        if cross.size:                   # only a step across a switch is split, at it
            a, b = p0.ravel()[cross], p1.ravel()[cross]
            lim = np.broadcast_to(beta, p1.shape).ravel()[cross]
            fa, fb = np.floor(a), np.floor(b)
            stance = (fb - fa) * lim + np.minimum(b - fb, lim) - np.minimum(a - fa, lim)
            share.ravel()[cross] = np.clip(stance / (b - a), 0.0, 1.0)
        return share

    @property
    def _offsets(self) -> np.ndarray:
        return np.asarray(self.robot.phase_offsets, dtype=float)

    def cycle_of(self, t):
        """Per time: (segment index, cycle number in it, cycle start, cycle end)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        k = self.segment_index(t)
        begin = np.array([seg.begin for seg in self.segments])[k]
        period = np.array([seg.gait.gait_cycle for seg in self.segments])[k]
        n = np.floor((t - begin) / period).astype(np.int64)
        return k, n, begin + n * period, begin + (n + 1) * period

    def travel(self, t: float) -> float:
        """Body travel since the first segment began, m (each segment at its own velocity; a
        first segment's start ramp at the blended one, v0 + (v - v0) w(s), integrated exactly:
        the integral of smootherstep is s^6 - 3 s^5 + 5/2 s^4)."""
        x = 0.0
        for k, seg in enumerate(self.segments):
            end = self.segments[k + 1].begin if k + 1 < len(self.segments) else np.inf
            if t <= seg.begin and k:
                break
            v, tau = self.velocity(seg), min(t, end) - seg.begin
            x += v * tau
            if k == 0 and seg.blend_duration > 0 and tau > 0:
                s = min(tau / seg.blend_duration, 1.0)
                lag = s - s ** 4 * (s * (s - 3) + 2.5)          # integral of 1 - w over [0, s]
                x -= (v - self.velocity(seg.standing())) * seg.blend_duration * lag
        return x

    def velocity(self, seg: GaitSegment) -> float:
        """``seg``'s law velocity for the schedule's robot, m/s (kept per gait: a cycle's
        distance asks for it at every boundary)."""
        key = (tuple(seg.gait.as_dict().values()), seg.support_model)
        cache = self._velocities
        if key not in cache:
            if len(cache) >= 4 * self.history:
                cache.clear()
            cache[key] = seg.velocity(self.robot)
        return cache[key]


def _blend(old: FootMotion, new: FootMotion, w, dw, ddw) -> FootMotion:
    dx, dz = new.x - old.x, new.z - old.z
    dxd, dzd = new.x_dot - old.x_dot, new.z_dot - old.z_dot
    dxdd, dzdd = new.x_ddot - old.x_ddot, new.z_ddot - old.z_ddot
    return FootMotion(
        x=old.x + w * dx, z=old.z + w * dz,
        x_dot=old.x_dot + dw * dx + w * dxd, z_dot=old.z_dot + dw * dz + w * dzd,
        x_ddot=old.x_ddot + ddw * dx + 2 * dw * dxd + w * dxdd,
        z_ddot=old.z_ddot + ddw * dz + 2 * dw * dzd + w * dzdd,
        stance=np.where(w < 0.5, old.stance, new.stance),
        phase=new.phase)


def _concat_states(parts, n: int, n_legs: int) -> RobotState:
    fields = {}
    for name in RobotState.__dataclass_fields__:
        if name == "motion":
            continue
        first = getattr(parts[0][1], name)
        out = np.empty((n,) + first.shape[1:], dtype=first.dtype)
        for idx, st in parts:
            out[idx] = getattr(st, name)
        fields[name] = out
    mfields = {}
    for name in FootMotion.__dataclass_fields__:
        first = getattr(parts[0][1].motion, name)
        out = np.empty((n,) + first.shape[1:], dtype=first.dtype)
        for idx, st in parts:
            out[idx] = getattr(st.motion, name)
        mfields[name] = out
    return RobotState(motion=FootMotion(**mfields), **fields)
