"""One gait's measurement, judged by one rule offline and live.

After a gait change the robot settles for ``settle_cycles`` whole cycles; the next
``eval_cycles`` whole cycles are the measurement: their energy over their odometry distance
(J/m, the monitor's cost over whole cycles) and their distance over their duration (m/s). The
measurement counts only if every one of them was measured on odometry, without gaps, with few
rejected samples, and if the speed is within ``speed_band`` of the commanded speed.

The ``objective`` says which energy is minimised: ``joint``, the paper's (Eq. 34-37), or
``supply``, what the pump paid for the same cycles (docs/hydraulics.md). Both costs are kept;
the objective's must be measured for the evaluation to count.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import List, Optional, Sequence

from ..analysis.steady import SETTLE_CYCLES

OK = "ok"
OBJECTIVES = ("joint", "supply")


@dataclass(frozen=True)
class EvaluationRule:
    """How a gait is measured (ROS parameters of energy_optimizer, options of ``tune``)."""

    settle_cycles: int = SETTLE_CYCLES       # the steady walk's rule (analysis/steady.py)
    eval_cycles: int = 6
    speed_band: float = 0.05           # |measured / commanded - 1| allowed
    max_rejected_fraction: float = 0.01
    objective: str = "joint"           # of OBJECTIVES: the energy the search minimises

    def __post_init__(self) -> None:
        if self.objective not in OBJECTIVES:
            raise ValueError(f"objective {self.objective!r}: one of {', '.join(OBJECTIVES)}")


@dataclass(frozen=True)
class Cycle:
    """One whole cycle as the monitor (or the bag analysis) measured it."""

    energy: float          # J, robot
    distance: float        # m
    duration: float        # s
    on_odometry: bool = True
    gaps: int = 0
    supply_energy: float = math.nan   # J, what the pump paid (NaN: not measured)


@dataclass
class Evaluation:
    """What one gait cost: the measured cost and speed, and whether it counts."""

    energy_cost: float = math.nan          # J/m over the measured cycles, at the joints
    velocity: float = math.nan             # m/s
    cycles: int = 0
    status: str = OK                       # OK, or why it does not count
    details: dict = field(default_factory=dict)
    supply_energy_cost: float = math.nan   # J/m at the pump over the same cycles
    objective: str = "joint"

    @property
    def valid(self) -> bool:
        return self.status == OK

    @property
    def cost(self) -> float:
        """The cost the search minimises: the objective's, J/m."""
        return self.supply_energy_cost if self.objective == "supply" else self.energy_cost


def judge(cycles: Sequence[Cycle], target_velocity: float, rule: EvaluationRule,
          samples_used: int = 0, samples_rejected: int = 0,
          failure: Optional[str] = None) -> Evaluation:
    """The measurement of the cycles after a gait change (settling cycles included)."""
    if failure:
        return Evaluation(status=failure)
    measured: List[Cycle] = list(cycles)[rule.settle_cycles:rule.settle_cycles + rule.eval_cycles]
    if len(measured) < rule.eval_cycles:
        return Evaluation(cycles=len(measured),
                          status=f"only {len(measured)} of {rule.eval_cycles} cycles measured")
    energy = sum(c.energy for c in measured)
    supply = sum(c.supply_energy for c in measured)          # NaN where one is not measured
    distance = sum(c.distance for c in measured)
    duration = sum(c.duration for c in measured)
    ev = Evaluation(energy_cost=energy / distance if distance > 0 else math.nan,
                    velocity=distance / duration if duration > 0 else math.nan,
                    cycles=len(measured), objective=rule.objective,
                    supply_energy_cost=supply / distance if distance > 0 else math.nan)
    total = samples_used + samples_rejected
    if not all(c.on_odometry for c in measured):
        ev.status = "a measured cycle had no odometry"
    elif any(c.gaps for c in measured):
        ev.status = "a measured cycle had a gap"
    elif total and samples_rejected / total > rule.max_rejected_fraction:
        ev.status = f"{samples_rejected} of {total} samples rejected"
    elif not (distance > 0 and math.isfinite(ev.energy_cost)):
        ev.status = "no distance travelled"
    elif not math.isfinite(ev.cost):
        ev.status = "the pump's energy was not measured (the supply objective needs it)"
    elif abs(ev.velocity / target_velocity - 1.0) > rule.speed_band:
        ev.status = (f"speed {ev.velocity:.3f} m/s outside {target_velocity:g} m/s "
                     f"± {100 * rule.speed_band:g} %")
    return ev
