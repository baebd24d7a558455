"""One PNG per reproduced table: the paper's E_cost beside ours."""
from __future__ import annotations

import pathlib
from typing import Dict, List

import matplotlib.pyplot as plt
import numpy as np

from ..studies.reproduce import Row

UNITS = {"step_height": "step height H (m)", "standing_height": "standing height H0 (m)",
         "gait_cycle": "gait cycle T (s)", "duty_cycle": "duty cycle beta"}


def plot_tables(rows: List[Row], out_dir: pathlib.Path) -> Dict[str, pathlib.Path]:
    """Write ``table_5.png`` ... ``table_8.png``; return them by table name."""
    out_dir.mkdir(parents=True, exist_ok=True)
    written = {}
    for table in sorted({r.table for r in rows if r.table.startswith("Table")}):
        sel = [r for r in rows if r.table == table]
        x = np.arange(len(sel))
        fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=110)
        ax.bar(x - 0.2, [r.paper for r in sel], 0.4, label="paper", color="#999999")
        ax.bar(x + 0.2, [r.ours for r in sel], 0.4, label="scalf_energy_ros", color="#1f77b4")
        for xi, r in zip(x, sel):
            ax.annotate(f"{r.error_pct:+.1f}%", (xi + 0.2, r.ours), ha="center", va="bottom",
                        fontsize=8)
        ax.set_xticks(x, [f"{r.value:g}" for r in sel])
        ax.set_xlabel(UNITS.get(sel[0].parameter, sel[0].parameter))
        ax.set_ylabel("energy cost E_cost (J/m)")
        ax.set_title(f"{table}: E_cost, paper vs ours (support model 'paper')")
        # room above the tallest bar for its error label, and the legend below the axes, so
        # it never covers a label (Table 8's +5.4 % at beta 0.2 sits at the upper left)
        ax.set_ylim(0, max(max(r.paper, r.ours) for r in sel) * 1.12)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, fontsize=8,
                  frameon=False)
        ax.grid(axis="y", alpha=0.3)
        fig.tight_layout()
        path = out_dir / f"{table.lower().replace(' ', '_')}.png"
        fig.savefig(path)
        plt.close(fig)
        written[table] = path
    return written
