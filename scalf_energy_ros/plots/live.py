"""Plots of the live demo: power over time (like the paper's Fig. 12) and energy cost."""
from __future__ import annotations

import pathlib

import matplotlib.pyplot as plt
import numpy as np

LEGS = ("rf", "lf", "rh", "lh")


def cost_axis_limits(cost, predicted):
    """The energy-cost panel's y-range: the measured values (1st to 99th percentile: a start-up
    spike does not squeeze the rest) and the model's, 10 % beyond; None when there is nothing.
    (It was the model +-10 %, which left the twin's measured 770-990 J/m off the scale.)"""
    measured = np.asarray(cost, dtype=float)
    measured = measured[np.isfinite(measured) & (measured > 0)]
    model = np.asarray(predicted, dtype=float)
    model = model[np.isfinite(model) & (model > 0)]
    spans = [np.percentile(measured, [1, 99])] if measured.size else []
    spans += [[model.min(), model.max()]] if model.size else []
    if not spans:
        return None
    lo, hi = min(s[0] for s in spans), max(s[1] for s in spans)
    return 0.9 * lo, 1.1 * hi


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
    limits = cost_axis_limits(cost, predicted)
    if limits is not None:
        ax2.set_ylim(*limits)
    ax2.set_ylabel("energy cost (J/m)")
    ax2.set_xlabel("time (s)")
    ax2.legend(loc="upper right", fontsize=8)
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
