"""Study figures: stance/swing bars with the energy cost (Figs. 13-17), heat maps, Fig. 8."""
from __future__ import annotations

import pathlib

import matplotlib.pyplot as plt
import numpy as np

from .reproduce import UNITS

LABELS = {**UNITS, "step_length": "step length S (m)"}


def plot_sweep_1d(sweep, path: pathlib.Path, title: str = "") -> None:
    """Stance and swing energy per cycle as stacked bars, E_cost as a line (Figs. 13-17)."""
    name = sweep.params[0]
    x = sweep.values[0]
    p = sweep.prediction
    ok = sweep.feasible
    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=110)
    idx = np.arange(x.size)
    st = np.where(ok, p.stance_energy, 0.0)
    sw = np.where(ok, p.swing_energy, 0.0)
    ax.bar(idx, st, 0.6, label="stance", color="#1f77b4")
    ax.bar(idx, sw, 0.6, bottom=st, label="swing", color="#ff7f0e")
    for i in np.flatnonzero(~ok):
        ax.annotate("infeasible", (i, 0), ha="center", va="bottom", rotation=90, fontsize=8,
                    color="red")
    ax.set_xticks(idx, [f"{v:g}" for v in x])
    ax.set_xlabel(LABELS.get(name, name))
    ax.set_ylabel("robot energy per cycle (J)")
    ax2 = ax.twinx()
    ax2.plot(idx, np.where(ok, p.energy_cost, np.nan), "k.-", label="E_cost")
    ax2.set_ylabel("energy cost E_cost (J/m)")
    ax.set_title(title or f"Energy with {name} ({p.support_model} support model)")
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, loc="upper center", fontsize=8, framealpha=0.9)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_sweep_2d(sweep, path: pathlib.Path, title: str = "") -> None:
    """Heat map of E_cost over two parameters; infeasible gaits hatched grey."""
    (na, nb), (va, vb) = sweep.params, sweep.values
    cost = np.where(sweep.feasible, sweep.prediction.energy_cost, np.nan)
    fig, ax = plt.subplots(figsize=(7, 5), dpi=110)
    mesh = ax.pcolormesh(vb, va, np.ma.masked_invalid(cost), shading="nearest", cmap="viridis")
    bad = ~sweep.feasible
    if bad.any():
        ax.pcolormesh(vb, va, np.ma.masked_where(~bad, np.ones_like(cost)), shading="nearest",
                      cmap="Greys", vmin=0, vmax=2, hatch="//", alpha=0.6)
    if np.isfinite(cost).any():
        i, j = np.unravel_index(np.nanargmin(cost), cost.shape)
        ax.plot(vb[j], va[i], "r*", ms=12, label=f"min {cost[i, j]:.1f} J/m")
        ax.legend(loc="upper right", fontsize=8)
    fig.colorbar(mesh, ax=ax, label="energy cost E_cost (J/m)")
    ax.set_xlabel(LABELS.get(nb, nb))
    ax.set_ylabel(LABELS.get(na, na))
    ax.set_title(title or f"E_cost over {na} x {nb} ({sweep.prediction.support_model}); "
                        "grey: infeasible")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_foot_trajectory(robot, gait, path: pathlib.Path) -> None:
    """Fig. 8: x(t), z(t) and the path in the hip frame for one cycle."""
    from ..model.equations.trajectory import foot_motion
    phase = np.linspace(0.0, 1.0, 801)
    m = foot_motion(gait, phase)
    t = phase * gait.gait_cycle
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.4), dpi=110)
    axes[0].plot(t, m.x)
    axes[0].set_xlabel("t (s)")
    axes[0].set_ylabel("x (m)")
    axes[1].plot(t, m.z)
    axes[1].set_xlabel("t (s)")
    axes[1].set_ylabel("z (m)")
    axes[2].plot(m.x[m.stance], m.z[m.stance], ".", ms=2, label="stance")
    axes[2].plot(m.x[~m.stance], m.z[~m.stance], ".", ms=2, label="swing")
    axes[2].set_xlabel("x in {O_h} (m)")
    axes[2].set_ylabel("z in {O_h} (m)")
    axes[2].set_aspect("equal", adjustable="datalim")
    axes[2].legend(fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.axvline(gait.duty_cycle * gait.gait_cycle, color="grey", lw=0.5) if ax is not axes[2] else None
    fig.suptitle(f"Foot trajectory (Fig. 8): S={gait.step_length:g} m, T={gait.gait_cycle:g} s, "
                 f"H={gait.step_height:g} m, H0={gait.standing_height:g} m, "
                 f"beta={gait.duty_cycle:g}")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_physics_sweep(ps, path: pathlib.Path, title: str = "") -> None:
    """Measured (twin, its steady walk: the whole cycles after the start-up ones, as the model
    predicts them) and predicted E_cost over the first parameter, one colour per value of the
    second; gaits where the twin fell are marked x at their prediction."""
    name = ps.params[0]
    x = ps.values[0]
    predicted, measured = ps.grid("energy_cost_j_per_m"), ps.grid("steady_energy_cost_j_per_m")
    fell = np.array([r["fell"] is not None for r in ps.rows()]).reshape(predicted.shape)
    if len(ps.params) == 1:
        predicted, measured, fell = predicted[:, None], measured[:, None], fell[:, None]
        series = [""]
    else:
        series = [f"{ps.params[1]}={v:g}" for v in ps.values[1]]
    fig, ax = plt.subplots(figsize=(7.5, 4.4), dpi=110)
    for j, label in enumerate(series):
        colour = f"C{j % 10}"
        sep = ", " if label else ""
        ax.plot(x, measured[:, j], "o-", color=colour,
                label=f"measured (twin, steady){sep}{label}")
        ax.plot(x, predicted[:, j], "s--", color=colour, mfc="none",
                label=f"predicted (model){sep}{label}")
        if fell[:, j].any():
            ax.plot(x[fell[:, j]], predicted[fell[:, j], j], "x", color="red", ms=10,
                    label="twin fell" if j == 0 else None)
    ax.set_xlabel(LABELS.get(name, name))
    ax.set_ylabel("energy cost E_cost (J/m)")
    ax.set_title(title or f"Measured on the MuJoCo twin ({ps.base}, {ps.duration:g} s a gait) "
                          f"and predicted ({ps.model.prediction.support_model})", fontsize=10)
    ax.legend(fontsize=7, ncol=2 if len(series) > 1 else 1, framealpha=0.9)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
