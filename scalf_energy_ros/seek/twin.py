"""Measure a seeker's trial on the MuJoCo twin, in this process, faster than real time.

Each trial walks its gait from standing for the settling and the measured cycles (plus a
margin), is written to a bag and analysed like any bag (``physics.measure.measure_gait``), and
its whole cycles are judged by :func:`.evaluation.judge`: the numbers the live monitor would
publish for the same walk. A fall is a failed evaluation.
"""
from __future__ import annotations

import math
import pathlib
import shutil
from typing import Optional

from ..model.description.params import RobotParameters
from ..physics.params import PhysicsParameters
from .evaluation import Cycle, Evaluation, EvaluationRule, judge
from .seeker import Trial
from .space import SearchSpace

MARGIN_CYCLES = 1.5      # cycles walked past the measured ones (the last one is never whole)


def cycles_of(result_cycles) -> list:
    """The analysis' whole cycles (``BagResult.cycles`` rows) as :class:`Cycle`."""
    return [Cycle(energy=c["total_energy_j"], distance=c["distance_m"],
                  duration=c["end"] - c["start"],
                  on_odometry=c.get("distance_source") == "odometry",
                  supply_energy=_number(c.get("supply_energy_j"))) for c in result_cycles]


def _number(value) -> float:
    return float(value) if value is not None else math.nan


class TwinEvaluator:
    """``evaluate(trial)``: the trial walked on the twin and judged."""

    def __init__(self, robot: RobotParameters, physics: PhysicsParameters, space: SearchSpace,
                 rule: EvaluationRule, bags: pathlib.Path, *, start: float,
                 keep_bags: bool = False, length_noise: float = 0.0,
                 force_noise: float = 0.0, seed: int = 1,
                 twin_robot: Optional[RobotParameters] = None,
                 start_cycles: float = 0.0) -> None:
        self.robot, self.physics, self.space, self.rule = robot, physics, space, rule
        self.twin_robot = twin_robot      # the robot MuJoCo walks, where the config is wrong
        self.bags, self.start, self.keep_bags = pathlib.Path(bags), float(start), keep_bags
        self.noise = dict(length_noise=length_noise, force_noise=force_noise, seed=seed)
        self.start_cycles = start_cycles  # each trial's start ramp (the config's)

    def duration(self, trial: Trial) -> float:
        """Simulated seconds a trial walks."""
        cycles = self.rule.settle_cycles + self.rule.eval_cycles + MARGIN_CYCLES
        return cycles * float(trial.gait.gait_cycle)

    def evaluate(self, trial: Trial, progress=None) -> Evaluation:
        from ..physics.measure import measure_gait
        bag = self.bags / f"trial_{trial.number:03d}"
        if bag.exists():
            shutil.rmtree(bag)
        try:
            run, summary = measure_gait(self.robot, self.physics, trial.gait,
                                        self.space.support_model, self.duration(trial), bag,
                                        start=self.start, progress=progress,
                                        twin_robot=self.twin_robot,
                                        start_cycles=self.start_cycles, **self.noise)
        finally:                      # interrupted mid-trial too: no half-written bag is left
            if not self.keep_bags:
                shutil.rmtree(bag, ignore_errors=True)
        failure: Optional[str] = f"fell: {run.fell}" if run.fell else None
        ev = judge(cycles_of(summary["cycles"]), self.space.velocity, self.rule,
                   samples_used=summary.get("samples_used") or 0,
                   samples_rejected=summary.get("samples_rejected") or 0, failure=failure)
        ev.details = {"bag": str(bag) if self.keep_bags else None,
                      "predicted_energy_cost_j_per_m": summary["predicted_energy_cost_j_per_m"],
                      "simulated_s": summary["simulated_s"], "wall_s": summary["wall_s"],
                      "supply_mode": summary.get("supply_mode"),
                      "rolling_hip_share": summary.get("rolling_hip_share")}
        trial.predicted_energy_cost = summary["predicted_energy_cost_j_per_m"]
        trial.predicted_supply_energy_cost = _number(
            summary.get("predicted_supply_energy_cost_j_per_m"))
        return ev
