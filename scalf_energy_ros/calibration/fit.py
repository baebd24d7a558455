"""The fit: the trunk's mass from the bags' foot forces, and the model checked cycle by cycle.

What the bags identify (docs/calibration.md):

- ``robot.body_mass`` (the trunk with its payload): least squares of a constant on the feet's
  total vertical force, sample by sample over the whole cycles after the start-up
  (:mod:`.carried`): over whole cycles the feet carry the robot's weight exactly. Its
  uncertainty is the spread of the per-cycle estimates over the square root of their number.
- Where the bags have ``scalf/hydraulic_state`` (the chambers' pressures and the supply's flow):
  the seals' viscous and Coulomb friction per direction and the valves' leakage
  (:mod:`.hydraulic`, :mod:`scalf_energy_ros.model.identification.seals`).
- Nothing else that the model has: see :data:`NOT_IDENTIFIED` and what the hydraulic fit says
  it did not identify.

The per-cycle energies are then the check: every whole cycle measured against the model with
the starting and with the calibrated config, at the gait in force over the cycle.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence

import numpy as np

from ..errors import ScalfError
from ..model.description.params import GAIT_PARAMETER_NAMES, Gait, RobotParameters
from ..model.errors import ModelError
from ..model.identification.ground_forces import trunk_mass_from_load
from ..model.prediction.energy import predict_energy
from ..topics import namespace_of
from .hydraulic import HydraulicCalibration

FITTED = "robot.body_mass"
MIN_CYCLES = 3            # whole cycles a bag must give after the skipped ones
MAX_RELATIVE_ERROR = 0.02  # the fit's standard error beyond this share of the value: no fit
AGREE_SIGMAS = 5.0        # a bag's own estimate this many standard errors ...
AGREE_SHARE = 0.03        # ... and this share away from the others': a different robot or load
COVERAGE = 0.9            # a cycle's foot forces must cover this share of its samples

NOT_IDENTIFIED = {
    "support_model": (
        "the support models `paper`, `physical` and `trunk` have no free parameters; what "
        "they miss shows as the per-cycle residuals of the report"),
}


class CalibrationError(ScalfError):
    """Bags that cannot be calibrated together, said in one line."""


@dataclass
class CycleRow:
    """One whole cycle after the start-up: measured, and predicted before and after."""

    bag: str
    start: float
    end: float
    samples: int
    mass_kg: float                    # the trunk's mass its foot forces give
    front_share: float                # the front legs' share of the vertical load
    energy_j: float                   # measured, every actuator (the starting config's friction)
    supply_j: Optional[float]         # measured at the pump (robot.hydraulics)
    gait: Dict[str, float]
    support_model: str
    predicted_start_j: float = math.nan
    predicted_j: float = math.nan     # with the calibrated config
    predicted_supply_j: float = math.nan
    # measured again with the calibrated friction and leakage (NaN: they were not fitted, and
    # the measurement is energy_j): a config measures and predicts with the same seals
    energy_calibrated_j: float = math.nan

    @property
    def measured_calibrated_j(self) -> float:
        """The cycle's energy as the calibrated config measures it."""
        return self.energy_calibrated_j if math.isfinite(self.energy_calibrated_j) \
            else self.energy_j

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass
class BagFit:
    """One bag's part of the fit."""

    path: str
    robot: str                        # the sensor topic's namespace ("" for none)
    whole_cycles: int
    rows: List[CycleRow] = field(default_factory=list)

    @property
    def mass_kg(self) -> float:
        return _weighted_mean(self.rows)[0]

    @property
    def mass_standard_error_kg(self) -> float:
        return _weighted_mean(self.rows)[1]


@dataclass
class Calibration:
    """The result: fitted values, what was not identified, and the check per cycle."""

    start_params: Dict[str, object]
    bags: List[BagFit]
    converged: bool
    value: float                      # the fitted trunk mass, kg (the start's if not converged)
    standard_error: float
    start_value: float
    reason: str = ""                  # why the fit did not converge
    hydraulic: Optional[HydraulicCalibration] = None   # friction and leakage

    @property
    def not_identified(self) -> Dict[str, str]:
        """Each parameter the bags did not identify, and why."""
        out = dict(self.hydraulic.not_identified()) if self.hydraulic is not None else {}
        out.update(NOT_IDENTIFIED)
        return out

    @property
    def rows(self) -> List[CycleRow]:
        return [r for b in self.bags for r in b.rows]

    def robot(self, start: RobotParameters) -> RobotParameters:
        """The calibrated robot (``start`` where the fit did not converge)."""
        if not self.converged:
            return start
        out = dataclasses.replace(start, body_mass=self.value)
        return self.hydraulic.robot(out) if self.hydraulic is not None else out

    @property
    def measures_differently(self) -> bool:
        """Whether the calibrated config measures the bags differently (friction or leakage
        fitted: the monitor's friction and supply terms come from the config)."""
        return self.converged and self.hydraulic is not None and bool(self.hydraulic.params())

    @property
    def params(self) -> Dict[str, object]:
        """The calibrated config's flat parameters."""
        out = dict(self.start_params)
        if self.converged:
            out[FITTED] = round(float(self.value), 3)
            if self.hydraulic is not None:
                out.update(self.hydraulic.params())
        return out

    def as_dict(self) -> dict:
        rows = self.rows
        return {
            "converged": self.converged,
            "reason": self.reason or None,
            "parameters": {FITTED: {
                "start": self.start_value, "fitted": self.value if self.converged else None,
                "standard_error": self.standard_error, "payload_kg":
                    self.value - self.start_value if self.converged else None,
                "unit": "kg", "identified": self.converged,
                "from": "the feet's vertical forces, from the measured joint torques (Eq. 16)",
                "cycles": len(rows), "bags": [b.path for b in self.bags]}},
            "hydraulic": self.hydraulic.as_dict() if self.hydraulic is not None else None,
            "not_identified": self.not_identified,
            "bags": [{"path": b.path, "robot": b.robot, "whole_cycles": b.whole_cycles,
                      "cycles_used": len(b.rows), "mass_kg": b.mass_kg,
                      "mass_standard_error_kg": b.mass_standard_error_kg,
                      **energy_summary(b.rows)} for b in self.bags],
            "energy": energy_summary(rows),
            "gaits": by_gait(rows),
            "cycles": [r.as_dict() for r in rows],
        }


def _weighted_mean(rows: Sequence[CycleRow]):
    """Sample-weighted mean of the per-cycle masses and its standard error (spread / sqrt n)."""
    if not rows:
        return math.nan, math.nan
    m = np.array([r.mass_kg for r in rows])
    w = np.array([r.samples for r in rows], dtype=float)
    mean = float(np.sum(w * m) / np.sum(w))
    if m.size < 2:
        return mean, math.nan
    spread = math.sqrt(float(np.sum(w * (m - mean) ** 2) / np.sum(w)) * m.size / (m.size - 1))
    return mean, spread / math.sqrt(m.size)


def energy_summary(rows: Sequence[CycleRow]) -> dict:
    """Measured against predicted over the rows: sums, and the per-cycle residuals' spread."""
    def ratio(meas, pred):
        got = [(getattr(r, meas), getattr(r, pred)) for r in rows
               if math.isfinite(getattr(r, pred))]
        if not got:
            return None
        measured, predicted = (sum(v) for v in zip(*got))
        return measured / predicted if predicted else None
    out = {"measured_energy_j": float(sum(r.energy_j for r in rows)),
           "measured_energy_calibrated_j": float(sum(r.measured_calibrated_j for r in rows)),
           "measured_over_predicted_start": ratio("energy_j", "predicted_start_j"),
           "measured_over_predicted": ratio("measured_calibrated_j", "predicted_j")}
    res = [r.measured_calibrated_j / r.predicted_j - 1 for r in rows
           if math.isfinite(r.predicted_j) and r.predicted_j]
    out["cycle_residual_rms"] = float(np.sqrt(np.mean(np.square(res)))) if res else None
    return out


def by_gait(rows) -> List[dict]:
    """The rows grouped by gait and support model, in order of first appearance: how many
    cycles, and measured over predicted (sums) before and after."""
    groups: Dict[tuple, list] = {}
    for r in rows:
        groups.setdefault((tuple(r.gait.items()), r.support_model), []).append(r)
    out = []
    for (gait, support), members in groups.items():
        summary = energy_summary(members)
        out.append({**dict(gait), "support_model": support, "cycles": len(members),
                    "measured_over_predicted_start": summary["measured_over_predicted_start"],
                    "measured_over_predicted": summary["measured_over_predicted"]})
    return out


def bag_rows(robot: RobotParameters, result, carried, skip_cycles: int) -> BagFit:
    """A bag's whole cycles after the first ``skip_cycles``, each with its foot-force mass.

    Raises:
        CalibrationError: fewer than :data:`MIN_CYCLES` cycles are left.
    """
    fit = BagFit(path=result.path, robot=namespace_of(result.topic) if result.topic else "",
                 whole_cycles=len(result.cycles))
    schedule = result.acc.schedule if result.acc is not None else None
    front = [i for i, name in enumerate(robot.leg_names) if name in robot.front_legs]
    for c in result.cycles[skip_cycles:]:
        load = carried.of_cycle(c["start"])
        if load is None or load.samples < COVERAGE * max(1, c["samples"]) or schedule is None:
            continue
        seg = schedule.segment_at(c["start"])
        total = float(load.leg_vertical_n.sum())
        fit.rows.append(CycleRow(
            bag=result.path, start=c["start"], end=c["end"], samples=load.samples,
            mass_kg=float(trunk_mass_from_load(robot, load.mean_vertical_force)),
            front_share=float(load.leg_vertical_n[front].sum() / total) if total else math.nan,
            energy_j=float(c["total_energy_j"]), supply_j=c.get("supply_energy_j"),
            gait={n: float(getattr(seg.gait, n)) for n in GAIT_PARAMETER_NAMES},
            support_model=seg.support_model))
    if len(fit.rows) < MIN_CYCLES:
        raise CalibrationError(
            f"{result.path}: {len(fit.rows)} whole cycle(s) after the first {skip_cycles} "
            f"(of {len(result.cycles)}); calibrate needs at least {MIN_CYCLES} a bag: record "
            "longer, or lower --skip-cycles")
    return fit


def check_one_robot(bags: Sequence[BagFit]) -> None:
    """Bags of different robots (namespaces), or whose loads disagree, are refused.

    Raises:
        CalibrationError
    """
    names = sorted({b.robot for b in bags})
    if len(names) > 1:
        where = "; ".join(f"{b.path}: {b.robot or '(no namespace)'}" for b in bags[:4])
        raise CalibrationError(f"the bags are of different robots ({where}): calibrate one "
                               "robot at a time")
    for b in bags:
        others = [r for o in bags if o is not b for r in o.rows]
        if not others:
            continue
        mine, mine_se = b.mass_kg, b.mass_standard_error_kg
        theirs, theirs_se = _weighted_mean(others)
        se = math.hypot(*(v if math.isfinite(v) else 0.0 for v in (mine_se, theirs_se)))
        if abs(mine - theirs) > max(AGREE_SHARE * abs(theirs), AGREE_SIGMAS * se):
            raise CalibrationError(
                f"{b.path}: its feet carry a trunk of {mine:.1f} kg, the other bags' "
                f"{theirs:.1f} kg: a different robot or payload? Calibrate them apart")


def fit(robot: RobotParameters, params: Dict[str, object], bags: List[BagFit],
        hydraulic: Optional[HydraulicCalibration] = None) -> Calibration:
    """Fit the trunk's mass over every bag's cycles (the friction and leakage are fitted by
    :func:`.hydraulic.fit_hydraulics`); predict every cycle before and after."""
    check_one_robot(bags)
    rows = [r for b in bags for r in b.rows]
    value, se = _weighted_mean(rows)
    start = float(robot.body_mass)
    reason = ""
    if not (math.isfinite(value) and value > 0):
        reason = (f"the feet carry a trunk of {value:.1f} kg (the legs alone weigh "
                  f"{robot.legs_mass:.1f} kg): the robot was not standing on its feet")
    elif not math.isfinite(se) or se > MAX_RELATIVE_ERROR * value:
        reason = (f"the per-cycle estimates scatter too widely: {value:.1f} kg +- {se:.1f} "
                  f"(more than {100 * MAX_RELATIVE_ERROR:g} %)")
    cal = Calibration(start_params=dict(params), bags=bags, converged=not reason,
                      value=value if not reason else start, standard_error=se,
                      start_value=start, reason=reason, hydraulic=hydraulic)
    _predict(robot, cal.robot(robot), rows)
    return cal


def remeasure(cal: Calibration, cycles_of_bag) -> None:
    """Each row's energy measured again by the calibrated config: ``cycles_of_bag(i)`` gives
    the whole cycles of bag i's analysis with it (matched to the rows by their start)."""
    for i, b in enumerate(cal.bags):
        again = {float(c["start"]): c for c in cycles_of_bag(i)}
        for r in b.rows:
            c = again.get(float(r.start))
            if c is not None:
                r.energy_calibrated_j = float(c["total_energy_j"])


def _predict(start: RobotParameters, calibrated: RobotParameters, rows: List[CycleRow]) -> None:
    """Each row's predicted energy per cycle (the sum of the legs, as measured), once a gait."""
    cache: Dict[tuple, tuple] = {}
    for r in rows:
        key = (tuple(r.gait.values()), r.support_model)
        if key not in cache:
            cache[key] = (_per_cycle(start, r, supply=False), _per_cycle(calibrated, r))
        (r.predicted_start_j, _), (r.predicted_j, r.predicted_supply_j) = cache[key]


def _per_cycle(robot: RobotParameters, row: CycleRow, supply: bool = True):
    """(joint energy, supply energy) of the row's gait per cycle, J (NaN: infeasible or not
    asked for)."""
    try:
        pred = predict_energy(robot, Gait(**row.gait), row.support_model, supply=supply)
    except ModelError:              # an infeasible gait has no prediction
        return math.nan, math.nan
    return (float(pred.leg_energy.sum(-1)),
            float(pred.supply.supply_energy) if supply else math.nan)
