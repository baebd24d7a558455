"""Reports of bag analyses: JSON, CSV and a Markdown summary (several bags: one table)."""
from __future__ import annotations

import csv
import io
import math
from typing import List

from ..jsontext import clean, dumps
from ..monitor.fields import summary_columns
from .analyze import BagResult
from .steady import SETTLE_CYCLES

# the comparison table: what was read, the summary's table columns (monitor/fields.py), the model
PREDICTION_COLUMNS = ["predicted_energy_cost_j_per_m", "measured_over_predicted",
                      "predicted_supply_energy_cost_j_per_m"]
SUMMARY_COLUMNS = (["bag", "storage", "topic"] + list(summary_columns()) + PREDICTION_COLUMNS
                   + ["problems"])
CYCLE_COLUMNS = ["bag", "cycle", "start", "end", "stance_energy_j", "swing_energy_j",
                 "total_energy_j", "distance_m", "energy_cost_j_per_m", "cost_of_transport",
                 "supply_energy_j", "supply_energy_cost_j_per_m", "valve_loss_j",
                 "leakage_energy_j", "hydraulic_efficiency", "samples_beyond_supply"]


def as_dict(r: BagResult) -> dict:
    """One bag's report (JSON-ready: NaN becomes null)."""
    return clean({"bag": r.path, "storage": r.storage, "topic": r.topic,
                   "problems": [p.problem for p in r.problems],
                   "errors": [p.problem for p in r.problems if p.fatal],
                   "complete": r.complete, "gait": r.gait,
                   "summary": r.summary, "legs": r.legs, "joints": r.joints,
                   "phases": r.phases, "cycles": r.cycles, "gaits": r.gaits,
                   "prediction": r.prediction, "hydraulics": r.hydraulics,
                   "monitor_published": r.monitor})


def summary_row(r: BagResult) -> dict:
    """The comparison-table row of one bag."""
    s = r.summary
    return {"bag": r.path, "storage": r.storage, "topic": r.topic,
            **{k: s.get(k) for k in summary_columns()},
            "predicted_energy_cost_j_per_m": r.prediction.get("energy_cost_j_per_m"),
            "measured_over_predicted": r.prediction.get("measured_over_predicted"),
            "predicted_supply_energy_cost_j_per_m": r.prediction.get("supply_energy_cost_j_per_m"),
            "problems": "; ".join(p.problem for p in r.problems)}


def to_json(results: List[BagResult]) -> str:
    """One object for one bag, a list for several."""
    data = [as_dict(r) for r in results]
    return dumps(data[0] if len(data) == 1 else data)


def summary_csv(results: List[BagResult]) -> str:
    """The comparison table as CSV, one row per bag."""
    out = io.StringIO()
    w = csv.DictWriter(out, fieldnames=SUMMARY_COLUMNS, extrasaction="ignore")
    w.writeheader()
    for r in results:
        w.writerow(_fmt_row(summary_row(r)))
    return out.getvalue()


def cycles_csv(results: List[BagResult]) -> str:
    """Every whole cycle of every bag."""
    out = io.StringIO()
    w = csv.DictWriter(out, fieldnames=CYCLE_COLUMNS, extrasaction="ignore")
    w.writeheader()
    for r in results:
        for i, c in enumerate(r.cycles):
            w.writerow(_fmt_row({"bag": r.path, "cycle": i, **c}))
    return out.getvalue()


def _fmt_row(row: dict) -> dict:
    return {k: ("" if v is None or (isinstance(v, float) and not math.isfinite(v)) else
                (f"{v:.12g}" if isinstance(v, float) else v)) for k, v in row.items()}


def silent_note(summary: dict) -> str:
    """The report's note on cylinders the description names that samples lacked."""
    missing = summary.get("rejections", {}).get("missing actuator", 0)
    return (f"silent cylinders {', '.join(summary['silent_actuator_names'])}: named in the robot "
            f"description but absent from {missing} sample(s), which were rejected whole (a "
            "silent cylinder is never counted as 0 J)")


def _f(v, fmt="{:.2f}") -> str:
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else fmt.format(v)


def markdown(results: List[BagResult], figures: dict) -> str:
    """Markdown summary: the comparison table, then per bag legs, joints, phases, cycles."""
    lines = ["# Bag analysis (scalf-energy analyze)", "",
             "| bag | samples | rejected | gaps | energy J | distance m | mean power W | "
             "cycles | E_cost J/m | model J/m | measured/model | CoT |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        s, p = r.summary, r.prediction
        lines.append(f"| {r.path} | {s.get('samples_used', 0)} | {s.get('samples_rejected', 0)} | "
                     f"{s.get('gaps', 0)} | {_f(s.get('energy_j'), '{:.1f}')} | "
                     f"{_f(s.get('distance_m'))} ({s.get('distance_source', '-')}) | "
                     f"{_f(s.get('mean_power_w'), '{:.1f}')} | {s.get('whole_cycles', 0)} | "
                     f"{_f(s.get('energy_cost_j_per_m'))} | {_f(p.get('energy_cost_j_per_m'))} | "
                     f"{_f(p.get('measured_over_predicted'), '{:.3f}')} | "
                     f"{_f(s.get('cost_of_transport'), '{:.3f}')} |")
    for r in results:
        lines += ["", f"## {r.path}", ""]
        if r.problems:
            lines += ["Problems:", ""] + [f"- {p.problem}" for p in r.problems] + [""]
        if r.summary.get("silent_actuator_names"):
            lines += [f"Note: {silent_note(r.summary)}", ""]
        if r.gait:
            g = r.gait
            lines.append(f"Gait found in the bag: S={g['step_length']:g} m, T={g['gait_cycle']:g} "
                         f"s, H={g['step_height']:g} m, H0={g['standing_height']:g} m, "
                         f"beta={g['duty_cycle']:g}, support model `{g['support_model']}`.")
            lines.append("")
        if r.monitor:
            lines.append(f"The live monitor published {r.monitor['count']} estimates; the last: "
                         f"energy {_f(r.monitor['energy'], '{:.1f}')} J, energy cost "
                         f"{_f(r.monitor['energy_cost'])} J/m.")
            lines.append("")
        lines += ["| leg | energy J | mean power W | model per cycle J |", "|---|---|---|---|"]
        for leg, v in r.legs.items():
            lines.append(f"| {leg} | {_f(v['energy_j'], '{:.1f}')} | {_f(v['mean_power_w'], '{:.1f}')} | "
                         f"{_f(r.prediction.get('legs', {}).get(leg))} |")
        lines += ["", "| joint | mechanical J | friction J | mean power W |", "|---|---|---|---|"]
        for name, v in r.joints.items():
            lines.append(f"| {name} | {_f(v['mechanical_energy_j'], '{:.1f}')} | "
                         f"{_f(v['friction_energy_j'], '{:.1f}')} | {_f(v['mean_power_w'], '{:.1f}')} |")
        s = r.summary
        if s.get("supply_energy_j") is not None:
            lines += ["", f"At the pump ({s['supply_mode']}): supply "
                      f"{_f(s['supply_energy_j'], '{:.0f}')} J, of which valve throttling "
                      f"{_f(s['valve_loss_j'], '{:.0f}')} J and leakage "
                      f"{_f(s['leakage_energy_j'], '{:.0f}')} J; supply energy cost "
                      f"{_f(s['supply_energy_cost_j_per_m'], '{:.0f}')} J/m (model "
                      f"{_f(r.prediction.get('supply_energy_cost_j_per_m'), '{:.0f}')} J/m); "
                      f"hydraulic efficiency {_f(100 * (s['hydraulic_efficiency'] or math.nan), '{:.1f}')} %; "
                      f"{s['samples_beyond_supply']} sample(s) with a force beyond supply."]
        lines += ["", f"Stance {_f(s.get('stance_energy_j'), '{:.1f}')} J, swing "
                  f"{_f(s.get('swing_energy_j'), '{:.1f}')} J (all samples); model per cycle, "
                  f"the sum of the four legs as measured: stance "
                  f"{_f(r.prediction.get('stance_energy_per_cycle_j'))} J, swing "
                  f"{_f(r.prediction.get('swing_energy_per_cycle_j'))} J (`predict`'s robot "
                  "figures are the paper's 4 x RF, which the `paper` support model puts ~1 % "
                  "above the sum: the hind legs carry less in its lever rule).", ""]
        if len(r.gaits) > 1:
            lines += ["Gaits in the bag (each whole cycle by the gait in force at its start; "
                      f"steady: after its first {SETTLE_CYCLES}):", "",
                      "| from | S m | T s | H m | H0 m | β | cycles | E_cost J/m | speed m/s "
                      "| steady J/m (cycles) | model J/m |",
                      "|---|---|---|---|---|---|---|---|---|---|---|"]
            t0 = r.gaits[0]["begin"]
            for g in r.gaits:
                lines.append(f"| {g['begin'] - t0:.1f} s | {g['step_length']:.3f} | "
                             f"{g['gait_cycle']:.3f} | {g['step_height']:.3f} | "
                             f"{g['standing_height']:.3f} | {g['duty_cycle']:.3f} | "
                             f"{g['whole_cycles']} | {_f(g['energy_cost_j_per_m'])} | "
                             f"{_f(g['velocity_m_s'], '{:.3f}')} | "
                             f"{_f(g['steady_energy_cost_j_per_m'])} ({g['steady_cycles']}) | "
                             f"{_f(g['predicted_energy_cost_j_per_m'])} |")
            lines.append("")
        if r.cycles:
            lines += ["| cycle | stance J | swing J | total J | distance m | E_cost J/m |",
                      "|---|---|---|---|---|---|"]
            shown = r.cycles if len(r.cycles) <= 12 else r.cycles[:6] + r.cycles[-6:]
            for c in shown:
                i = r.cycles.index(c)
                lines.append(f"| {i} | {_f(c['stance_energy_j'])} | {_f(c['swing_energy_j'])} | "
                             f"{_f(c['total_energy_j'])} | {_f(c['distance_m'], '{:.3f}')} | "
                             f"{_f(c['energy_cost_j_per_m'])} |")
        for title, path in figures.get(r.path, {}).items():
            lines += ["", f"![{title}]({path})"]
    return "\n".join(lines) + "\n"
