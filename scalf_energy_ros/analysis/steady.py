"""The steady walk of one gait: its whole cycles after the start-up ones.

A robot that starts from standing, or from another gait, takes a few cycles to reach the gait's
own speed and rhythm, and pays more in them: on the twin the first whole cycle of β 0.55,
T 0.8 s at 1 m/s cost 1.49 times the model's steady prediction, the eleventh 1.00 times
(docs/model.md, "The steady walk"). The model predicts the steady walk, so a measurement set
against it leaves the first ``SETTLE_CYCLES`` whole cycles out: the rule the energy seekers use
after each gait change (``seek.evaluation.EvaluationRule.settle_cycles``, stated here once).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Optional, Sequence

SETTLE_CYCLES = 3     # whole cycles of start-up, left out of a steady measurement


@dataclass(frozen=True)
class SteadyWalk:
    """Energy, distance and time of the whole cycles after the settling ones."""

    cycles: int                  # whole cycles measured
    settle_cycles: int           # whole cycles left out before them
    energy: float                # J, the robot's joints
    supply_energy: float         # J, what the pump paid (NaN where a cycle lacks it)
    distance: float              # m
    duration: float              # s

    @property
    def energy_cost(self) -> float:
        """J/m at the joints (Eq. 37 over the measured cycles)."""
        return self.energy / self.distance if self.distance > 0 else math.nan

    @property
    def supply_energy_cost(self) -> float:
        """J/m at the pump over the same cycles."""
        return self.supply_energy / self.distance if self.distance > 0 else math.nan

    @property
    def velocity(self) -> float:
        """m/s over the measured cycles."""
        return self.distance / self.duration if self.duration > 0 else math.nan


def steady_walk(cycles: Sequence[Mapping], settle: int = SETTLE_CYCLES) -> Optional[SteadyWalk]:
    """The steady walk of the analysis' whole-cycle rows (``BagResult.cycles``: their
    ``total_energy_j``, ``supply_energy_j``, ``distance_m``, ``start`` and ``end``); None where
    the bag has no whole cycle after the first ``settle``."""
    kept = list(cycles)[int(settle):]
    if not kept:
        return None

    def total(key):
        values = [c.get(key) for c in kept]
        return math.nan if any(v is None for v in values) else float(sum(values))

    return SteadyWalk(cycles=len(kept), settle_cycles=int(settle),
                      energy=total("total_energy_j"), supply_energy=total("supply_energy_j"),
                      distance=total("distance_m"),
                      duration=float(sum(c["end"] - c["start"] for c in kept)))
