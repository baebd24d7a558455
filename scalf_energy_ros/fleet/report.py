"""The fleet section of report.md: energy cost against velocity for every bag, a histogram of
measured/predicted, and one table per grouping (robot, date, gait)."""
from __future__ import annotations

import math
import pathlib
from collections import OrderedDict
from typing import Dict, List, Sequence

from ..analysis.report import _f


def groups(rows: List[dict], key: str) -> "OrderedDict[str, List[dict]]":
    """The analysed rows by ``key``'s value (``-`` when unknown), in first-seen order."""
    out: "OrderedDict[str, List[dict]]" = OrderedDict()
    for r in rows:
        if r["analysed"]:
            out.setdefault(r[key] or "-", []).append(r)
    return out


def group_figures(members: List[dict]) -> Dict[str, float]:
    """A group's totals: energy per metre over all its bags (sum of energy over sum of
    distance, not a mean of ratios), and the mean and worst measured/predicted."""
    energy = sum(r["energy_j"] or 0.0 for r in members)
    distance = sum(r["distance_m"] or 0.0 for r in members)
    ratios = [r["measured_over_predicted"] for r in members
              if r["measured_over_predicted"] is not None]
    return {"bags": len(members), "energy_j": energy, "distance_m": distance,
            "energy_cost_j_per_m": energy / distance if distance > 0 else math.nan,
            "mean_ratio": sum(ratios) / len(ratios) if ratios else math.nan,
            "max_ratio": max(ratios) if ratios else math.nan,
            "hours": sum(r["integrated_time_s"] or 0.0 for r in members) / 3600.0}


def markdown(rows: List[dict], group_by: Sequence[str], figures: Dict[str, str]) -> List[str]:
    """The section's lines."""
    failed = [r for r in rows if not r["analysed"]]
    lines = ["", "# Fleet", "",
             f"{len(rows)} bags, {len(rows) - len(failed)} analysed, {len(failed)} not. "
             "One row per bag is in `fleet.parquet`. A group's E_cost is its bags' energy "
             "over their distance, all samples of each bag (sum/sum); a bag's own E_cost above "
             "is over its whole gait cycles only, so the two differ by the partial cycles at "
             "a bag's ends.", ""]
    for title, name in figures.items():
        lines += [f"![{title}]({name})", ""]
    for key in group_by:
        lines += [f"## By {key}", "",
                  f"| {key} | bags | hours | distance m | energy J | E_cost J/m (sum/sum) | "
                  "measured/model mean | worst |", "|---|---|---|---|---|---|---|---|"]
        for value, members in groups(rows, key).items():
            g = group_figures(members)
            lines.append(f"| {value} | {g['bags']} | {_f(g['hours'], '{:.3f}')} | "
                         f"{_f(g['distance_m'], '{:.1f}')} | {_f(g['energy_j'], '{:.0f}')} | "
                         f"{_f(g['energy_cost_j_per_m'])} | {_f(g['mean_ratio'], '{:.3f}')} | "
                         f"{_f(g['max_ratio'], '{:.3f}')} |")
        lines.append("")
    if failed:
        lines += ["## Not analysed", "", "| bag | error |", "|---|---|"]
        lines += [f"| {r['bag']} | {(r['error'] or '').replace('|', '/')} |" for r in failed]
        lines.append("")
    return lines


def plot_fleet(rows: List[dict], out: pathlib.Path) -> Dict[str, str]:
    """fleet_cost_velocity.png and fleet_ratio.png (two bags or more); {title: file name}."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    done = [r for r in rows if r["analysed"] and r["energy_cost_j_per_m"] is not None
            and r["velocity_m_s"] is not None]
    figures = {}
    if len(done) < 2:                   # a fleet figure of one bag says nothing
        return figures
    fig, ax = plt.subplots(figsize=(7, 4.4), dpi=110)
    markers = "os^Dvp<>h*"
    for k, (robot, members) in enumerate(groups(done, "robot").items()):
        # bags at one point (the same gait, the same result) drawn once with their count, each
        # robot its own hollow marker: no point hides another
        points: Dict[tuple, int] = {}
        for r in members:
            key = (round(r["velocity_m_s"], 4), round(r["energy_cost_j_per_m"], 2))
            points[key] = points.get(key, 0) + 1
        name = robot if robot not in ("", "-") else "(root namespace)"
        ax.plot([p[0] for p in points], [p[1] for p in points], markers[k % len(markers)],
                mfc="none", mew=1.4, ms=6 + 2 * (k % 4), color=f"C{k % 10}",
                label=name if k < 12 else None)
        for (v, cost), n in points.items():
            if n > 1:
                ax.annotate(f"x{n}", (v, cost), textcoords="offset points", xytext=(6, 4),
                            fontsize=7, color=f"C{k % 10}")
    pred = [r for r in done if r["predicted_energy_cost_j_per_m"] is not None]
    if pred:
        ax.plot([r["velocity_m_s"] for r in pred],
                [r["predicted_energy_cost_j_per_m"] for r in pred], "kx", ms=5,
                label="model, same gait")
    ax.set_xlabel("velocity (m/s), distance / integrated time")
    ax.set_ylabel("energy cost E_cost (J/m)")
    ax.set_title(f"Energy cost against velocity, {len(done)} bags", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, title="robot", title_fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "fleet_cost_velocity.png")
    plt.close(fig)
    figures["energy cost against velocity"] = "fleet_cost_velocity.png"
    ratios = [r["measured_over_predicted"] for r in done
              if r["measured_over_predicted"] is not None]
    if ratios:
        fig, ax = plt.subplots(figsize=(7, 3.6), dpi=110)
        ax.hist(ratios, bins=min(40, max(5, len(ratios) // 2)), color="#1f77b4")
        ax.axvline(1.0, color="k", ls="--", lw=1)
        ax.set_xlabel("measured / predicted energy cost")
        ax.set_ylabel("bags")
        ax.set_title(f"Measured against the model, {len(ratios)} bags", fontsize=10)
        fig.tight_layout()
        fig.savefig(out / "fleet_ratio.png")
        plt.close(fig)
        figures["measured / predicted"] = "fleet_ratio.png"
    return figures
