"""Parameter sweeps (Sec. 5.2): one vectorised model call over a 1-D or 2-D grid of gaits."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence

import numpy as np

from ..model.prediction.energy import EnergyPrediction, predict_energy
from ..model.errors import InvalidParameterError
from ..model.description.params import (GAIT_PARAMETER_NAMES, Gait, RobotParameters,
                                        validate_velocity)
from ..model.equations.support import step_length_for


@dataclass
class Sweep:
    """A grid of gaits and the model's energies over it (axes in ``params`` order)."""

    params: List[str]
    values: List[np.ndarray]
    prediction: EnergyPrediction
    velocity: Optional[float] = None      # held: S follows each gait's T and beta

    def gait_at(self, idx) -> Gait:
        """The gait of one grid point (``idx`` an index of the grid's shape)."""
        shape = self.feasible.shape
        return Gait(*(float(np.broadcast_to(v, shape)[idx])
                      for v in self.prediction.gait.as_dict().values()))

    @property
    def feasible(self) -> np.ndarray:
        """Bool grid: reachable and inside the cylinder stroke."""
        return self.prediction.extras["feasible"]

    @property
    def reason(self) -> np.ndarray:
        """Why a gait is infeasible ("" when feasible)."""
        return self.prediction.extras["reason"]

    def rows(self) -> List[dict]:
        """One dict per grid point (infeasible ones included and marked)."""
        p = self.prediction
        out = []
        for idx in np.ndindex(*self.feasible.shape):
            row = {name: float(self.values[k][idx[k]]) for k, name in enumerate(self.params)}
            if self.velocity is not None:        # the step length the speed asked for
                row["step_length"] = self.gait_at(idx).step_length
            ok = bool(self.feasible[idx])
            row.update({
                "feasible": ok, "reason": str(self.reason[idx]),
                "stance_energy_j": float(p.stance_energy[idx]) if ok else None,
                "swing_energy_j": float(p.swing_energy[idx]) if ok else None,
                "total_energy_j": float(p.total_energy[idx]) if ok else None,
                "energy_cost_j_per_m": float(p.energy_cost[idx]) if ok else None,
                "mean_power_w": float(p.mean_power[idx]) if ok else None,
                "velocity_m_s": float(np.broadcast_to(p.velocity, self.feasible.shape)[idx]),
            })
            if p.supply is not None:
                sup = p.supply
                row.update({
                    "supply_mode": sup.supply_mode,
                    "supply_energy_j": float(sup.supply_energy[idx]) if ok else None,
                    "supply_energy_cost_j_per_m": float(sup.energy_cost[idx]) if ok else None,
                    "valve_loss_j": float(sup.valve_loss[idx]) if ok else None,
                    "leakage_energy_j": float(sup.leakage_energy[idx]) if ok else None,
                    "hydraulic_efficiency": float(sup.hydraulic_efficiency[idx]) if ok else None,
                })
            out.append(row)
        return out


MAX_VALUES = 100_000      # values of one swept parameter


def parse_values(values: str | None, span: str | None, name: str) -> np.ndarray:
    """``a,b,c`` or ``start:stop:step`` (stop included when it falls on the grid)."""
    if (values is None) == (span is None):
        raise InvalidParameterError(name, values or span, "give either --values or --range")
    try:
        if values is not None:
            arr = np.array([float(v) for v in values.split(",") if v.strip()])
        else:
            start, stop, step = (float(v) for v in span.split(":"))
            _require_finite(name, span, [start, stop, step],
                            "start, stop and step must be finite numbers")
            if not step > 0 or stop < start:
                raise ValueError
            n = int(np.floor((stop - start) / step * (1 + 1e-12) + 1e-9)) + 1
            if n > MAX_VALUES:
                raise OverflowError(n)
            # start + i step, rounded to 12 significant digits: the grid the user asked for
            # (0.6, not the 0.6000000000000004 that summing steps gives)
            arr = np.array([float(f"{start + i * step:.12g}") for i in range(n)])
            arr = arr[arr <= stop + 1e-9 * max(1.0, abs(stop))]
    except OverflowError as exc:
        raise InvalidParameterError(name, span, f"gives {exc.args[0]:,} values, more than "
                                    f"{MAX_VALUES:,}: use a larger step") from None
    except ValueError:
        raise InvalidParameterError(name, values or span,
                                    "values must be numbers 'a,b,c' or a range 'start:stop:step' "
                                    "with step > 0") from None
    if arr.size == 0:
        raise InvalidParameterError(name, values or span, "needs at least one value")
    _require_finite(name, values or span, arr, "every value must be a finite number")
    return arr


def _require_finite(name: str, text: str, values, rule: str) -> None:
    """Raise, naming the first values that are not finite numbers (NaN, inf)."""
    values = np.asarray(values, dtype=float)
    bad = values[~np.isfinite(values)]
    if bad.size:
        raise InvalidParameterError(name, text, f"{rule} "
                                    f"({', '.join(repr(float(v)) for v in bad[:3])} is not)")


def sweep(robot: RobotParameters, base: Gait, grid: Dict[str, Sequence[float]],
          support_model: str = "paper", *, samples_per_cycle: int = 400,
          progress=None, supply: bool = True, velocity: Optional[float] = None) -> Sweep:
    """Energies over the grid (one or two parameters), infeasible gaits marked, never dropped;
    with ``supply`` the pump's side too (robot.hydraulics). With ``velocity`` the speed is
    held: each gait's S is the support model's velocity law solved for it (S = v beta T for
    ``trunk`` and ``physical``, v T / 2 for ``paper``), so the grid compares gaits at one speed.

    Raises:
        InvalidParameterError: unknown parameter, more than two, or a value out of its range;
            ``velocity`` with step_length swept.
    """
    params = list(grid)
    if not 1 <= len(params) <= 2:
        raise InvalidParameterError("--param", params, "give one or two parameters")
    for name in params:
        if name not in GAIT_PARAMETER_NAMES:
            raise InvalidParameterError("--param", name, f"must be one of {GAIT_PARAMETER_NAMES}")
    if len(set(params)) != len(params):
        raise InvalidParameterError("--param", params, "the two parameters must differ")
    values = [np.asarray(grid[n], dtype=float) for n in params]
    changes = {}
    for k, name in enumerate(params):
        shape = [1] * len(params)
        shape[k] = values[k].size
        changes[name] = values[k].reshape(shape)
    gaits = base.replace(**changes)
    if velocity is not None:
        if "step_length" in params:
            raise InvalidParameterError("--param", "step_length", "is set by --velocity: the "
                                        "speed fixes S for each gait's T and beta")
        validate_velocity(velocity, "--velocity")
        gaits = gaits.replace(step_length=step_length_for(
            robot, support_model, velocity, gaits.gait_cycle, gaits.duty_cycle,
            gaits.standing_height))
    pred = predict_energy(robot, gaits, support_model, samples_per_cycle=samples_per_cycle,
                          check=False, progress=progress,
                          supply=bool(supply))
    return Sweep(params, values, pred, None if velocity is None else float(velocity))
