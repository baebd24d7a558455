"""Reproduce the paper's Tables 5-8, the beta = 0.4 case and the Sec. 5.1 simulation."""
from __future__ import annotations

from dataclasses import dataclass
from typing import List, Optional

import numpy as np

from ..model.prediction.energy import predict_energy
from ..model.description.params import Gait, RobotParameters
from ..model.sensing.sensors import process_batch, simulate_sensors
from . import paper_data

REPRODUCE_SAMPLES = 4000

# Sec. 5.2: the direction E_cost moves in as the table's parameter grows.
TRENDS = {"Table 5": "rises", "Table 6": "falls", "Table 7": "falls", "Table 8": "min at 0.4"}


@dataclass(frozen=True)
class Row:
    """One compared number."""

    table: str
    parameter: str
    value: float
    paper: float
    ours: float
    trend: str = ""
    trend_ok: Optional[bool] = None

    @property
    def error_pct(self) -> float:
        """(ours - paper) / paper, %."""
        return 100.0 * (self.ours - self.paper) / self.paper

    def as_dict(self) -> dict:
        """JSON form: table, parameter, value, paper, ours, error_pct (+ trend verdict)."""
        return {"table": self.table, "parameter": self.parameter, "value": self.value,
                "paper": self.paper, "ours": round(self.ours, 4),
                "error_pct": round(self.error_pct, 4), "trend": self.trend,
                "trend_ok": self.trend_ok}


def _trend_ok(trend: str, values, ours) -> bool:
    ours = np.asarray(ours)
    if trend == "rises":
        return bool(np.all(np.diff(ours) > 0))
    if trend == "falls":
        return bool(np.all(np.diff(ours) < 0))
    best = float(values[int(np.argmin(ours))])
    return abs(best - float(trend.split()[-1])) < 1e-9


def table_rows(robot: RobotParameters, gait: Gait, support_model: str = "paper",
               samples: int = REPRODUCE_SAMPLES) -> List[Row]:
    """Tables 5-8: one vectorised model call per table."""
    rows: List[Row] = []
    for table, (name, values, published) in paper_data.TABLES.items():
        sweep = gait.replace(**{name: np.asarray(values, dtype=float)})
        ours = predict_energy(robot, sweep, support_model, samples_per_cycle=samples).energy_cost
        trend = TRENDS[table]
        ok = _trend_ok(trend, values, ours)
        rows += [Row(table, name, float(v), float(p), float(o), trend, ok)
                 for v, p, o in zip(values, published, ours)]
    return rows


def beta04_rows(robot: RobotParameters, gait: Gait, samples: int = REPRODUCE_SAMPLES
                ) -> List[Row]:
    """Sec. 5.3: stance, swing, total energy and E_cost of the beta = 0.4 gait."""
    pred = predict_energy(robot, gait.replace(duty_cycle=0.4), "paper", samples_per_cycle=samples)
    ours = pred.as_dict()
    return [Row("Sec. 5.3 (beta=0.4)", key, 0.4, ref, ours[key])
            for key, ref in paper_data.BETA_04.items()]


def sec51_rows(robot: RobotParameters, gait: Gait, samples: int = REPRODUCE_SAMPLES
               ) -> List[Row]:
    """Sec. 5.1: the reference (RF) leg over five cycles; model and the sensor path at 80 Hz."""
    ref = paper_data.SEC51
    cycles = ref["cycles"]
    pred = predict_energy(robot, gait, "paper", samples_per_cycle=samples)
    rf = pred.leg(robot.reference_leg)
    energy = cycles * float(pred.leg_energy[rf])
    rows = [Row("Sec. 5.1", "rf_energy_5_cycles_j", cycles, ref["simulation_energy_j"], energy),
            Row("Sec. 5.1", "rf_mean_power_w", cycles, ref["simulation_mean_power_w"],
                energy / (cycles * gait.gait_cycle))]
    t = np.arange(0.0, cycles * gait.gait_cycle + 1e-12, 1.0 / ref["sensor_rate_hz"])
    length, force, _ = simulate_sensors(robot, gait, t, "paper")
    batch = process_batch(robot, t, length, force)
    sensed = float(batch.energy_steps[:, rf].sum())
    rows += [Row("Sec. 5.1 (80 Hz sensor path vs experiment)", "rf_energy_5_cycles_j", cycles,
                 ref["experiment_energy_j"], sensed),
             Row("Sec. 5.1 (80 Hz sensor path vs experiment)", "rf_mean_power_w", cycles,
                 ref["experiment_mean_power_w"], sensed / (t[-1] - t[0]))]
    return rows


def reproduce(robot: RobotParameters, gait: Gait, samples: int = REPRODUCE_SAMPLES) -> List[Row]:
    """Every compared number: Tables 5-8, Sec. 5.3 and Sec. 5.1."""
    return table_rows(robot, gait, "paper", samples) + beta04_rows(robot, gait, samples) \
        + sec51_rows(robot, gait, samples)


def table_error_summary(rows: List[Row]) -> dict:
    """Mean and max |error| over the rows of Tables 5-8, %."""
    errs = np.array([abs(r.error_pct) for r in rows if r.table.startswith("Table")])
    return {"mean_abs_error_pct": float(errs.mean()), "max_abs_error_pct": float(errs.max()),
            "n": int(errs.size)}
