"""What a search leaves behind: trials.csv, trials.json, two figures, the best gait as YAML."""
from __future__ import annotations

import csv
import math
import pathlib
from typing import List, Optional

import yaml

from ..jsontext import dumps
from ..model.description.params import GAIT_PARAMETER_NAMES
from .seeker import EnergySeeker


def summary(seeker: EnergySeeker) -> dict:
    """The search's result: ``best_gait`` (config names), its measured cost and speed, and how
    many evaluations it took (the ``tune --json`` object)."""
    best = seeker.best
    ev = best.evaluation if best else None
    return {
        "best_gait": {n: float(getattr(best.gait, n)) for n in GAIT_PARAMETER_NAMES}
        if best else None,
        "objective": seeker.objective,
        "measured_energy_cost_j_per_m": ev.energy_cost if ev else None,
        "measured_supply_energy_cost_j_per_m": ev.supply_energy_cost if ev else None,
        "measured_velocity_m_s": ev.velocity if ev else None,
        "predicted_energy_cost_j_per_m": best.predicted_energy_cost if best else None,
        "predicted_supply_energy_cost_j_per_m":
            best.predicted_supply_energy_cost if best else None,
        "best_trial": best.number if best else None,
        "best_source": best.source if best else None,
        "evaluations": seeker.evaluations,
        "budget": seeker.budget,
        "target_velocity_m_s": seeker.space.velocity,
        "support_model": seeker.space.support_model,
        "searched": list(seeker.space.params),
        "refused_proposals": len(seeker.refused),
    }


def best_gait_yaml(seeker: EnergySeeker, node: str = "trajectory_publisher") -> str:
    """The best gait as a ros2-param file the trajectory publisher loads with --params-file."""
    best = seeker.best
    values = {n: float(getattr(best.gait, n)) for n in GAIT_PARAMETER_NAMES}
    values["support_model"] = seeker.space.support_model
    where = "at the pump" if seeker.objective == "supply" else "at the joints"
    head = (f"# The gait of lowest measured energy cost {where} at {seeker.space.velocity:g} "
            f"m/s: {best.evaluation.cost:.1f} J/m at {best.evaluation.velocity:.3f} m/s\n"
            f"# (trial {best.number} of {seeker.evaluations}, scalf-energy tune).\n")
    return head + yaml.safe_dump({node: {"ros__parameters": values}}, sort_keys=False)


def write(seeker: EnergySeeker, out: pathlib.Path) -> List[str]:
    """Write every file; the names written."""
    out.mkdir(parents=True, exist_ok=True)
    rows = seeker.history()
    names = ["trials.csv", "trials.json"]
    with open(out / "trials.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]) if rows else ["trial"])
        writer.writeheader()
        writer.writerows(rows)
    (out / "trials.json").write_text(dumps({"summary": summary(seeker), "trials": rows}) + "\n")
    if seeker.best is not None:
        (out / "best_gait.yaml").write_text(best_gait_yaml(seeker))
        names.append("best_gait.yaml")
    names += plot(rows, out, seeker.space.velocity, seeker.objective)
    return names


def plot(rows: List[dict], out: pathlib.Path, velocity: float,
         objective: str = "joint") -> List[str]:
    """convergence.png (each trial's measured cost of the objective, the best so far) and
    measured_vs_predicted.png (the twin against the model, trial by trial)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    if not rows:
        return []
    n = [r["trial"] for r in rows]
    key = "supply_energy_cost_j_per_m" if objective == "supply" else "energy_cost_j_per_m"
    what = "at the pump" if objective == "supply" else "at the joints"
    cost = [_num(r["measured_" + key]) for r in rows]
    counts = [r["counts"] for r in rows]
    best, best_line = math.inf, []
    for c, ok in zip(cost, counts):
        best = min(best, c) if ok and c is not None else best
        best_line.append(best if math.isfinite(best) else None)
    fig, ax = plt.subplots(figsize=(7.5, 3.8), dpi=110)
    ax.scatter([i for i, ok in zip(n, counts) if ok], [c for c, ok in zip(cost, counts) if ok],
               s=18, label="measured (counts)")
    ax.scatter([i for i, ok, c in zip(n, counts, cost) if not ok and c is not None],
               [c for ok, c in zip(counts, cost) if not ok and c is not None], s=18, marker="x",
               color="grey", label="measured off the speed band (does not count)")
    ax.step(n, [b if b is not None else float("nan") for b in best_line], where="post",
            color="C3", label="best so far")
    ax.set_xlabel("trial")
    ax.set_ylabel(f"measured E_cost {what} (J/m)")
    ax.set_title(f"energy seeking at {velocity:g} m/s on the twin", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "convergence.png")
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(5.2, 4.6), dpi=110)
    pred = [_num(r["predicted_" + key]) for r in rows]
    shown = [(r["trial"], p, c) for r, p, c, ok in zip(rows, pred, cost, counts) if ok and p and c]
    if shown:
        _, px, cy = zip(*shown)
        ax.scatter(px, cy, s=18)
        for trial, p, c in shown:                 # which trial each point is (trials.csv)
            ax.annotate(str(trial), (p, c), textcoords="offset points", xytext=(3, 3),
                        fontsize=6, color="#444444")
        lo, hi = min(min(px), min(cy)), max(max(px), max(cy))
        ax.plot([lo, hi], [lo, hi], "--", color="grey", lw=1, label="measured = predicted")
        ax.legend(fontsize=8)
    left = len(rows) - len(shown)
    ax.set_xlabel(f"predicted E_cost {what}, model (J/m)")
    ax.set_ylabel(f"measured E_cost {what}, twin (J/m)")
    ax.set_title("the model against the twin, trial by trial"
                 + (f"\n{len(shown)} of {len(rows)} trials; {left} did not count "
                    "(status in trials.csv)" if left else ""), fontsize=9)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "measured_vs_predicted.png")
    plt.close(fig)
    return ["convergence.png", "measured_vs_predicted.png"]


def _num(value) -> Optional[float]:
    return float(value) if isinstance(value, (int, float)) and math.isfinite(value) else None
