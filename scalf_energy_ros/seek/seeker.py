"""The energy seeker: which gait to measure next, from what the robot measured so far.

A closed loop around a real measurement (the twin's or the bus's): ``ask`` gives the next
candidate gait, the caller walks it and measures it (:mod:`.evaluation`), ``tell`` hands the
measurement back. The search is optuna's ask/tell interface with its TPE sampler (multivariate,
seeded): it starts from what the package knows, the priors (the configured gait, the model's
optimum), then samples the box and models where the measured cost is low. Only measurements
that count (:func:`.evaluation.judge`) reach the sampler; a fall, a refused or invalid
measurement is a failed trial, never proposed again as it was.

A measurement whose speed missed the band is measured once more with S corrected by the speed
it showed (its own measured/law ratio), which is the closed loop on speed, unless it already
cost 20 % more than the best (then the sampler learns its cost at the speed it had, and it can
never become the best); later candidates start from the ratio of the nearest measured gaits. ``best`` is the cheapest measurement that
counted: what the robot is left on.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple

from ..errors import ScalfError
from ..model.description.params import Gait
from .evaluation import OBJECTIVES, Evaluation
from .space import SearchSpace, nearest_ratio

DEFAULT_BUDGET = 30        # gaits measured at most (tune's --budget, the node's budget)
MAX_PROPOSALS = 200        # infeasible proposals in a row before the search gives up
RETRY_WITHIN = 1.2         # a measurement off the speed band is retried if below 1.2 x the best


class SeekError(ScalfError):
    """The search cannot go on (no feasible candidate, optuna missing)."""


@dataclass
class Trial:
    """One candidate: its searched values, the gait that goes out, and what it measured."""

    number: int
    values: Dict[str, float]
    gait: Gait
    speed_ratio: float
    source: str                       # "config", "model", "search" or "speed retry"
    evaluation: Optional[Evaluation] = None
    predicted_energy_cost: float = math.nan
    predicted_supply_energy_cost: float = math.nan
    _optuna: object = field(default=None, repr=False)

    def row(self) -> dict:
        """The trial as a flat record (trials.csv / trials.json / the state message)."""
        ev = self.evaluation or Evaluation(status="not measured")
        return {"trial": self.number, "source": self.source, **self.gait.as_dict(),
                "speed_ratio": self.speed_ratio,
                "measured_energy_cost_j_per_m": ev.energy_cost,
                "measured_velocity_m_s": ev.velocity, "cycles": ev.cycles,
                "predicted_energy_cost_j_per_m": self.predicted_energy_cost,
                "measured_supply_energy_cost_j_per_m": ev.supply_energy_cost,
                "predicted_supply_energy_cost_j_per_m": self.predicted_supply_energy_cost,
                "status": ev.status, "counts": ev.valid,
                # the rolling hips' share of the walk's joint energy (the free base's balance;
                # 0 on the rig, None where no twin walked it)
                "rolling_hip_share": ev.details.get("rolling_hip_share")}


def _optuna():
    try:
        import optuna
    except ImportError:
        raise SeekError("the energy seeker needs optuna (pip install 'scalf_energy_ros[seek]'; "
                        "'make setup' installs it)") from None
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna


class EnergySeeker:
    """Ask/tell search of the cheapest measured gait in a :class:`SearchSpace`."""

    def __init__(self, space: SearchSpace, budget: int, *, seed: int = 1,
                 priors: Sequence[Tuple[str, Dict[str, float]]] = (),
                 objective: str = "joint") -> None:
        if int(budget) < 1:
            raise SeekError(f"budget {budget}: must be at least 1 evaluation")
        if objective not in OBJECTIVES:
            raise SeekError(f"objective {objective!r}: one of {', '.join(OBJECTIVES)}")
        optuna = _optuna()
        self.space, self.budget, self.objective = space, int(budget), objective
        self._optuna = optuna
        self._dist = {n: optuna.distributions.FloatDistribution(lo, hi)
                      for n, (lo, hi) in space.box().items()}
        startup = max(2, min(10, self.budget // 3))
        self.study = optuna.create_study(direction="minimize", sampler=optuna.samplers.TPESampler(
            seed=int(seed), multivariate=True, n_startup_trials=startup))
        self._sources: List[str] = []
        for name, values in priors:
            clipped = {n: min(max(float(values[n]), lo), hi)
                       for n, (lo, hi) in space.box().items()}
            self.study.enqueue_trial(clipped)
            self._sources.append(name)
        self.trials: List[Trial] = []
        self.refused: List[Tuple[Dict[str, float], str]] = []   # proposals that never went out
        self.evaluations = 0
        self.best: Optional[Trial] = None
        self._ratios: List[Tuple[Dict[str, float], float]] = []
        self._retry: Optional[Trial] = None

    @property
    def done(self) -> bool:
        """The budget of measurements is spent."""
        return self.evaluations >= self.budget

    def ask(self) -> Optional[Trial]:
        """The next gait to measure (None when the budget is spent)."""
        if self.done:
            return None
        if self._retry is not None:
            trial, self._retry = self._retry, None
            return trial
        for _ in range(MAX_PROPOSALS):
            ot = self.study.ask(self._dist)
            values = {n: float(v) for n, v in ot.params.items()}
            source = self._sources.pop(0) if self._sources else "search"
            ratio = nearest_ratio(self.space, values, self._ratios)
            gait = self.space.gait(values, ratio)
            why = self.space.why_not(gait)
            if why is None:
                trial = Trial(len(self.trials), values, gait, ratio, source, _optuna=ot)
                self.trials.append(trial)
                return trial
            self.refused.append((values, why))
            self.study.tell(ot, state=self._optuna.trial.TrialState.FAIL)
        raise SeekError(f"no feasible gait at {self.space.velocity:g} m/s in {MAX_PROPOSALS} "
                        f"proposals (the last: {self.refused[-1][1]})")

    def tell(self, trial: Trial, evaluation: Evaluation) -> None:
        """The measurement of ``trial`` (one evaluation of the budget)."""
        trial.evaluation = evaluation
        self.evaluations += 1
        state = self._optuna.trial.TrialState
        if math.isfinite(evaluation.velocity) and evaluation.velocity > 0:
            law = self.space.law_velocity(trial.gait) * trial.speed_ratio
            self._ratios.append((trial.values, trial.speed_ratio * evaluation.velocity / law))
        if evaluation.valid:
            self.study.tell(trial._optuna, evaluation.cost)
            if self.best is None or evaluation.cost < self.best.evaluation.cost:
                self.best = trial
            return
        if evaluation.status.startswith("speed "):
            promising = (self.best is None
                         or evaluation.cost < RETRY_WITHIN * self.best.evaluation.cost)
            if promising and trial.source != "speed retry" and not self.done:
                ratio = self._ratios[-1][1]
                gait = self.space.gait(trial.values, ratio)
                if self.space.why_not(gait) is None:      # measured once more at the speed
                    retry = Trial(len(self.trials), trial.values, gait, ratio, "speed retry",
                                  _optuna=trial._optuna)
                    self.trials.append(retry)
                    self._retry = retry
                    return
            # the sampler learns from the cost at the speed it had; it never becomes the best
            self.study.tell(trial._optuna, evaluation.cost)
            return
        self.study.tell(trial._optuna, state=state.FAIL)

    def refuse(self, trial: Trial, why: str) -> None:
        """The robot refused ``trial`` (the publisher, a fall before it started): a failed
        evaluation, never proposed again as it was."""
        self.tell(trial, Evaluation(status=f"refused: {why}"))

    def history(self) -> List[dict]:
        """Every trial as a row, in order."""
        return [t.row() for t in self.trials]
