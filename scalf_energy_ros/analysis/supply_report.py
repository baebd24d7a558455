"""The supply side of a bag's report: what the pump paid for the same samples as ``energy_j``.

Keys (summary, per leg, per cycle): ``supply_energy_j``, ``supply_energy_cost_j_per_m``,
``valve_loss_j``, ``leakage_energy_j``, ``hydraulic_efficiency``; the summary adds the pump's
``relief_loss_j`` and ``shaft_energy_j``, the load's work both ways (``load_work_j``,
``braking_work_j``), the return line's share and ``samples_beyond_supply``. The report's
``hydraulics`` object holds the parameters that were used. The summary's supply energy is the
pump's output; a leg's is the oil its cylinders drew (the legs add up to the summary less the
relief loss of ``fixed_displacement``). A JointState bag (an electric robot) has no supply:
its keys are null.
"""
from __future__ import annotations

import math

from ..model.description.params import RobotParameters

NAN = float("nan")


def hydraulics_object(robot: RobotParameters) -> dict:
    """The ``hydraulics`` object of the report: the parameters used, by actuator name."""
    h = robot.hydraulics
    areas, rods, leaks = h.piston_area, h.rod_side_area, h.leakage_flow
    return {"supply_mode": h.supply_mode, "supply_pressure_pa": h.supply_pressure,
            "return_pressure_pa": h.return_pressure, "pump_efficiency": h.pump_efficiency,
            "pump_flow_m3_s": h.pump_flow if h.supply_mode == "fixed_displacement" else None,
            "load_sensing_margin_pa": (h.load_sensing_margin
                                       if h.supply_mode == "load_sensing" else None),
            "load_sensing_min_pressure_pa": (h.load_sensing_min_pressure
                                             if h.supply_mode == "load_sensing" else None),
            "push_force_limit_n": dict(zip(robot.actuator_suffixes,
                                           map(float, robot.push_force_limit))),
            "pull_force_limit_n": dict(zip(robot.actuator_suffixes,
                                           map(float, robot.pull_force_limit))),
            "actuators": {name: {"piston_area_m2": float(areas[i % 2]),
                                 "rod_side_area_m2": float(rods[i % 2]),
                                 "leakage_flow_m3_s": float(leaks[i % 2])}
                          for i, name in enumerate(robot.actuator_names)}}


def _ratio(a: float, b: float) -> float:
    return a / b if b > 0 else NAN


def cycle_supply_keys(robot: RobotParameters, acc, c) -> dict:
    """The supply keys of one whole cycle (null without cylinders)."""
    if not acc.supply_samples:
        return {k: None for k in ("supply_energy_j", "supply_energy_cost_j_per_m",
                                  "valve_loss_j", "leakage_energy_j", "hydraulic_efficiency",
                                  "samples_beyond_supply")}
    sup = c.supply
    return {"supply_energy_j": c.supply_energy,
            "supply_energy_cost_j_per_m": _ratio(c.supply_energy, c.distance),
            "valve_loss_j": float(sup["valve"].sum()),
            "leakage_energy_j": float(sup["leakage"].sum()),
            "hydraulic_efficiency": _ratio(c.total_energy, c.supply_energy),
            "samples_beyond_supply": c.beyond_supply,
            "legs_supply_energy_j": {leg: float(sup["supply"][i])
                                     for i, leg in enumerate(robot.leg_names)}}


def fill_supply(result, robot: RobotParameters, acc, prediction=None) -> None:
    """Add the supply keys to a filled :class:`.analysis.BagResult`; ``prediction`` is the
    model's :class:`..model.supply_energy.SupplyPrediction` of the gait in force at the end
    (None: no gait known)."""
    result.hydraulics = hydraulics_object(robot)
    s = result.summary
    has = acc.supply_samples > 0
    cycles = list(acc.cycles)
    whole_d = sum(c.distance for c in cycles)
    whole_supply = sum(c.supply_energy for c in cycles)
    pump, act = acc.pump, acc.supply
    s.update({
        "supply_mode": robot.hydraulics.supply_mode,
        "supply_energy_j": pump["pump"] if has else None,
        "supply_energy_cost_j_per_m": (_ratio(whole_supply, whole_d)
                                       if has and cycles else None),
        "valve_loss_j": float(act["valve"].sum()) if has else None,
        "leakage_energy_j": float(act["leakage"].sum()) if has else None,
        "hydraulic_efficiency": _ratio(acc.energy, pump["pump"]) if has else None,
        "relief_loss_j": pump["relief"] if has else None,
        "shaft_energy_j": pump["shaft"] if has else None,
        "load_work_j": float(act["load_positive"].sum()) if has else None,
        "braking_work_j": float(act["braking"].sum()) if has else None,
        "cylinder_friction_j": float(act["friction"].sum()) if has else None,
        "return_line_energy_j": float(act["return"].sum()) if has else None,
        "samples_beyond_supply": acc.beyond_supply_samples if has else None,
    })
    for i, leg in enumerate(robot.leg_names):
        row = result.legs[leg]
        leg_supply = float(act["supply"][i].sum())
        leg_whole = sum(float(c.supply["supply"][i]) for c in cycles) if cycles else 0.0
        row.update({
            "supply_energy_j": leg_supply if has else None,
            "supply_energy_cost_j_per_m": _ratio(leg_whole, whole_d) if has and cycles else None,
            "valve_loss_j": float(act["valve"][i].sum()) if has else None,
            "leakage_energy_j": float(act["leakage"][i].sum()) if has else None,
            "hydraulic_efficiency": _ratio(row["energy_j"], leg_supply) if has else None})
    if has and prediction is not None and result.prediction:
        pred = prediction
        p = result.prediction
        p["supply_energy_cost_j_per_m"] = float(pred.energy_cost)
        p["supply_energy_per_cycle_j"] = float(pred.supply_energy)
        p["hydraulic_efficiency"] = float(pred.hydraulic_efficiency)
        measured = s["supply_energy_cost_j_per_m"]
        if measured is not None and math.isfinite(measured):
            p["measured_over_predicted_supply"] = measured / float(pred.energy_cost)
