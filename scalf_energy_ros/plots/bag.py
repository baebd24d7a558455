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
        rf, ref = robot.reference_index, robot.reference_leg
        model = None
        if acc is not None and acc.schedule is not None:
            state = acc.schedule.state_at(t)
            from ..model.prediction.energy import joint_power
            mech, fric = joint_power(robot, state)
            model = (state.theta[:, rf], state.torque[:, rf], (mech + fric)[:, rf].sum(-1))
        rel = t - t[0]
        fig, axes = plt.subplots(3, 1, figsize=(8, 8), dpi=110, sharex=True)
        per_leg = robot.n_joints                # every joint of the leg, the rolling hip's too
        first = per_leg * rf
        for j, name in enumerate(robot.joint_names):
            label = name.replace("_", " ")
            axes[0].plot(rel, theta[:, first + j], lw=1.2, label=f"{label} (sensors)")
            axes[1].plot(rel, torque[:, first + j], lw=1.2, label=f"{label} (sensors)")
            if model is not None:
                axes[0].plot(rel, model[0][:, j], "--", lw=1, label=f"{label} (model)")
                axes[1].plot(rel, model[1][:, j], "--", lw=1, label=f"{label} (model)")
        axes[2].plot(rel, power[:, first:first + per_leg].sum(-1), lw=1.2,
                     label=f"{ref.upper()} leg (sensors)")
        if model is not None:
            axes[2].plot(rel, model[2], "--", lw=1, label=f"{ref.upper()} leg (model)")
        axes[0].set_ylabel("joint angle (rad)")
        axes[1].set_ylabel("joint torque (N m)")
        axes[2].set_ylabel("leg power (W)")
        axes[2].set_xlabel(f"time (s) from {_clock_text(t[0])}")
        for ax in axes:
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, loc="upper right", ncol=2)
        axes[0].set_title(f"{ref.upper()} leg: joint angles, torques and power (cf. the paper's Figs. 10-12)")
        fig.tight_layout()
        path = out / f"{stem}_{ref}_leg.png"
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
        ax.set_ylim(0, 1.25 * max(max(v["stance_energy_j"] + v["swing_energy_j"] for v in c),
                                  pred or 0.0, 1e-9))
        ax.legend(fontsize=8, loc="upper right", ncol=3)     # above the bars, never on them
        ax.grid(axis="y", alpha=0.3)
        fig.tight_layout()
        path = out / f"{stem}_cycles.png"
        fig.savefig(path)
        plt.close(fig)
        figures["energy per cycle"] = path.name
    if result.summary.get("supply_energy_j"):
        path = out / f"{stem}_energy_flow.png"
        plot_energy_flow(result.summary, path)
        figures["energy flow from the pump"] = path.name
    return figures


def _clock_text(stamp: float) -> str:
    """A stamp as people read it: UTC date and time when it is one (after 2001), else s."""
    if stamp > 1e9:
        import datetime
        when = datetime.datetime.fromtimestamp(stamp, datetime.timezone.utc)
        return when.strftime("%Y-%m-%d %H:%M:%S.%f")[:-4] + " UTC"
    return f"t = {stamp:.2f} s"


FLOW_OUT = (("relief_loss_j", "relief valve", "#7f7f7f"),
            ("leakage_energy_j", "valve leakage", "#bcbd22"),
            ("valve_loss_j", "valve throttling", "#d62728"),
            ("return_line_energy_j", "return line (p_t)", "#9467bd"),
            ("cylinder_friction_j", "seal friction (Eq. 35)", "#ff7f0e"),
            ("load_work_j", "work on the load", "#2ca02c"))


def plot_energy_flow(summary: dict, path: pathlib.Path) -> None:
    """Where the pump's energy went (docs/hydraulics.md): two bars that balance. In: the pump's
    hydraulic output and the braking work the load did on the cylinders. Out: relief, leakage,
    throttling in the valves (which took the braking work as heat: paid for by the supply and
    never got back), the return line, seal friction and the work done on the load."""
    pump = float(summary["supply_energy_j"])
    braking = float(summary.get("braking_work_j") or 0.0)
    fig, ax = plt.subplots(figsize=(9, 3.4), dpi=110)
    ax.barh(1, pump, color="#1f77b4", label="pump (hydraulic output)")
    ax.barh(1, braking, left=pump, color="#2ca02c", hatch="//", alpha=0.5,
            label="braking work of the load")
    left = 0.0
    for key, label, color in FLOW_OUT:
        value = float(summary.get(key) or 0.0)
        if value <= 0:
            continue
        ax.barh(0, value, left=left, color=color, label=label)
        if value > 0.04 * (pump + braking):
            ax.text(left + value / 2, 0, f"{100 * value / pump:.0f} %", ha="center",
                    va="center", fontsize=8, color="white")
        left += value
    ax.set_yticks([1, 0], ["in", "out"])
    ax.set_xlabel("energy (J)")
    eff = summary.get("hydraulic_efficiency")
    ax.set_title(f"Energy flow, {summary.get('supply_mode', '')}: pump {pump / 1e3:.1f} kJ, "
                 f"joints {summary['energy_j'] / 1e3:.2f} kJ"
                 + (f" (hydraulic efficiency {100 * eff:.1f} %)" if eff else ""), fontsize=10)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.3), ncol=4)
    ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
