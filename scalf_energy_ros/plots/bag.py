"""Figures of a bag analysis in the manner of the paper's Figs. 10-12, and energy per cycle."""
from __future__ import annotations

import pathlib

import matplotlib.pyplot as plt
import numpy as np


def plot_bag(result, robot, out: pathlib.Path, stem: str, seconds: float = 2.0) -> dict:
    """RF joint angles, joint torques and leg power over the last ``seconds`` with the
    model's values overlaid (Figs. 10-12), and the energy of every whole cycle."""
    out.mkdir(parents=True, exist_ok=True)
    figures = {}
    s = result.series
    acc = result.acc
    if s.get("t") is not None and s["t"].size > 1:
        t = s["t"]
        sel = t >= t[-1] - seconds
        t, theta, torque, power = t[sel], s["theta"][sel], s["torque"][sel], s["power"][sel]
        rf = list(robot.leg_names).index("rf")
        model = None
        if acc is not None and acc.schedule is not None:
            state = acc.schedule.state_at(t)
            from ..model.energy import joint_power
            mech, fric = joint_power(robot, state)
            model = (state.theta[:, rf], state.torque[:, rf], (mech + fric)[:, rf].sum(-1))
        rel = t - t[0]
        fig, axes = plt.subplots(3, 1, figsize=(8, 8), dpi=110, sharex=True)
        labels = ("hip pitch", "knee pitch")
        for j in range(2):
            axes[0].plot(rel, theta[:, 2 * rf + j], lw=1.2, label=f"{labels[j]} (sensors)")
            axes[1].plot(rel, torque[:, 2 * rf + j], lw=1.2, label=f"{labels[j]} (sensors)")
            if model is not None:
                axes[0].plot(rel, model[0][:, j], "--", lw=1, label=f"{labels[j]} (model)")
                axes[1].plot(rel, model[1][:, j], "--", lw=1, label=f"{labels[j]} (model)")
        axes[2].plot(rel, power[:, 2 * rf:2 * rf + 2].sum(-1), lw=1.2, label="RF leg (sensors)")
        if model is not None:
            axes[2].plot(rel, model[2], "--", lw=1, label="RF leg (model)")
        axes[0].set_ylabel("joint angle (rad)")
        axes[1].set_ylabel("joint torque (N m)")
        axes[2].set_ylabel("leg power (W)")
        axes[2].set_xlabel(f"time (s) from {t[0]:.2f}")
        for ax in axes:
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, loc="upper right", ncol=2)
        axes[0].set_title("RF leg: joint angles, torques and power (cf. the paper's Figs. 10-12)")
        fig.tight_layout()
        path = out / f"{stem}_rf_leg.png"
        fig.savefig(path)
        plt.close(fig)
        figures["RF leg: angles, torques, power"] = path.name
    if result.cycles:
        c = result.cycles
        x = np.arange(len(c))
        fig, ax = plt.subplots(figsize=(8, 3.6), dpi=110)
        ax.bar(x, [v["stance_energy_j"] for v in c], label="stance", color="#1f77b4")
        ax.bar(x, [v["swing_energy_j"] for v in c], bottom=[v["stance_energy_j"] for v in c],
               label="swing", color="#ff7f0e")
        pred = result.prediction.get("sum_of_legs_energy_per_cycle_j")
        if pred:
            ax.axhline(pred, color="k", ls="--", lw=1, label="model (sum of legs)")
        ax.set_xlabel("whole gait cycle")
        ax.set_ylabel("robot energy per cycle (J)")
        ax.set_title("Energy per cycle, measured from the cylinder sensors")
        ax.legend(fontsize=8, loc="lower right")
        ax.grid(axis="y", alpha=0.3)
        fig.tight_layout()
        path = out / f"{stem}_cycles.png"
        fig.savefig(path)
        plt.close(fig)
        figures["energy per cycle"] = path.name
    return figures
