"""What a twin run measured against what the model predicts, from its recorded bag.

The measured side is ``analyze_bag`` of the run's bag (the same code as ``scalf-energy analyze``
and, by construction, the live monitor); the predicted side is ``predict_energy`` of the gait.
"""
from __future__ import annotations

import math
import pathlib
from typing import Optional

import numpy as np

from ..analysis.analyze import analyze_bag
from ..analysis.steady import steady_walk
from ..model.equations.support import law_velocity
from ..model.prediction.energy import joint_power
from ..model.description.params import RobotParameters
from ..model.sensing.sensors import process_batch
from ..monitor.schedule import GaitSchedule
from .offline import TwinRun
from .twin import roll_pitch


def summarize(robot: RobotParameters, run: TwinRun, bag: pathlib.Path) -> dict:
    """The run's figures: motion, measured vs predicted energy, speed of the simulation."""
    result = analyze_bag(bag, robot)
    s, pred = result.summary, result.prediction
    g = run.gait
    travelled = float(run.body_position[-1, 0] - run.body_position[0, 0]) if run.body_t.size else 0.0
    duration = run.duration
    measured = s.get("energy_cost_j_per_m", float("nan"))
    predicted = pred.get("energy_cost_j_per_m", float("nan"))
    z = run.body_position[:, 2]
    tilt = np.array([roll_pitch(q) for q in run.body_quaternion]).reshape(-1, 2)
    roll, pitch = tilt[:, 0], tilt[:, 1]
    by_joint = {j: float(sum(result.joints.get(f"{leg}_{j}", {}).get("energy_j", 0.0)
                             for leg in robot.leg_names)) for j in robot.joint_names}
    every = sum(by_joint.values())
    return {
        "gait": g.as_dict(), "support_model": run.support_model, "twin": dict(run.meta),
        "simulated_s": duration, "wall_s": run.wall_seconds,
        "real_time_factor": duration / run.wall_seconds if run.wall_seconds > 0 else None,
        "fell": run.fell, "fall_time_s": run.fall_time,
        "distance_m": travelled,
        "velocity_m_s": travelled / duration if duration > 0 else float("nan"),
        "velocity_paper_m_s": float(g.paper_velocity()),
        "velocity_physical_m_s": float(g.stance_velocity()),
        # the run's support model's law (trunk: S plus the round feet's roll, docs/model.md)
        "velocity_law_m_s": float(law_velocity(robot, run.support_model, g)),
        "body_height_m": [float(z.min()), float(z.max())] if z.size else None,
        "body_pitch_rad": [float(pitch.min()), float(pitch.max())] if pitch.size else None,
        "body_roll_rad": [float(roll.min()), float(roll.max())] if roll.size else None,
        "lateral_drift_m": float(run.body_position[-1, 1] - run.body_position[0, 1])
        if run.body_t.size else 0.0,
        # per joint over the four legs; the rolling hips' share is the balance's work (the
        # bus's trot holds them at 0)
        "joint_energy_j": by_joint,
        "rolling_hip_share": by_joint[robot.joint_names[0]] / every
        if robot.rolling_hip and every > 0 else None,
        "saturated_ticks": run.saturated_ticks,
        "measured_energy_j": s.get("energy_j"),
        "measured_energy_cost_j_per_m": measured,
        "measured_whole_cycles": s.get("whole_cycles"),
        "distance_source": s.get("distance_source"),
        "predicted_energy_cost_j_per_m": predicted,
        "predicted_energy_per_cycle_j": pred.get("robot_energy_per_cycle_j"),
        "measured_over_predicted": _ratio(measured, predicted),
        "samples_used": s.get("samples_used"), "samples_rejected": s.get("samples_rejected"),
        **_supply(s, pred),
        **_steady(result.cycles, predicted, pred.get("supply_energy_cost_j_per_m")),
        "cycles": result.cycles,
    }


def _ratio(measured, predicted) -> float:
    ok = measured is not None and math.isfinite(measured) and predicted
    return measured / predicted if ok else float("nan")


def _steady(cycles, predicted: float, predicted_supply) -> dict:
    """The steady walk (``analysis.steady``: the whole cycles after the start-up ones) against
    the model, which predicts a steady walk; the ``measured_*`` figures cover every whole
    cycle, as ``analyze`` of the bag does."""
    walk = steady_walk(cycles)
    if walk is None:
        return {"steady_cycles": 0, "settle_cycles": None, "steady_energy_cost_j_per_m": None,
                "steady_over_predicted": None, "steady_velocity_m_s": None,
                "steady_supply_energy_cost_j_per_m": None,
                "steady_over_predicted_supply": None}
    cost, supply = walk.energy_cost, walk.supply_energy_cost
    return {"steady_cycles": walk.cycles, "settle_cycles": walk.settle_cycles,
            "steady_energy_cost_j_per_m": cost,
            "steady_over_predicted": _ratio(cost, predicted),
            "steady_velocity_m_s": walk.velocity,
            "steady_supply_energy_cost_j_per_m": supply,
            "steady_over_predicted_supply": _ratio(supply, predicted_supply)}


def _supply(s: dict, pred: dict) -> dict:
    """The pump's side, measured from the twin's cylinder states by the analysis' own code and
    predicted by the model (robot.hydraulics)."""
    measured = s.get("supply_energy_cost_j_per_m")
    predicted = pred.get("supply_energy_cost_j_per_m")
    return {"supply_mode": s.get("supply_mode"),
            "measured_supply_energy_cost_j_per_m": measured,
            "predicted_supply_energy_cost_j_per_m": predicted,
            "measured_over_predicted_supply": _ratio(measured, predicted),
            "measured_hydraulic_efficiency": s.get("hydraulic_efficiency"),
            "predicted_hydraulic_efficiency": pred.get("hydraulic_efficiency"),
            "samples_beyond_supply": s.get("samples_beyond_supply")}


def leg_power(robot: RobotParameters, run: TwinRun, leg: Optional[str] = None,
              cycles: int = 5):
    """(t, measured power, model power) of one leg over the last ``cycles`` cycles, W.

    Measured: the sensor path (Eq. 42-44, 34, 35) on the twin's cylinder samples; model: the
    model's joint power along the same gait at the same times."""
    i = list(robot.leg_names).index(leg or robot.reference_leg)
    span = cycles * run.gait.gait_cycle
    sel = run.t >= max(run.t[-1] - span, 0.0)
    batch = process_batch(robot, run.t[sel], run.length[sel], run.force[sel])
    est = batch.estimate
    measured = est.power[:, i, :].sum(-1)
    state = GaitSchedule.of_segment(robot, run.segment()).state_at(est.t)
    mech, fric = joint_power(robot, state)
    return est.t, measured, (mech + fric)[:, i, :].sum(-1)


def plot_leg_power(robot: RobotParameters, run: TwinRun, path: pathlib.Path,
                   leg: Optional[str] = None, summary: Optional[dict] = None) -> None:
    """A figure like the paper's Fig. 12: measured and model power of one leg over 5 cycles."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    leg = leg or robot.reference_leg
    t, measured, model = leg_power(robot, run, leg)
    fig, ax = plt.subplots(figsize=(8, 3.8), dpi=110)
    ax.plot(t - t[0], measured, "-", lw=1.0, label=f"{leg.upper()} measured (physics twin)")
    ax.plot(t - t[0], model, "--", lw=1.2, label=f"{leg.upper()} model (Eq. 34)")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("power (W)")
    title = f"{leg.upper()} leg power over 5 cycles"
    if summary:
        title += (f": measured {summary['measured_energy_cost_j_per_m']:.0f} J/m, "
                  f"model {summary['predicted_energy_cost_j_per_m']:.0f} J/m")
    ax.set_title(title, fontsize=10)
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
