"""The energy estimate's fields, declared once: each with its name, ROS type, unit and meaning,
and the key the offline report gives the same quantity.

From this table come:

* ``msg_defs/msg/EnergyEstimate.msg`` (:func:`render_msg`; a test keeps the file equal to it);
* the monitor's output: :meth:`.monitor.EnergyMonitorCore.snapshot` returns exactly these
  fields, and the node copies them in this order;
* the report's summary keys (:data:`SUMMARY`), with their units, and which estimate field each
  one measures offline; the summary of an analysis has exactly these keys (tested), and the
  CSV and Markdown tables take their columns from here (``analysis/report.py``);
* the tables of docs/nodes.md and docs/bags.md
  (``python -m scalf_energy_ros.monitor.fields --write``; a test keeps them equal).

**The naming rule.** A report key is the message field plus its unit: ``energy`` (J) is
``energy_j``, ``energy_cost_since_start`` (J/m) is ``energy_cost_since_start_j_per_m``. Four
report keys are older than the rule and keep their names, because other tools read them; each
says why in :data:`SUMMARY` (``because``).
"""
from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import Dict, Optional, Tuple

UNIT_SUFFIX = {"": "", "J": "_j", "J/m": "_j_per_m", "m": "_m", "W": "_w", "s": "_s"}


@dataclass(frozen=True)
class Field:
    """A field of EnergyEstimate."""

    name: str
    type: str               # the ROS type
    unit: str               # SI; "" for a count, a name or a ratio
    doc: str                # what it is (the .msg comment and the docs)
    section: str = ""       # a comment block opening a group of fields in the .msg


@dataclass(frozen=True)
class SummaryKey:
    """A key of the offline report's ``summary``."""

    key: str
    unit: str
    doc: str
    live: Optional[str] = None   # the EnergyEstimate field of the same quantity
    because: str = ""            # why the key departs from the naming rule (old contracts)
    table: bool = True           # a column of the CSV and Markdown summary tables
    always: bool = True          # False: only in some summaries (then said when)


MSG_TITLE = "Live energy estimate of SCalf from its cylinder sensors (paper Eq. 34-37, 42-44)."

ESTIMATE: Tuple[Field, ...] = (
    Field("leg_name", "string[]", "", "the legs, in the order of the per-leg arrays",
          "Per leg, parallel arrays matched by leg name (\"rf\", \"lf\", \"rh\", \"lh\")."),
    Field("leg_mechanical_power", "float64[]", "W",
          "sum over the leg's joints of |tau * theta_dot|, the latest sample"),
    Field("leg_friction_power", "float64[]", "W",
          "sum over the leg's cylinders of f_f(x_p') * x_p', the latest sample"),
    Field("leg_total_power", "float64[]", "W", "mechanical + friction"),
    Field("leg_energy", "float64[]", "J", "energy of the leg since start"),
    Field("actuator_name", "string[]", "", "the actuators, in the order of the per-actuator "
          "arrays", "Per actuator, parallel arrays matched by actuator name."),
    Field("joint_angle", "float64[]", "rad", "theta (Eq. 42)"),
    Field("joint_velocity", "float64[]", "rad/s", "theta_dot (Eq. 43)"),
    Field("joint_torque", "float64[]", "N m", "tau (Eq. 44)"),
    Field("cylinder_velocity", "float64[]", "m/s", "x_p'"),
    Field("actuator_power", "float64[]", "W", "|tau * theta_dot| + f_f * x_p'"),
    Field("actuator_energy", "float64[]", "J", "energy of each actuator since start"),
    Field("total_power", "float64", "W", "robot, the latest sample"),
    Field("energy", "float64", "J", "robot energy since start (every actuator)"),
    Field("distance", "float64", "m", "body travel since start"),
    Field("distance_source", "string", "", "\"odometry\" or \"gait_velocity\""),
    Field("energy_cost", "float64", "J/m", "over the last `cost_window_cycles` whole gait "
          "cycles (NaN never published: 0 until one whole cycle is seen)"),
    Field("energy_cost_since_start", "float64", "J/m", "energy / distance since start"),
    Field("mean_power", "float64", "W", "since start"),
    Field("cost_of_transport", "float64", "", "energy_cost / (M g)"),
    Field("cycles_completed", "uint32", "", "whole gait cycles integrated"),
    Field("cycles_without_odometry", "uint32", "", "of them, cycles whose odometry never "
          "came (distance from the gait's velocity instead)"),
    Field("cycle_stance_energy", "float64", "J", "last whole cycle, robot"),
    Field("cycle_swing_energy", "float64", "J", "last whole cycle, robot"),
    Field("cycle_total_energy", "float64", "J", "last whole cycle, robot"),
    Field("cycle_start", "float64", "s", "last whole cycle: its start (the gait schedule's "
          "clock, as header.stamp; 0 until one)"),
    Field("cycle_end", "float64", "s", "last whole cycle: its end"),
    Field("cycle_distance", "float64", "m", "last whole cycle: its distance"),
    Field("cycle_samples", "uint32", "", "last whole cycle: the samples integrated in it (a "
          "cycle heard whole has T x rate; fewer: samples lost in bursts shorter than "
          "max_gap, bridged)"),
    Field("predicted_energy_cost", "float64", "J/m", "the model's E_cost for the active gait "
          "(0 if unknown)"),
    Field("energy_cost_ratio", "float64", "", "energy_cost / predicted_energy_cost (0 if "
          "unknown)"),
    Field("samples_used", "uint64", "", "samples integrated"),
    Field("samples_rejected", "uint64", "", "samples refused by the sensor rules"),
    Field("gaps", "uint64", "", "gaps longer than max_gap, bridged as missing data"),
    Field("supply_mode", "string", "", "pressure_compensated, fixed_displacement or "
          "load_sensing",
          "The supply side (docs/hydraulics.md): what the pump pays for the same samples. A "
          "valve-controlled cylinder draws oil at the supply pressure whatever its load; the "
          "servo valve throttles the difference into heat."),
    Field("leg_supply_power", "float64[]", "W", "per leg: p_s x the oil its cylinders draw "
          "(+ leakage)"),
    Field("leg_valve_loss_power", "float64[]", "W", "per leg: throttling in its servo valves"),
    Field("leg_supply_energy", "float64[]", "J", "per leg, since start"),
    Field("actuator_supply_power", "float64[]", "W", "per actuator (actuator_name order)"),
    Field("actuator_supply_energy", "float64[]", "J", "per actuator, since start (its valve's "
          "leakage included)"),
    Field("actuator_valve_loss_power", "float64[]", "W", "per actuator: throttling in its servo "
          "valve, the latest sample"),
    Field("actuator_leakage_power", "float64[]", "W", "per actuator: its valve's leakage at the "
          "supply pressure"),
    Field("actuator_supply_flow", "float64[]", "m^3/s", "per actuator: the oil its valve draws "
          "from the pressure line (leakage included), the latest sample"),
    Field("supply_power", "float64", "W", "the pump's hydraulic output (fixed displacement: "
          "with the relief)"),
    Field("shaft_power", "float64", "W", "supply_power / pump_efficiency"),
    Field("valve_loss_power", "float64", "W", "robot"),
    Field("leakage_power", "float64", "W", "robot"),
    Field("supply_energy", "float64", "J", "the pump's, since start"),
    Field("valve_loss_energy", "float64", "J", "since start"),
    Field("leakage_energy", "float64", "J", "since start"),
    Field("relief_loss_energy", "float64", "J", "fixed_displacement's surplus over the relief "
          "valve"),
    Field("shaft_energy", "float64", "J", "since start"),
    Field("hydraulic_efficiency", "float64", "", "energy / supply_energy (0 until the supply "
          "paid)"),
    Field("supply_energy_cost", "float64", "J/m", "the pump's, over the same last whole cycles "
          "as energy_cost"),
    Field("cycle_supply_energy", "float64", "J", "last whole cycle, the pump's"),
    Field("predicted_supply_energy_cost", "float64", "J/m", "the model's (0 if unknown)"),
    Field("supply_energy_cost_ratio", "float64", "", "supply_energy_cost / "
          "predicted_supply_energy_cost"),
    Field("samples_beyond_supply", "uint64", "", "samples with a force beyond what p_s gives "
          "(counted, bounded)"),
)

SUMMARY: Tuple[SummaryKey, ...] = (
    SummaryKey("samples_used", "", "as the live monitor counts them, by the same rules "
               "(docs/limits.md); the bag's log time is the receive time", live="samples_used"),
    SummaryKey("samples_rejected", "", "likewise", live="samples_rejected"),
    SummaryKey("rejections", "", "the rejected samples by reason", table=False),
    SummaryKey("unknown_actuator_names", "", "extra names seen (up to 32)", table=False),
    SummaryKey("unknown_actuator_names_not_remembered", "", "how many more were not "
               "remembered", table=False),
    SummaryKey("silent_actuator_names", "", "cylinders the description names that samples "
               "lacked: those samples are rejected (\"missing actuator\"), never counted as "
               "0 J", table=False),
    SummaryKey("gaps", "", "steps longer than max_gap, never integrated", live="gaps"),
    SummaryKey("clock_jumps", "", "sensor clock jumps, after which the stream re-based",
               table=False),
    SummaryKey("first_time", "s", "the first sample's stamp", table=False),
    SummaryKey("last_time", "s", "the last sample's stamp", table=False),
    SummaryKey("integrated_time_s", "s", "the time covered, gaps excluded"),
    SummaryKey("energy_j", "J", "energy over the covered time (every actuator)", live="energy"),
    SummaryKey("distance_m", "m", "odometry where it covers the time, else the gait's "
               "velocity", live="distance"),
    SummaryKey("distance_source", "", "\"odometry\" or \"gait_velocity\"",
               live="distance_source"),
    SummaryKey("mean_power_w", "W", "energy / integrated time", live="mean_power"),
    SummaryKey("whole_cycles", "", "whole cycles", live="cycles_completed",
               because="the report's name since the first bag analysis (issue contracts)"),
    SummaryKey("cycles_without_odometry", "", "whole cycles whose distance is the gait's "
               "velocity because no odometry reached their end", live="cycles_without_odometry"),
    SummaryKey("energy_cost_j_per_m", "J/m", "over every whole cycle"),
    SummaryKey("energy_cost_last_cycles_j_per_m", "J/m", "over the last `cost_window_cycles` "
               "whole cycles (what the monitor publishes)", live="energy_cost",
               because="energy_cost_j_per_m was taken first, for the cost over every cycle"),
    SummaryKey("energy_cost_since_start_j_per_m", "J/m", "energy / distance",
               live="energy_cost_since_start", table=False),
    SummaryKey("cost_of_transport", "", "energy_cost_j_per_m / (M g)", live="cost_of_transport"),
    SummaryKey("stance_energy_j", "J", "split by the gait's stance flags", table=False),
    SummaryKey("swing_energy_j", "J", "split by the gait's stance flags", table=False),
    SummaryKey("unknown_phase_energy_j", "J", "energy before the first gait message (no phase "
               "known)", table=False),
    SummaryKey("supply_mode", "", "the supply side's pump (docs/hydraulics.md)",
               live="supply_mode"),
    SummaryKey("supply_energy_j", "J", "what the pump delivered", live="supply_energy"),
    SummaryKey("supply_energy_cost_j_per_m", "J/m", "the pump's, over every whole cycle",
               live="supply_energy_cost"),
    SummaryKey("valve_loss_j", "J", "throttling in the servo valves", live="valve_loss_energy",
               because="the report's name since the supply side landed (issue contracts)"),
    SummaryKey("leakage_energy_j", "J", "the valves' internal leakage", live="leakage_energy"),
    SummaryKey("hydraulic_efficiency", "", "energy_j / supply_energy_j",
               live="hydraulic_efficiency"),
    SummaryKey("relief_loss_j", "J", "fixed displacement's surplus over the relief valve",
               live="relief_loss_energy",
               because="the report's name since the supply side landed (issue contracts)"),
    SummaryKey("shaft_energy_j", "J", "supply energy / pump efficiency", live="shaft_energy"),
    SummaryKey("load_work_j", "J", "the work the cylinders did on the load", table=False),
    SummaryKey("braking_work_j", "J", "the work the load did on the cylinders"),
    SummaryKey("cylinder_friction_j", "J", "heat in the cylinders' seals (Eq. 35)", table=False),
    SummaryKey("return_line_energy_j", "J", "what the return line carries away", table=False),
    SummaryKey("samples_beyond_supply", "", "samples with a force beyond what p_s gives",
               live="samples_beyond_supply"),
    SummaryKey("actuator_name_problem", "", "only when no sample was usable and the names "
               "explain it: the bag's actuator names against the robot's (another robot's "
               "bag?)", table=False, always=False),
    SummaryKey("sample_span_s", "s", "last_time - first_time (only when a sample was read)",
               table=False, always=False),
)

BY_NAME: Dict[str, Field] = {f.name: f for f in ESTIMATE}
NAMES: Tuple[str, ...] = tuple(f.name for f in ESTIMATE)
SUMMARY_KEYS: Tuple[str, ...] = tuple(k.key for k in SUMMARY)


def report_key(field: Field) -> str:
    """The naming rule: the field's name plus its unit (``energy`` J: ``energy_j``)."""
    return field.name + UNIT_SUFFIX.get(field.unit, "")


def summary_columns() -> Tuple[str, ...]:
    """The summary keys that are columns of the CSV and Markdown tables, in table order."""
    return tuple(k.key for k in SUMMARY if k.table)


# -- what is generated from the table --------------------------------------------------------

def render_msg() -> str:
    """msg_defs/msg/EnergyEstimate.msg."""
    lines = [f"# {MSG_TITLE}", "# Generated from scalf_energy_ros/monitor/fields.py (python -m "
             "scalf_energy_ros.monitor.fields --write): edit the table there.", "",
             "std_msgs/Header header"]
    for f in ESTIMATE:
        if f.section:
            lines += ["", *_comment(f.section, 96)]
        unit = f", {f.unit}" if f.unit else ""
        lines.append(f"{f.type} {f.name}  # {f.doc}{unit}")
    return "\n".join(lines) + "\n"


def _comment(text: str, width: int) -> list:
    out, line = [], "#"
    for word in text.split():
        if len(line) + 1 + len(word) > width:
            out.append(line)
            line = "#"
        line += " " + word
    return out + [line]


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def estimate_table() -> str:
    """The EnergyEstimate table of docs/nodes.md."""
    keys = {k.live: k.key for k in SUMMARY if k.live}
    rows = ["| field | type | unit | in the report | meaning |", "|---|---|---|---|---|"]
    for f in ESTIMATE:
        report = f"`summary.{keys[f.name]}`" if f.name in keys else ""
        rows.append(f"| `{f.name}` | {f.type} | {f.unit} | {report} | {_cell(f.doc)} |")
    return "\n".join(rows)


def summary_table() -> str:
    """The summary table of docs/bags.md."""
    rows = ["| key | unit | the monitor's field | meaning |", "|---|---|---|---|"]
    for k in SUMMARY:
        live = f"`{k.live}`" if k.live else ""
        why = f" (the name: {k.because})" if k.because else ""
        rows.append(f"| `{k.key}` | {k.unit} | {live} | {_cell(k.doc)}{why} |")
    return "\n".join(rows)


TABLES = {"docs/nodes.md": ("EnergyEstimate", estimate_table),
          "docs/bags.md": ("summary", summary_table)}
BEGIN, END = "<!-- fields:{} -->", "<!-- /fields -->"


def render(text: str, name: str, make) -> str:
    """``text`` with the generated table ``name`` replaced by the current one."""
    begin = BEGIN.format(name)
    a = text.index(begin) + len(begin)
    b = text.index(END, a)
    return text[:a] + "\n" + make() + "\n" + text[b:]


def write(root) -> None:
    """Regenerate the .msg and the docs tables under the checkout ``root``."""
    import pathlib
    root = pathlib.Path(root)
    (root / "msg_defs/msg/EnergyEstimate.msg").write_text(render_msg())
    for doc, (name, make) in TABLES.items():
        path = root / doc
        path.write_text(render(path.read_text(), name, make))


if __name__ == "__main__":      # python -m scalf_energy_ros.monitor.fields --write [ROOT]
    if len(sys.argv) >= 2 and sys.argv[1] == "--write":
        write(sys.argv[2] if len(sys.argv) > 2 else ".")
    else:
        print(render_msg())
