"""What a sensor sample must be and what a time step may be: the one rule set of the sensor path.

Every path that turns samples into energy asks :class:`SampleRules` (the block path that the
live monitor and the bag analyser share, and the batch path, on numpy arrays; the JointState
path of electric robots, one sample at a time), so a sample is accepted or rejected for the
same reason everywhere. Two kinds of rules:

* **Values** (:meth:`SampleRules.cylinder_reasons`, :meth:`SampleRules.joint_reason`): finite numbers; cylinder lengths inside the stroke (or
  the triangle of Eq. 42); forces within the load cell's full scale (``force_sensor_range``;
  a force beyond what the supply gives but inside it is a real reading, analysed and counted as
  beyond supply by :mod:`.supply`); for JointState, joint speeds and torques within that
  full scale at the largest moment arm. With bounded inputs and a bounded
  time step every power and energy step is finite by construction.
* **Time** (:class:`SensorClock`, one per sample stream): a stamp more than ``max_future``
  ahead of the receive time is rejected (``stamp in the future``); stamps must increase by at
  least ``min_interval``; a step longer than ``max_gap`` starts a new segment (never
  integrated across); a sensor clock that jumped back for good is recognised after
  ``clock_jump_samples`` consistent samples and the stream resumes on the new time base, as
  after a gap; a forward jump (a gap in the stamps that the receive times do not show) is
  reported the same way.

The time rule has a per-sample form (:meth:`SensorClock.accept`) and a block form
(:meth:`SensorClock.accept_block`), tested equal (``tests/test_rules.py``); the block form is a
shortcut for blocks in which the per-sample rule would accept every sample, and falls back to
it otherwise.
"""
from __future__ import annotations

import math
import operator
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

import numpy as np

from ..errors import InvalidParameterError
from ..description.params import RobotParameters
from ..ranges import RANGES

REJECT_NONFINITE = "non-finite value"
REJECT_RANGE = "cylinder length out of range"
REJECT_FORCE = "cylinder force out of range"
REJECT_JOINT = "joint velocity or effort out of range"
REJECT_TIME = "time stamp not increasing"
REJECT_FUTURE = "stamp in the future"
REJECT_TOO_SOON = "time step too short"

_isfinite = math.isfinite
_le = operator.le


@dataclass(frozen=True)
class SensorPathConfig:
    """Options of the sensor path (the energy_monitor's parameters of the same names)."""

    # samples on each side of the derivative's line fit (k) and of the torque's, and how far
    # from the centre each reaches: +-5 and +-3 samples at SCalf's 1 kHz, +-2 and +-1 at
    # 500 Hz, the central difference and each sample's own torque at 100 Hz. Noise that the
    # power rectifies reads high; the fits' averaging keeps that bias small (docs/sensing.md)
    derivative_half_window: int = 5
    torque_half_window: int = 3
    fit_half_width: float = 0.0055    # s, the derivative's
    torque_half_width: float = 0.0035  # s, the torque's
    max_gap: float = 0.1              # s: a longer step between samples is a gap
    check_stroke: bool = True         # reject lengths outside the stroke (else only geometry)
    max_future: float = 0.5           # s: a stamp further ahead of the receive time is rejected
    min_interval: float = 1e-5        # s: stamps closer than this to the last one are rejected
    clock_jump_samples: int = 10      # consistent samples behind the time base that re-base it

    def __post_init__(self) -> None:
        for name in ("derivative_half_window", "torque_half_window", "fit_half_width",
                     "torque_half_width",
                     "max_gap", "max_future", "min_interval", "clock_jump_samples"):
            value = getattr(self, name)
            why = RANGES[name].why_not(value)
            if why is not None:
                raise InvalidParameterError.plain(name, value, why)
        if self.torque_half_window > self.derivative_half_window:
            raise InvalidParameterError.plain(
                "torque_half_window", self.torque_half_window,
                f"torque_half_window={self.torque_half_window!r} must not exceed "
                f"derivative_half_window={self.derivative_half_window!r} (the samples a row "
                "waits for)")
        if not self.min_interval < self.max_gap:
            raise InvalidParameterError.plain(
                "min_interval", self.min_interval,
                f"min_interval={self.min_interval!r} must be below max_gap={self.max_gap!r}")


@dataclass(frozen=True)
class ClockJump:
    """A sensor clock that jumped for good: at stamp ``t`` (new time base) by ``jump`` s."""

    t: float
    jump: float


class SensorClock:
    """The time rule of one sample stream (its state: the time base of accepted samples).

    :meth:`accept` is the rule, one sample at a time; :meth:`accept_block` gives the same
    answers for a block of stamps.
    """

    __slots__ = ("max_gap", "max_future", "min_interval", "jump_samples", "last_t", "last_r",
                 "_run_t", "_run_n", "jumps", "last_jump")

    def __init__(self, config: SensorPathConfig) -> None:
        self.max_gap = float(config.max_gap)
        self.max_future = float(config.max_future)
        self.min_interval = float(config.min_interval)
        self.jump_samples = int(config.clock_jump_samples)
        self.last_t = -math.inf          # stamp of the last accepted sample
        self.last_r = math.nan           # its receive time (NaN: unknown)
        self._run_t = -math.inf          # the run of samples behind the time base
        self._run_n = 0
        self.jumps = 0                   # clock jumps seen (forward and back)
        self.last_jump: Optional[ClockJump] = None

    def accept(self, t: float, r: Optional[float] = None) -> Tuple[Optional[str], bool]:
        """One sample stamped ``t`` received at ``r`` (None: unknown; no future check).

        Returns:
            ``(reason, new_segment)``: the rejection reason or None, and whether the accepted
            sample begins a new segment (after a gap or a clock jump).
        """
        if r is not None and t > r + self.max_future:
            return REJECT_FUTURE, False
        last = self.last_t
        if t <= last:
            # behind the time base: a repeat, a stray old stamp, or a clock that jumped back
            if self._run_n and self._run_t < t <= self._run_t + self.max_gap \
                    and t - self._run_t >= self.min_interval:
                self._run_n += 1
            else:
                self._run_n = 1
            self._run_t = t
            if self._run_n < self.jump_samples:
                return REJECT_TIME, False
            self._jumped(t, t - last)
            self._run_n = 0
            self.last_t, self.last_r = t, (math.nan if r is None else r)
            return None, True
        if t - last < self.min_interval:
            return REJECT_TOO_SOON, False
        self._run_n = 0
        gap = t - last > self.max_gap and last != -math.inf
        if gap and r is not None and (t - last) - (r - self.last_r) > self.max_gap:
            self._jumped(t, (t - last) - (r - self.last_r))   # a gap the receive times lack
        self.last_t, self.last_r = t, (math.nan if r is None else r)
        return None, gap

    def _jumped(self, t: float, jump: float) -> None:
        self.jumps += 1
        self.last_jump = ClockJump(float(t), float(jump))

    def accept_block(self, t, r=None) -> Tuple[np.ndarray, np.ndarray]:
        """:meth:`accept` for every stamp of a block, in order.

        Args:
            t: (N,) stamps, s (finite). r: (N,) receive times, s, or None.

        Returns:
            ``(reason, new_segment)``: (N,) object array ("" where accepted) and (N,) bool.
        """
        t = np.asarray(t, dtype=float)
        n = t.size
        reason = np.full(n, "", dtype=object)
        new = np.zeros(n, dtype=bool)
        if n == 0:
            return reason, new
        steps = np.diff(np.concatenate([[self.last_t], t]))
        regular = bool(np.all(steps >= self.min_interval))          # increasing, never too soon
        if regular and r is not None:
            r = np.asarray(r, dtype=float)
            with np.errstate(invalid="ignore"):     # NaN: unknown, no future check
                regular = bool(np.all((t <= r + self.max_future) | np.isnan(r)))
        if not regular:                                             # the rule, sample by sample
            rr = r.tolist() if r is not None else [None] * n
            for i, (ti, ri) in enumerate(zip(t.tolist(), rr)):
                why, seg = self.accept(ti, ri)
                if why is not None:
                    reason[i] = why
                new[i] = seg
            return reason, new
        # every sample is accepted: only gaps (and forward clock jumps at them) remain
        new[:] = steps > self.max_gap
        if self.last_t == -math.inf:
            new[0] = False
        if r is not None and new.any():
            dr = np.diff(np.concatenate([[self.last_r], r]))
            with np.errstate(invalid="ignore"):
                jump = steps - dr
            for i in np.flatnonzero(new & (jump > self.max_gap)):  # NaN (unknown r) is False
                self._jumped(float(t[i]), float(jump[i]))
        self._run_n = 0
        self.last_t = float(t[-1])
        self.last_r = float(r[-1]) if r is not None else math.nan
        return reason, new


class SampleRules:
    """The value rules of samples for one robot, and a :class:`SensorClock` per stream."""

    def __init__(self, robot: RobotParameters, config: SensorPathConfig = SensorPathConfig()
                 ) -> None:
        self.robot = robot
        self.config = config
        from ..equations import legs
        self.shape = robot.actuator_shape
        # per actuator (n_legs, n_joints): each leg's cylinders by its kind
        self.length_lo, self.length_hi = legs.stroke_bounds(robot, stroke=config.check_stroke)
        self.force_max = np.stack([np.asarray(k.actuator.force_sensor_range, dtype=float)
                                   for k in robot.leg_kinds])
        # JointState: the largest torque a cylinder's reading can stand for at the joint (the
        # largest moment arm over the stroke times the full scale), and the joint speed limit
        self.torque_max = legs.largest_moment_arm(robot) * self.force_max
        self.speed_max = float(robot.limits.max_joint_speed)
        self._tmax = self.torque_max.ravel().tolist()

    def clock(self) -> SensorClock:
        """A fresh time rule for one sample stream."""
        return SensorClock(self.config)

    # -- cylinder samples ----------------------------------------------------------------------
    def cylinder_reasons(self, t, length, force) -> np.ndarray:
        """Why each sample's values cannot be used: (N,) object array, "" where usable
        (NaN fails every comparison, inf the bounds).

        Args:
            t: (N,) s; length, force: (N, n_legs, n_joints) m and N.
        """
        t = np.asarray(t, dtype=float)
        length = np.asarray(length, dtype=float)
        force = np.asarray(force, dtype=float)
        n = t.shape[0]
        reason = np.full(n, "", dtype=object)
        per_sample = tuple(range(1, length.ndim))         # all values of a sample (N may be 0)
        finite = (np.isfinite(t) & np.isfinite(length).all(per_sample)
                  & np.isfinite(force).all(per_sample))
        in_range = ((length >= self.length_lo) & (length <= self.length_hi)).all(per_sample)
        in_force = (np.abs(force) <= self.force_max).all(per_sample)
        reason[finite & ~in_force] = REJECT_FORCE
        reason[finite & ~in_range] = REJECT_RANGE
        reason[~finite] = REJECT_NONFINITE
        return reason

    # -- JointState samples --------------------------------------------------------------------
    def joint_reason(self, t: float, velocity: Sequence[float], effort: Sequence[float]
                     ) -> Optional[str]:
        """Why one JointState's velocities (rad/s) and efforts (N m) cannot be used."""
        if not (_isfinite(t) and all(map(_isfinite, velocity)) and all(map(_isfinite, effort))):
            return REJECT_NONFINITE
        speed = self.speed_max
        if not (all(abs(w) <= speed for w in velocity)
                and all(map(_le, map(abs, effort), self._tmax))):
            return REJECT_JOINT
        return None


def count_reasons(counts: dict, reasons) -> None:
    """Add the non-empty reasons of an array to a {reason: count} dict."""
    values, n = np.unique(np.asarray(reasons, dtype=object)[np.asarray(reasons) != ""],
                          return_counts=True)
    for why, k in zip(values.tolist(), n.tolist()):
        counts[why] = counts.get(why, 0) + int(k)
