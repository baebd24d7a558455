"""The closed loop on the bus, free of ROS: estimates and gaits in, gait commands out.

The ``energy_optimizer`` node feeds it the monitor's estimates (``on_estimate``), the gait the
trajectory publisher put in force (``on_gait``) and the answer to a gait command
(``on_refused``), the robot's falls (``on_fall``), and calls ``tick`` on a timer; ``tick`` returns the gait to command, if any.

A trial: the candidate is commanded; the publisher applies it at its next cycle boundary and
blends over ``blend_duration``; cycles that start after the blend belong to the candidate; the
first ``settle_cycles`` of them settle, the next ``eval_cycles`` are the measurement
(:func:`.evaluation.judge`). Then the next candidate. The loop **never leaves the robot on an
unmeasured gait**: when the monitor goes quiet (no estimate for ``monitor_timeout``), when a
measurement is spoilt by the monitor (gaps, rejected samples, no odometry), when paused, when
the budget is spent and on shutdown, it commands the best gait measured so far (before any,
the gait the robot had when the search began). A spoilt trial and a trial the monitor went
quiet in are failed trials of the seeker; after a pause the search goes on with a new candidate.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, List, Optional

from ..model.description.params import GAIT_PARAMETER_NAMES, Gait
from .evaluation import Cycle, EvaluationRule, judge
from .seeker import EnergySeeker, SeekError, Trial

WAITING, COMMANDING, SETTLING, MEASURING, PAUSED, DONE = (
    "waiting", "commanding", "settling", "measuring", "paused", "done")
SPOILT = ("gap", "rejected", "odometry")     # statuses that say the monitor, not the gait, failed
SAME_GAIT = 1e-9                              # relative tolerance of "the gait in force"


@dataclass
class Estimate:
    """The fields of one EnergyEstimate the loop reads."""

    cycles_completed: int
    cycles_without_odometry: int
    gaps: int
    samples_used: int
    samples_rejected: int
    cycle_start: float
    cycle_end: float
    cycle_distance: float
    cycle_total_energy: float
    cycle_supply_energy: float = math.nan     # the pump's, J (NaN: the monitor has none)


def same_gait(a: Gait, b: Gait) -> bool:
    return all(math.isclose(float(getattr(a, n)), float(getattr(b, n)), rel_tol=SAME_GAIT,
                            abs_tol=1e-12) for n in GAIT_PARAMETER_NAMES)


class SeekLoop:
    """See the module's doc. ``make_seeker(start_gait)`` builds the search (priors included)."""

    def __init__(self, make_seeker: Callable[[Gait], EnergySeeker], rule: EvaluationRule,
                 monitor_timeout: float = 2.0, resume_after: float = 2.0) -> None:
        self.make_seeker, self.rule = make_seeker, rule
        self.monitor_timeout, self.resume_after = float(monitor_timeout), float(resume_after)
        self.seeker: Optional[EnergySeeker] = None
        self.phase = WAITING
        self.reason = ""
        self.trial: Optional[Trial] = None
        self.start_gait: Optional[Gait] = None     # what the robot walked before the search
        self.gait_in_force: Optional[Gait] = None
        self.user_paused = False
        self._begin_eval: Optional[float] = None   # cycles starting after this are the trial's
        self._cycles: List[Cycle] = []
        self._last: Optional[Estimate] = None
        self._last_seen = -math.inf                # node clock of the last estimate
        self._last_tick = math.inf                 # node clock of the last tick
        self._paused_at = -math.inf
        self._command: Optional[Gait] = None
        self._samples0 = (0, 0)
        self._fell: Optional[str] = None           # a fall not yet answered by a hold

    # -- inputs -----------------------------------------------------------------------------
    def on_gait(self, gait: Gait, begin: float, blend: float) -> None:
        """The publisher put ``gait`` in force from ``begin``, blended over ``blend`` s."""
        self.gait_in_force = gait
        if self.start_gait is None and self.phase == WAITING:
            self.start_gait = gait
        if self.phase == COMMANDING and self.trial is not None and same_gait(gait,
                                                                           self.trial.gait):
            self.phase, self._begin_eval, self._cycles = SETTLING, begin + blend, []
            self._samples0 = ((self._last.samples_used, self._last.samples_rejected)
                              if self._last else (0, 0))

    def on_estimate(self, est: Estimate, now: float) -> None:
        """One monitor estimate, received at ``now`` (node clock)."""
        last, self._last, self._last_seen = self._last, est, now
        if last is None or est.cycles_completed <= last.cycles_completed:
            return
        if self.phase not in (SETTLING, MEASURING) or est.cycle_start < self._begin_eval - 1e-6:
            return
        self._cycles.append(Cycle(
            energy=est.cycle_total_energy, distance=est.cycle_distance,
            duration=est.cycle_end - est.cycle_start,
            on_odometry=est.cycles_without_odometry == last.cycles_without_odometry,
            gaps=est.gaps - last.gaps, supply_energy=est.cycle_supply_energy))
        if len(self._cycles) > self.rule.settle_cycles:
            self.phase = MEASURING

    def on_refused(self, why: str) -> None:
        """The publisher refused the commanded gait."""
        if self.phase == COMMANDING and self.trial is not None:
            self.seeker.refuse(self.trial, why)
            self.trial, self.phase, self.reason = None, WAITING, f"refused: {why}"

    def on_fall(self, why: str) -> None:
        """The robot fell: the trial under way fails (a fall is never the best) and the robot
        goes back to the best gait measured; the search goes on after ``resume_after``."""
        if self.phase in (COMMANDING, SETTLING, MEASURING) and self.trial is not None:
            self._fail(f"fell: {why}")
        if self.phase != DONE:
            self._fell = why                     # held at the next tick


    # -- control ----------------------------------------------------------------------------
    def restart(self) -> None:
        """A new search (a new target speed): from the gait in force now."""
        self.seeker, self.trial, self.phase, self.reason = None, None, WAITING, "restarted"
        self.start_gait = self.gait_in_force

    def pause(self, paused: bool) -> None:
        self.user_paused = bool(paused)

    def evaluations_done(self) -> int:
        return self.seeker.evaluations if self.seeker is not None else 0

    @property
    def best_gait(self) -> Optional[Gait]:
        """The gait to hold: the best measured, else the gait before the search."""
        best = self.seeker.best if self.seeker is not None else None
        return best.gait if best is not None else self.start_gait

    def tick(self, now: float) -> Optional[Gait]:
        """Advance; the gait to command now (None: nothing new to command)."""
        self._command = None
        # a node that was itself stalled (the model prior, a busy machine) cannot tell whether
        # the monitor was quiet: the silence is counted from its first tick after the stall
        if now - self._last_tick > self.monitor_timeout / 2 and self._last is not None:
            self._last_seen = max(self._last_seen, now)
        self._last_tick = now
        quiet = self._last is not None and now - self._last_seen > self.monitor_timeout
        if self.phase == DONE:
            return None
        if self._fell is not None:
            self._hold(PAUSED, f"the robot fell: {self._fell}", now)
            self._fell = None
            return self._command
        if self.user_paused or quiet:
            if self.phase != PAUSED:
                if self.phase in (COMMANDING, SETTLING, MEASURING) and self.trial is not None:
                    self._fail("the monitor went quiet" if quiet else "paused")
                self._hold(PAUSED, "monitor quiet" if quiet else "paused by the user", now)
            return self._command
        if self.phase == PAUSED:
            if now - self._paused_at < self.resume_after:
                return None
            self.phase = WAITING
        if self.phase == WAITING:
            if self.gait_in_force is None or self._last is None:
                return None
            if self.seeker is None:
                self.start_gait = self.start_gait or self.gait_in_force
                try:
                    self.seeker = self.make_seeker(self.start_gait)
                except SeekError as exc:          # no feasible gait reaches the speed: no search
                    self.phase, self.reason = DONE, str(exc)
                    return None
            self._next()
        elif self.phase == MEASURING and len(self._cycles) >= (self.rule.settle_cycles
                                                                + self.rule.eval_cycles):
            self._finish_trial(now)
        return self._command

    def _finish_trial(self, now: float) -> None:
        last = self._last
        used = last.samples_used - self._samples0[0]
        rejected = last.samples_rejected - self._samples0[1]
        ev = judge(self._cycles, self.seeker.space.velocity, self.rule, samples_used=used,
                   samples_rejected=rejected)
        self.seeker.tell(self.trial, ev)
        self.reason, self.trial = ev.status, None
        if any(word in ev.status for word in SPOILT):
            self._hold(PAUSED, f"measurement spoilt: {ev.status}", now)
            return
        self._next()

    def _fail(self, why: str) -> None:
        self.seeker.tell(self.trial, judge([], 1.0, self.rule, failure=why))
        self.trial = None

    def _next(self) -> None:
        if self.seeker.done:
            self._hold(DONE, f"budget of {self.seeker.budget} evaluations spent", None)
            return
        try:
            self.trial = self.seeker.ask()
        except SeekError as exc:                  # the box holds no feasible gait any more
            self._hold(DONE, str(exc), None)
            return
        self.phase, self._cycles = COMMANDING, []
        self._command = self.trial.gait

    def _hold(self, phase: str, reason: str, now: Optional[float]) -> None:
        self.phase, self.reason = phase, reason
        self._paused_at = now if now is not None else self._paused_at
        gait = self.best_gait
        if gait is not None and (self.gait_in_force is None
                                 or not same_gait(gait, self.gait_in_force)):
            self._command = gait
