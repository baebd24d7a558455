"""What ``calibrate`` writes: ``calibrated.yaml`` (a complete config in the ros2-param layout,
each fitted value commented), ``report.md`` with its figures, and ``calibration.json``."""
from __future__ import annotations

import datetime
import math
import pathlib
from typing import Dict, List

import yaml

from ..jsontext import dumps
from .fit import FITTED, Calibration

OWN = ("calibrated.yaml", "report.md", "calibration.json", "calibration_fit.png",
       "calibration_mass.png")


class _Dumper(yaml.SafeDumper):
    """Mappings in blocks, lists on one line: the layout of config/scalf.yaml."""


_Dumper.add_representer(list, lambda dumper, data: dumper.represent_sequence(
    "tag:yaml.org,2002:seq", data, flow_style=True))
_Dumper.add_representer(tuple, lambda dumper, data: dumper.represent_sequence(
    "tag:yaml.org,2002:seq", list(data), flow_style=True))


def unflatten(flat: Dict[str, object]) -> dict:
    """Dotted names back to the nested layout of a parameter file."""
    tree: dict = {}
    for name, value in flat.items():
        node = tree
        *parents, leaf = name.split(".")
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = value
    return tree


def annotate(text: str, comments: Dict[str, str]) -> str:
    """Append ``# comment`` to the lines of a block-style YAML dump that hold the dotted
    names of ``comments``: each line's name is its key under the keys of the lines above it
    with less indentation."""
    out, stack = [], []                     # stack of (indent, key)
    for line in text.splitlines():
        stripped = line.lstrip(" ")
        indent = len(line) - len(stripped)
        key = stripped.split(":", 1)[0] if ":" in stripped and not stripped.startswith("- ") \
            else None
        if key is not None:
            while stack and stack[-1][0] >= indent:
                stack.pop()
            stack.append((indent, key))
            name = ".".join(k for _, k in stack[2:])    # below "/**" and "ros__parameters"
            if name in comments:
                line = f"{line}  # {comments[name]}"
        out.append(line)
    return "\n".join(out) + "\n"


def calibrated_yaml(cal: Calibration, start_config: str) -> str:
    """The calibrated config's text."""
    bags = [b.path for b in cal.bags]
    head = [f"# Calibrated by scalf-energy calibrate on "
            f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, from "
            f"{start_config}",
            f"# and {len(bags)} bag(s): " + ", ".join(bags[:8]) + (" ..." if len(bags) > 8 else "")]
    if not cal.converged:
        head.append(f"# The fit did not converge ({cal.reason}): the starting config is kept.")
    head += ["# Not identified by these bags (held at the starting config's values):"]
    head += [f"#   {name}: {why}" for name, why in cal.not_identified.items()]
    body = yaml.dump({"/**": {"ros__parameters": unflatten(cal.params)}}, Dumper=_Dumper,
                     sort_keys=False, default_flow_style=False, width=100)
    comments = {}
    if cal.converged:
        comments[FITTED] = (f"fitted: {cal.value:.2f} +- {format_kg(_se(cal))} (the trunk and its "
                            f"payload; start {cal.start_value:g}), from the foot forces of "
                            f"{len(cal.rows)} whole cycles of {len(bags)} bag(s)")
        if cal.hydraulic is not None:
            comments.update(cal.hydraulic.comments(len(bags)))
    return "\n".join(head) + "\n" + annotate(body, comments)


def _se(cal: Calibration) -> float:
    return cal.standard_error if math.isfinite(cal.standard_error) else 0.0


def format_kg(value: float) -> str:
    """A standard error in kg with two significant digits (0.0042 kg, 0.31 kg, 1.6 kg)."""
    return f"{value:.2g} kg" if 0 < value < 1 else f"{value:.2f} kg"


def _pct(v) -> str:
    return "-" if v is None or not math.isfinite(v) else f"{100 * (v - 1):+.1f} %"


def report_md(cal: Calibration, start_config: str, figures: Dict[str, pathlib.Path]) -> str:
    """The report: the fitted values, what was not identified, and the check per bag."""
    d = cal.as_dict()
    p = d["parameters"][FITTED]
    lines: List[str] = ["# Calibration", "",
                        f"Starting config: `{start_config}`. Bags: {len(cal.bags)}, whole cycles "
                        f"used: {len(cal.rows)} (after the start-up cycles).", ""]
    if cal.converged:
        lines += ["| parameter | start | fitted | standard error | from |", "|---|---|---|---|---|",
                  f"| `{FITTED}` | {p['start']:.2f} kg | **{p['fitted']:.2f} kg** "
                  f"({p['payload_kg']:+.2f}) | {format_kg(_se(cal))} | {p['from']} |"]
        lines += _hydraulic_rows(cal) + [""]
    else:
        lines += [f"**The fit did not converge**: {cal.reason}. `calibrated.yaml` keeps the "
                  "starting config.", ""]
    lines += ["## Not identified (held at the starting config's values)", ""]
    lines += [f"- `{name}`: {why}." for name, why in cal.not_identified.items()]
    lines += ["", "## The model against the bags, per bag", "",
              "Energy per cycle, every actuator, measured over the whole cycles used; the model "
              "at the gait in force, summed over the legs.", "",
              "| bag | robot | cycles | trunk mass (foot forces) | measured | vs starting model "
              "| vs calibrated | per-cycle rms |", "|---|---|---|---|---|---|---|---|"]
    for b in d["bags"]:
        rms = b["cycle_residual_rms"]
        lines.append(f"| `{b['path']}` | {b['robot'] or '-'} | {b['cycles_used']} of "
                     f"{b['whole_cycles']} | {b['mass_kg']:.2f} kg | {b['measured_energy_j']:.1f} J"
                     f" | {_pct(b['measured_over_predicted_start'])} | "
                     f"{_pct(b['measured_over_predicted'])} | "
                     f"{'-' if rms is None else f'{100 * rms:.1f} %'} |")
    lines += ["", "## The model against the bags, per gait", "",
              "| S (m) | T (s) | H (m) | H0 (m) | beta | support | cycles | measured / starting "
              "model | measured / calibrated |", "|---|---|---|---|---|---|---|---|---|"]
    for g in d["gaits"]:
        lines.append(f"| {g['step_length']:g} | {g['gait_cycle']:g} | {g['step_height']:g} | "
                     f"{g['standing_height']:g} | {g['duty_cycle']:g} | {g['support_model']} | "
                     f"{g['cycles']} | {_pct(g['measured_over_predicted_start'])} | "
                     f"{_pct(g['measured_over_predicted'])} |")
    lines += ["", "A residual the calibration leaves is the model's: the support models' foot "
              "forces, flights, overlaps and touchdowns (docs/physics.md), not a parameter these "
              "bags identify.", ""]
    for name, path in figures.items():
        lines.append(f"![{name}]({path.name})")
    return "\n".join(lines) + "\n"


def _hydraulic_rows(cal: Calibration) -> List[str]:
    """The report's rows of the friction and leakage fits."""
    h = cal.hydraulic
    if h is None:
        return []
    out = []
    if h.friction_fitted:
        for fit in (h.extend, h.retract):
            f = h.start.friction
            for name, value, se, start in (
                    ("viscous", fit.viscous, fit.standard_errors[0],
                     getattr(f, f"viscous_{fit.direction}")),
                    ("coulomb", fit.coulomb, fit.standard_errors[1],
                     getattr(f, f"coulomb_{fit.direction}"))):
                unit = "N s/m" if name == "viscous" else "N"
                out.append(f"| `robot.friction.{name}_{fit.direction}` | {start:g} {unit} | "
                           f"**{value:.1f} {unit}** | {se:.2g} {unit} | f_f = p_A A_A - p_B "
                           f"A_B + f against x_p', {fit.samples} samples (Eq. 35) |")
    if h.leakage is not None:
        lk = h.leakage
        out.append(f"| `robot.hydraulics.leakage_flow` | {list(h.start.hydraulics.leakage_flow)} "
                   f"m^3/s | **{lk.factor:.3f} x** | {lk.standard_error:.2g} | the supply flow "
                   f"beyond the cylinders' draw, {lk.samples} readings |")
    return out


def write_all(cal: Calibration, out: pathlib.Path, start_config: str, figures) -> List[str]:
    """Write every file into ``out``; the names written."""
    (out / "calibrated.yaml").write_text(calibrated_yaml(cal, start_config))
    (out / "calibration.json").write_text(dumps(cal.as_dict()) + "\n")
    (out / "report.md").write_text(report_md(cal, start_config, figures))
    return ["calibrated.yaml", "calibration.json", "report.md"] + [p.name for p in figures.values()]
