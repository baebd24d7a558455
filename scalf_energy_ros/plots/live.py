"""Plots of the live demo: power over time (like the paper's Fig. 12) and energy cost."""
from __future__ import annotations

import pathlib

import matplotlib.pyplot as plt
import numpy as np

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


def plot_demo_trace(trace, path: pathlib.Path, leg_names) -> None:
    """Every /scalf/energy message: total and per-leg power, measured vs model energy cost at
    the joints and, when the rows carry it, at the pump.

    ``trace`` rows: (stamp s, total power W, [leg powers W], energy cost J/m or None,
    predicted energy cost J/m[, pump energy cost J/m or None, its prediction J/m]).
    """
    t = np.array([r[0] for r in trace])
    t = t - t[0]
    pump = all(len(r) >= 7 for r in trace)
    fig, axes = plt.subplots(3 if pump else 2, 1, figsize=(8, 7.5 if pump else 5.5), dpi=110,
                             sharex=True,
                             gridspec_kw={"height_ratios": [3, 2, 2] if pump else [3, 2]})
    ax1, ax2 = axes[0], axes[1]
    ax1.plot(t, [r[1] for r in trace], "-", lw=1.2, color="k", label="robot")
    legs = np.array([r[2] for r in trace])
    for j, name in enumerate(list(leg_names)[:legs.shape[1]]):
        ax1.plot(t, legs[:, j], "-", lw=0.8, label=name.upper())
    ax1.set_ylabel("power (W)")
    ax1.set_title("scalf-energy demo: simulated SCalf, live energy monitor (/scalf/energy)")
    ax1.legend(loc="upper right", ncol=5, fontsize=8)
    ax1.grid(alpha=0.3)
    _cost_panel(ax2, t, [r[3] for r in trace], [r[4] for r in trace],
                "energy cost (J/m)", "at the joints")
    if pump:
        _cost_panel(axes[2], t, [r[5] for r in trace], [r[6] for r in trace],
                    "pump energy cost (J/m)", "at the pump")
    axes[-1].set_xlabel("time (s), the estimates' stamps: the robot's clock")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _cost_panel(ax, t, measured, predicted, label: str, side: str) -> None:
    # 0 is the message's "not known yet" (never NaN on the bus): not drawn, so no line falls to
    # the axis before the first whole cycle or before the gait is known
    cost = np.array([np.nan if v is None or not v > 0 else v for v in measured], dtype=float)
    predicted = np.array([np.nan if v is None or not v > 0 else v for v in predicted],
                         dtype=float)
    ax.plot(t, cost, "-", label=f"measured {side} (last whole cycles)")
    ax.plot(t, predicted, "--", label=f"model {side} (predict)")
    limits = cost_axis_limits(cost, predicted)
    if limits is not None:
        ax.set_ylim(*limits)
    ax.set_ylabel(label)
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
