"""A bag's whole cycles grouped by the gait in force: what each gait of a recording cost.

A recording of a gait search (``energy_optimizer``) or of operators changing the gait holds
several gait segments (one per ``scalf/gait_parameters`` message). Each whole cycle belongs to
the segment in force at its start (its blend and settling cycles included); per segment: the
gait, its whole cycles, their energy over their distance, their speed, the same over its
steady walk (the cycles after its first ``SETTLE_CYCLES``: what the energy seekers judge a gait
by, :mod:`.steady`), and the model's cost.
"""
from __future__ import annotations

import math
from typing import List

from ..model.prediction.energy import predict_energy
from ..model.errors import ModelError
from ..model.description.params import GAIT_PARAMETER_NAMES, RobotParameters
from .steady import steady_walk


def by_gait(robot: RobotParameters, acc) -> List[dict]:
    """One row per gait segment with at least one whole cycle, in time order."""
    sched = acc.schedule
    if sched is None or not acc.cycles:
        return []
    rows, index = [], {}
    for c in acc.cycles:
        seg = sched.segment_at(c.start)
        key = (seg.begin, seg.support_model)
        if key not in index:
            index[key] = len(rows)
            rows.append({"begin": seg.begin, "support_model": seg.support_model,
                         **{n: float(getattr(seg.gait, n)) for n in GAIT_PARAMETER_NAMES},
                         "whole_cycles": 0, "energy_j": 0.0, "distance_m": 0.0,
                         "duration_s": 0.0, "_gait": seg.gait, "_cycles": []})
        row = rows[index[key]]
        row["_cycles"].append({"start": c.start, "end": c.end, "total_energy_j": c.total_energy,
                               "distance_m": c.distance, "supply_energy_j": None})
        row["whole_cycles"] += 1
        row["energy_j"] += c.total_energy
        row["distance_m"] += c.distance
        row["duration_s"] += c.end - c.start
    for row in rows:
        gait = row.pop("_gait")
        d, t = row["distance_m"], row["duration_s"]
        row["energy_cost_j_per_m"] = row["energy_j"] / d if d > 0 else math.nan
        row["velocity_m_s"] = d / t if t > 0 else math.nan
        walk = steady_walk(row.pop("_cycles"))
        row["steady_cycles"] = walk.cycles if walk else 0
        row["steady_energy_cost_j_per_m"] = walk.energy_cost if walk else math.nan
        row["steady_velocity_m_s"] = walk.velocity if walk else math.nan
        try:
            row["predicted_energy_cost_j_per_m"] = float(
                predict_energy(robot, gait, row["support_model"]).energy_cost)
        except ModelError:           # an infeasible gait has no prediction
            row["predicted_energy_cost_j_per_m"] = math.nan
    return rows
