"""Plots of the live demo: power over time (like the paper's Fig. 12) and energy cost."""
from __future__ import annotations

import pathlib

import matplotlib.pyplot as plt
import numpy as np

LEGS = ("rf", "lf", "rh", "lh")


def plot_demo_trace(trace, path: pathlib.Path) -> None:
    """Every /scalf/energy message: total and per-leg power, measured vs model energy cost.

    ``trace`` rows: (stamp s, total power W, [leg powers W], energy cost J/m or None,
    predicted energy cost J/m).
    """
    t = np.array([r[0] for r in trace])
    t = t - t[0]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 5.5), dpi=110, sharex=True,
                                   gridspec_kw={"height_ratios": [3, 2]})
    ax1.plot(t, [r[1] for r in trace], "-", lw=1.2, color="k", label="robot")
    legs = np.array([r[2] for r in trace])
    for j, name in enumerate(LEGS[:legs.shape[1]]):
        ax1.plot(t, legs[:, j], "-", lw=0.8, label=name.upper())
    ax1.set_ylabel("power (W)")
    ax1.set_title("scalf-energy demo: simulated SCalf, live energy monitor (/scalf/energy)")
    ax1.legend(loc="upper right", ncol=5, fontsize=8)
    ax1.grid(alpha=0.3)
    cost = np.array([np.nan if r[3] is None else r[3] for r in trace])
    predicted = np.array([r[4] for r in trace])
    ax2.plot(t, cost, "-", label="measured E_cost (last whole cycles)")
    ax2.plot(t, predicted, "--", label="model E_cost (predict)")
    ref = np.nanmax(predicted) if np.any(predicted > 0) else np.nanmax(cost)
    if np.isfinite(ref) and ref > 0:
        ax2.set_ylim(0.9 * ref, 1.1 * ref)
    ax2.set_ylabel("energy cost (J/m)")
    ax2.set_xlabel("time (s)")
    ax2.legend(loc="lower right", fontsize=8)
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
