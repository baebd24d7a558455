"""A sweep the paper could not run: each gait of a grid walked on the MuJoCo twin, its measured
energy cost beside the model's prediction (issue: physics twin, study)."""
from __future__ import annotations

import pathlib
import tempfile
from dataclasses import dataclass
from typing import Callable, Dict, List, Optional, Sequence

import numpy as np

from ..jsontext import clean
from ..model.errors import InvalidParameterError
from ..model.description.params import Gait, RobotParameters
from .sweep import Sweep, sweep

MAX_GAITS = 100          # each gait is a simulation of its own (~1 s of wall time per 10 s)
# the steady walk's columns of a row (physics/report.py: the whole cycles after the start-up)
STEADY_KEYS = ("steady_energy_cost_j_per_m", "steady_velocity_m_s",
               "steady_supply_energy_cost_j_per_m", "steady_cycles")


@dataclass
class PhysicsSweep:
    """The model's sweep and, for each feasible grid point, the twin's measurement."""

    model: Sweep
    measured: List[Optional[dict]]   # ``measure_gait`` summaries in ``np.ndindex`` order
    duration: float
    base: str                        # "rig" or "free"

    @property
    def params(self) -> List[str]:
        return self.model.params

    @property
    def values(self) -> List[np.ndarray]:
        return self.model.values

    def rows(self) -> List[dict]:
        """The model's rows with the measured columns beside them."""
        out = []
        for row, m in zip(self.model.rows(), self.measured):
            predicted = row["energy_cost_j_per_m"]
            cost = None if m is None else m["measured_energy_cost_j_per_m"]
            ok = cost is not None and np.isfinite(cost)
            row.update({
                "measured_energy_cost_j_per_m": float(cost) if ok else None,
                "measured_over_predicted": float(cost / predicted) if ok and predicted else None,
                "measured_velocity_m_s": None if m is None else m["velocity_m_s"],
                "measured_supply_energy_cost_j_per_m":
                    None if m is None else m["measured_supply_energy_cost_j_per_m"],
                # the same walk after its start-up cycles, as the model predicts it
                **{key: None if m is None else clean(m[key]) for key in STEADY_KEYS},
                "steady_over_predicted": None, "steady_over_predicted_supply": None,
                "fell": None if m is None else m["fell"],
                "fall_time_s": None if m is None else m["fall_time_s"],
                "simulated_s": None if m is None else m["simulated_s"],
                "bag": None if m is None else m.get("bag"),
            })
            # against the row's prediction, as measured_over_predicted is
            for key, over, model in (("steady_energy_cost_j_per_m", "steady_over_predicted",
                                      predicted),
                                     ("steady_supply_energy_cost_j_per_m",
                                      "steady_over_predicted_supply",
                                      row.get("supply_energy_cost_j_per_m"))):
                value = row[key]
                row[over] = float(value / model) if value is not None and model else None
            out.append(row)
        return out

    def grid(self, key: str) -> np.ndarray:
        """A column of :meth:`rows` on the grid's shape (NaN where absent)."""
        vals = [r[key] for r in self.rows()]
        return np.array([np.nan if v is None else v for v in vals],
                        dtype=float).reshape(self.model.feasible.shape)


def physics_sweep(robot: RobotParameters, physics, base: Gait, grid: Dict[str, Sequence[float]],
                  support_model: str, duration: float, *, start: float,
                  keep_bags: Optional[pathlib.Path] = None, length_noise: float = 0.0,
                  force_noise: float = 0.0, seed: int = 1, samples_per_cycle: int = 400,
                  progress: Optional[Callable[[int, int, str], None]] = None,
                  velocity: Optional[float] = None, start_cycles: float = 0.0) -> PhysicsSweep:
    """Predict the grid (one vectorised call), then walk each feasible gait on the twin.

    ``keep_bags``: a directory for each gait's bag (``<param>=<value>...``); by default each bag
    lives in a temporary directory only while it is analysed. ``start_cycles``: each walk's
    start ramp (:func:`..physics.offline.run_twin`).

    Raises:
        InvalidParameterError: as :func:`.sweep.sweep`, or more than ``MAX_GAITS`` gaits.
    """
    from ..physics.measure import measure_gait
    total = int(np.prod([np.size(v) for v in grid.values()]))     # before the model's work
    if total > MAX_GAITS:
        raise InvalidParameterError.plain(
            "--measure physics", total,
            f"--measure physics walks every gait of the grid on the twin: at most {MAX_GAITS} "
            f"gaits, and this grid has {total} (make it coarser)")
    model = sweep(robot, base, grid, support_model, samples_per_cycle=samples_per_cycle,
                  velocity=velocity)
    measured: List[Optional[dict]] = []
    for k, idx in enumerate(np.ndindex(*model.feasible.shape)):
        change = {n: float(model.values[a][idx[a]]) for a, n in enumerate(model.params)}
        label = ",".join(f"{n}={v:g}" for n, v in change.items())
        if progress is not None:
            progress(k, total, label)
        if not model.feasible[idx]:
            measured.append(None)
            continue
        gait = model.gait_at(idx)
        with tempfile.TemporaryDirectory(prefix="scalf-sweep-") as tmp:
            bag = (keep_bags / label) if keep_bags is not None else pathlib.Path(tmp) / "bag"
            _, summary = measure_gait(robot, physics, gait, support_model, duration, bag,
                                      start=start, length_noise=length_noise,
                                      force_noise=force_noise, seed=seed,
                                      start_cycles=start_cycles)
        if keep_bags is None:
            summary.pop("bag", None)
        measured.append(summary)
    if progress is not None:
        progress(total, total, "")
    return PhysicsSweep(model, measured, duration, physics.base)
