"""What a finished bag analysis reports, piece by piece: the summary, the legs and joints, the
whole cycles and the model's prediction for the gait found. Each takes the monitor's own
bookkeeping (:class:`..monitor.monitor.EnergyAccumulator`), so the numbers are the live
monitor's by construction; the keys are those of ``monitor/fields.py``."""
from __future__ import annotations

import math
from typing import Dict, List, Optional, Tuple

from ..model.prediction.feasibility import judged
from ..model.description.params import RobotParameters
from ..monitor.monitor import EnergyAccumulator
from .supply_report import cycle_supply_keys


def _per(value: float, duration: float, empty: float = float("nan")) -> float:
    return value / duration if duration > 0 else empty


def summary(robot: RobotParameters, acc: EnergyAccumulator, counts: Dict[str, int],
            rejections: Dict[str, int], unknown_names, silent_names) -> dict:
    """The summary's energy, distance, cost and sample counts (the supply side is added by
    :func:`.supply_report.fill_supply`)."""
    duration = acc.integrated_time
    distance, source = acc.distance()
    energy = acc.energy
    cycles = list(acc.cycles)
    whole_e = sum(c.total_energy for c in cycles)
    whole_d = sum(c.distance for c in cycles)
    cost_all = whole_e / whole_d if cycles and whole_d > 0 else float("nan")
    return {
        "samples_used": counts["samples_used"],
        "samples_rejected": int(sum(rejections.values())),
        "rejections": dict(sorted(rejections.items())),
        "unknown_actuator_names": unknown_names.sorted(),
        "unknown_actuator_names_not_remembered": unknown_names.not_remembered,
        "silent_actuator_names": silent_names.sorted(),
        "gaps": counts["gaps"],
        "clock_jumps": counts["clock_jumps"],
        "first_time": acc.first_time, "last_time": acc.last_time,
        "integrated_time_s": duration,
        "energy_j": energy,
        "distance_m": distance, "distance_source": source,
        "mean_power_w": _per(energy, duration),
        "whole_cycles": len(cycles),
        "cycles_without_odometry": acc.cycles_without_odometry,
        "energy_cost_j_per_m": cost_all,
        "energy_cost_last_cycles_j_per_m": acc.energy_cost_recent() or float("nan"),
        "energy_cost_since_start_j_per_m": energy / distance if distance > 0 else float("nan"),
        "cost_of_transport": cost_all / robot.weight if math.isfinite(cost_all) else float("nan"),
        "stance_energy_j": acc.stance_energy, "swing_energy_j": acc.swing_energy,
        "unknown_phase_energy_j": acc.unknown_phase_energy,
    }


def legs_and_joints(robot: RobotParameters, acc: EnergyAccumulator, joint_mech, joint_fric
                    ) -> Tuple[dict, dict]:
    """Energy and mean power per leg, and per joint (mechanical and friction)."""
    duration = acc.integrated_time
    cycles = list(acc.cycles)
    leg_e = acc.energy_actuator.sum(-1)
    legs, joints = {}, {}
    for i, leg in enumerate(robot.leg_names):
        whole = sum(c.leg_energy[i] for c in cycles) if cycles else 0.0
        legs[leg] = {"energy_j": float(leg_e[i]),
                     "mean_power_w": _per(float(leg_e[i]), duration, 0.0),
                     "whole_cycle_energy_j": float(whole)}
        for j, joint in enumerate(robot.joint_names):
            e_m, e_f = float(joint_mech[i, j]), float(joint_fric[i, j])
            joints[f"{leg}_{joint}"] = {"mechanical_energy_j": e_m, "friction_energy_j": e_f,
                                        "energy_j": e_m + e_f,
                                        "mean_power_w": _per(e_m + e_f, duration, 0.0)}
    return legs, joints


def cycles(robot: RobotParameters, acc: EnergyAccumulator) -> List[dict]:
    """Every whole cycle: its span, energy by phase, distance, cost and legs, and its supply."""
    out = []
    for c in acc.cycles:
        cost = c.total_energy / c.distance if c.distance > 0 else float("nan")
        out.append({"start": c.start, "end": c.end,
                    "stance_energy_j": c.stance_energy, "swing_energy_j": c.swing_energy,
                    "total_energy_j": c.total_energy, "distance_m": c.distance,
                    "energy_cost_j_per_m": cost, "cost_of_transport": cost / robot.weight,
                    "samples": c.samples, "distance_source": c.distance_source,
                    "legs": {leg: float(c.leg_energy[i]) for i, leg in enumerate(robot.leg_names)},
                    **cycle_supply_keys(robot, acc, c)})
    return out


def prediction(robot: RobotParameters, acc: EnergyAccumulator, measured_cost: float
               ) -> Tuple[dict, Optional[object]]:
    """The model for the gait in force at the last sample (its support model): the report's
    ``prediction`` and the supply side's prediction (None without a gait)."""
    sched = acc.schedule
    if sched is None or acc.last_time is None:
        return {}, None
    seg = sched.segment_at(acc.last_time)
    # the integration that judged the gait as it came, for both sides (supply_report.py
    # takes the supply's)
    pred = judged(robot, seg.gait, seg.support_model, supply=True)
    d = pred.as_dict()
    out = {
        "support_model": seg.support_model,
        "energy_cost_j_per_m": d["energy_cost_j_per_m"],
        "robot_energy_per_cycle_j": d["total_energy_j"],
        "sum_of_legs_energy_per_cycle_j": float(pred.leg_energy.sum()),
        "stance_energy_per_cycle_j": float(pred.leg_stance_energy.sum()),
        "swing_energy_per_cycle_j": float(pred.leg_swing_energy.sum()),
        "mean_power_w": d["mean_power_w"],
        "velocity_m_s": d["velocity_m_s"],
        "legs": {leg: float(pred.leg_energy[i]) for i, leg in enumerate(robot.leg_names)},
    }
    if math.isfinite(measured_cost):
        out["measured_over_predicted"] = measured_cost / d["energy_cost_j_per_m"]
    return out, pred.supply
