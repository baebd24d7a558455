"""The fleet table: one row per bag (analysed or not), with robot, date and gait, as Parquet.

robot and date come from ``--path-pattern`` (``{robot}/{date}/*`` matched against the end of
the bag's path) when it is given and matches; otherwise robot is the namespace of the bag's
cylinder topic (``/robot1/scalf/cylinder_states``: ``robot1``; none in the root namespace) and
date the UTC day of its first cylinder sample.
"""
from __future__ import annotations

import datetime
import math
import re
from typing import Dict, List, Optional

from ..analysis.report import summary_row
from ..model.description.params import GAIT_PARAMETER_NAMES
from ..topics import namespace_of
from .inputs import InputError
from .task import Outcome

GAIT_FIELDS = GAIT_PARAMETER_NAMES
GROUP_KEYS = ("robot", "date", "gait")
# (column, pyarrow type name) in the file's order
COLUMNS = [("bag", "string"), ("robot", "string"), ("date", "string"), ("gait", "string"),
           *((f, "float64") for f in GAIT_FIELDS), ("support_model", "string"),
           ("storage", "string"), ("topic", "string"), ("analysed", "bool_"),
           ("samples_used", "int64"), ("samples_rejected", "int64"), ("gaps", "int64"),
           ("integrated_time_s", "float64"), ("energy_j", "float64"), ("distance_m", "float64"),
           ("distance_source", "string"), ("velocity_m_s", "float64"),
           ("mean_power_w", "float64"), ("whole_cycles", "int64"),
           ("energy_cost_j_per_m", "float64"), ("energy_cost_last_cycles_j_per_m", "float64"),
           ("cost_of_transport", "float64"), ("predicted_energy_cost_j_per_m", "float64"),
           ("measured_over_predicted", "float64"), ("problems", "string"), ("error", "string")]


class PathPattern:
    """``{robot}`` and ``{date}`` fields (and ``*``) over the last components of a path."""

    def __init__(self, pattern: str) -> None:
        parts = [p for p in pattern.strip("/").split("/") if p]
        if not parts or len(pattern) > 500:
            raise InputError(f"--path-pattern {pattern!r}: give components like "
                             "'{robot}/{date}/*'")
        rx = []
        for part in parts:
            pieces = re.split(r"(\{robot\}|\{date\}|\*)", part)
            out = ""
            for piece in pieces:
                if piece in ("{robot}", "{date}"):
                    name = piece[1:-1]
                    if f"(?P<{name}>" in "".join(rx) + out:
                        raise InputError(f"--path-pattern {pattern!r}: {piece} given twice")
                    out += f"(?P<{name}>[^/]+)"
                elif piece == "*":
                    out += "[^/]*"
                elif "{" in piece or "}" in piece:
                    raise InputError(f"--path-pattern {pattern!r}: the fields are {{robot}} "
                                     "and {date}")
                else:
                    out += re.escape(piece)
            rx.append(out)
        self.regex = re.compile(r"(?:^|/)" + "/".join(rx) + r"/?$")

    def match(self, path: str) -> Dict[str, str]:
        m = self.regex.search(path.replace("\\", "/"))
        return {k: v for k, v in m.groupdict().items() if v} if m else {}


def joint_columns(joint_names) -> List[tuple]:
    """The per-joint columns after COLUMNS: each joint of the description (``hip_roll``,
    ``hip_pitch``, ``knee_pitch`` on SCalf) summed over the legs, J."""
    return [(f"{j}_energy_j", "float64") for j in joint_names]


def fleet_rows(outcomes: List[Outcome], pattern: Optional[PathPattern] = None,
               joint_names=()) -> List[dict]:
    """One row per bag in the order given (see COLUMNS, then :func:`joint_columns`); a bag
    that could not be analysed has its error and whatever its path says."""
    rows = []
    for o in outcomes:
        row = {name: None for name, _ in COLUMNS + joint_columns(joint_names)}
        row["bag"] = o.bag.name
        row["analysed"] = o.result is not None
        row["error"] = o.error or None
        r = o.result
        if r is not None:
            s = r.summary
            row.update({k: v for k, v in summary_row(r).items() if k in row})
            row["problems"] = row["problems"] or None
            t = s.get("integrated_time_s")
            d = s.get("distance_m")
            row["velocity_m_s"] = d / t if t and d is not None and t > 0 else None
            ns = namespace_of(r.topic or "")
            row["robot"] = (ns or "").strip("/") or None
            first = s.get("first_time")
            if first is not None and math.isfinite(first):
                row["date"] = datetime.datetime.fromtimestamp(
                    first, datetime.timezone.utc).date().isoformat()
            joints = getattr(r, "joints", None) or {}
            for j in joint_names:
                row[f"{j}_energy_j"] = float(sum(joints.get(f"{leg}_{j}", {}).get("energy_j", 0.0)
                                                 for leg in (r.legs or {})))
            if r.gait:
                for f in GAIT_FIELDS:
                    row[f] = r.gait.get(f)
                row["support_model"] = r.gait.get("support_model")
                row["gait"] = gait_label(r.gait)
        if pattern is not None:
            row.update(pattern.match(o.bag.name))
        rows.append({k: _plain(v) for k, v in row.items()})
    return rows


def gait_label(g: dict) -> str:
    """``S=0.25 T=0.5 H=0.08 H0=0.6 beta=0.5`` (the group key of a gait)."""
    return (f"S={g['step_length']:g} T={g['gait_cycle']:g} H={g['step_height']:g} "
            f"H0={g['standing_height']:g} beta={g['duty_cycle']:g}")


def _plain(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def write_parquet(rows: List[dict], path, joint_names=()) -> None:
    """The rows as a Parquet file with COLUMNS' types, then the per-joint columns (null where
    a value is absent)."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    schema = pa.schema([(name, getattr(pa, kind)())
                        for name, kind in COLUMNS + joint_columns(joint_names)])
    table = pa.Table.from_pylist(rows, schema=schema)
    pq.write_table(table, str(path))
