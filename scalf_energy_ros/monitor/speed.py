"""Velocity commands to step lengths, without stalling the node that asks.

A ``/cmd_vel`` forward speed v asks for the step length whose body velocity, by the support
model's own law (2S/T for ``paper``, S/(beta T) for ``physical``, (S + r dphi)/(beta T) for
``trunk``: :func:`..model.equations.support.step_length_for`), is v: the largest feasible step
length of a 5 mm grid that does not exceed it (the smallest feasible one when none is that
short). Feasibility is the one rule of every tool
(``predict_energy`` with its force limit, at the publisher's rate), judged only where the answer
needs it. The kinematic limits (:func:`..model.equations.limits.feasibility`, the rule's
first part) are judged on the whole grid at once, which is cheap (0.08 s); the force limit,
which needs the cycle's integration, only from the wanted step length downwards (upwards when
nothing below is feasible), :data:`BATCH` kinematically feasible points a vectorised call.
Every verdict is kept until T, H, H0, beta, the support model or the setpoint rate change.

Why not the whole grid at once: one call of the rule on the 199 points of 0.01-1 m costs
3 s of CPU with the ``trunk`` model, which the trajectory publisher's executor spent inside the
callback of the first /cmd_vel of a gait: no setpoints for 3 s on an idle machine, and for
longer than a test's 20 s on a busy one. A command now costs one batch where the wanted step
length is feasible (about 0.1 s, once per speed and gait), and a speed far beyond reach
about 1 s, once per gait.
"""
from __future__ import annotations

from typing import Dict, Optional, Tuple

import numpy as np

from ..model.prediction.energy import predict_energy
from ..model.description.params import Gait, RobotParameters
from ..model.equations.limits import feasibility
from ..model.equations.support import step_length_for

GRID_STEP = 0.005   # m
BATCH = 8           # grid points judged in one vectorised call


class StepLengthForSpeed:
    """The largest feasible step length that does not exceed a commanded speed."""

    def __init__(self, robot: RobotParameters, lo: float, hi: float) -> None:
        self.robot = robot
        # the grid's values as people write them (0.2, not 0.19999999999999998: the step
        # length the publisher logs and `ros2 param get` shows)
        self.grid = np.round(np.arange(lo, hi + 1e-12, GRID_STEP), 9)
        self._key: Optional[Tuple] = None
        self._gait: Optional[Gait] = None
        self._verdict: Dict[int, bool] = {}   # grid index -> feasible, for the current key
        self.rebuilds = 0                      # keys seen (gaits whose verdicts were started)
        self.judged = 0                        # grid points judged so far

    def _update(self, gait: Gait, support_model: str, rate: Optional[float]) -> None:
        key = (float(gait.gait_cycle), float(gait.step_height), float(gait.standing_height),
               float(gait.duty_cycle), support_model, rate)
        if key == self._key:
            return
        self._key, self._gait, self._verdict = key, gait, {}
        self.rebuilds += 1
        kinematic, _ = feasibility(self.robot, gait.replace(step_length=self.grid), rate=rate,
                                   support_model=support_model)
        for i in np.flatnonzero(~np.asarray(kinematic, dtype=bool)):
            self._verdict[int(i)] = False             # no integration can make it feasible

    def _feasible(self, indices) -> np.ndarray:
        """The verdicts of grid points ``indices``, judging the unknown ones in one call."""
        todo = [i for i in indices if i not in self._verdict]
        if todo:
            _, _, _, _, support_model, rate = self._key
            grid = self._gait.replace(step_length=self.grid[todo])
            pred = predict_energy(self.robot, grid, support_model, check=False, rate=rate)
            for i, ok in zip(todo, np.atleast_1d(pred.extras["feasible"])):
                self._verdict[i] = bool(ok)
            self.judged += len(todo)
        return np.array([self._verdict[i] for i in indices], dtype=bool)

    def _first(self, order) -> Optional[int]:
        """The first feasible grid index of ``order``: known verdicts are read, unknown ones
        judged :data:`BATCH` at a time (the kinematically infeasible ones are known already)."""
        pending: list = []

        def judge() -> Optional[int]:
            ok = self._feasible(pending)
            found = pending[int(np.argmax(ok))] if ok.any() else None
            pending.clear()
            return found

        for i in order:
            known = self._verdict.get(i)
            if known is None:
                pending.append(i)
                if len(pending) == BATCH and (found := judge()) is not None:
                    return found
            elif known:                      # the points before it in the order come first
                found = judge() if pending else None
                return found if found is not None else i
        return judge() if pending else None

    def step_length(self, speed: float, gait: Gait, support_model: str,
                    rate: Optional[float] = None) -> Optional[float]:
        """The step length for ``speed`` (m/s) with the other parameters of ``gait``; None when
        no step length of the grid is feasible."""
        self._update(gait, support_model, rate)
        wanted = float(step_length_for(self.robot, support_model, speed, gait.gait_cycle,
                                       gait.duty_cycle, gait.standing_height))
        top = int(np.searchsorted(self.grid, wanted + 1e-12, side="right"))   # grid <= wanted
        below = self._first(list(range(top - 1, -1, -1)))
        if below is None:
            below = self._first(list(range(top, self.grid.size)))
        return None if below is None else float(self.grid[below])
