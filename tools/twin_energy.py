"""Where the twin's reference-leg energy goes, against the model, at one gait (issue: a twin true
to the real robot's one measurement, Sec. 5.1: the RF leg's 393.69 J in 5 cycles).

    python tools/twin_energy.py [--config C ...] [--seconds 8] [--cycles 5] [--support paper]
                                [--trunk-mass KG] [--kp NM_PER_RAD] [--kd NMS_PER_RAD]
                                [--contact-time-constant S] [--sample-rate HZ]
                                [--feedforward-gain G] [--plot FILE]

Walks the config's gait on the twin (rig, the default sensor noise), reads the last ``--cycles``
whole cycles through the package's sensor path (what ``analyze`` measures), and prints for the
reference leg: its energy against the model's (the same gait, the schedule's torques and
velocities through Eq. 34-35), split by stance and swing and by joint, then by tenths of the
leg's cycle; and the feet's ground forces (mean x and z) by tenths. The options change the twin
(and, for the trunk's mass, the model with it): a sensitivity study, nothing is written.
``--sample-rate`` reads the twin's sensors as the paper recorded its robot's (80 Hz, Sec. 5.1):
every sample nearest a tick of that rate, the central difference and each sample's own torque.
``--plot`` draws what the paper's Figures 10-12 show of its robot, the reference leg's joint
angles, torques and power over the cycles, the twin's (through the sensor path) against the
model's; the shapes are also printed as correlations.
"""
from __future__ import annotations

import argparse
import math
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from scalf_energy_ros.cli.common import writable  # noqa: E402
from scalf_energy_ros.model.description.config import (gait_from_params, load_params,  # noqa: E402
                                                       robot_from_params)
from scalf_energy_ros.model.description.params import validate_support_model  # noqa: E402
from scalf_energy_ros.model.errors import ScalfError  # noqa: E402
from scalf_energy_ros.model.prediction.energy import joint_power  # noqa: E402
from scalf_energy_ros.model.sensing.rules import SensorPathConfig  # noqa: E402
from scalf_energy_ros.model.sensing.sensors import process_batch  # noqa: E402
from scalf_energy_ros.monitor.schedule import GaitSchedule  # noqa: E402
from scalf_energy_ros.physics.offline import run_twin  # noqa: E402
from scalf_energy_ros.physics.params import physics_from_params  # noqa: E402

LENGTH_NOISE, FORCE_NOISE = 1e-5, 20.0     # the twin's default sensor noise (simulate's)


def _energy(power, dt, mask):
    """Energy per cycle of each joint over the samples in ``mask``."""
    return (power[mask] * dt[mask, None]).sum(0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", type=pathlib.Path, action="append",
                    help="repeatable: a complete config, then overlays (config/twins/)")
    ap.add_argument("--seconds", type=float, default=8.0)
    ap.add_argument("--cycles", type=int, default=5)
    ap.add_argument("--support", default="paper")
    ap.add_argument("--trunk-mass", type=float, help="kg (the twin's and the model's)")
    ap.add_argument("--kp", type=float, help="N m/rad, every joint")
    ap.add_argument("--kd", type=float, help="N m s/rad, every joint")
    ap.add_argument("--contact-time-constant", type=float, help="s")
    ap.add_argument("--feedforward-gain", type=float,
                    help="the share of the feed-forward the servo loops add, 0-1")
    ap.add_argument("--plot", type=pathlib.Path, metavar="FILE",
                    help="PNG: the reference leg's angles, torques and power, twin and model")
    ap.add_argument("--sample-rate", type=float,
                    help="Hz: read the sensors at this rate (the paper's robot: 80), not the twin's")
    args = ap.parse_args(argv)
    try:
        params = dict(load_params(args.config))
        # the changes go into the config's parameters, so its own rules check them
        for key, value in (("robot.body_mass", args.trunk_mass),
                           ("physics.contact_time_constant", args.contact_time_constant),
                           ("physics.feedforward_gain", args.feedforward_gain)):
            if value is not None:
                params[key] = value
        for key, value in (("physics.kp", args.kp), ("physics.kd", args.kd)):
            if value is not None:
                params[key] = [value] * len(params[key])
        robot, gait = robot_from_params(params), gait_from_params(params)
        physics = physics_from_params(params)
        validate_support_model(args.support)
        rate = args.sample_rate
        if rate is not None and not (math.isfinite(rate) and 10.0 <= rate <= physics.control_rate):
            raise ScalfError(f"--sample-rate {rate:g}: from 10 Hz to the twin's "
                             f"{physics.control_rate:g} Hz")
        why = writable(args.plot) if args.plot is not None else ""   # before the walk
        if why:
            raise ScalfError(f"cannot write {args.plot}: {why}")
        if not 0.0 < args.seconds <= 600.0 or not 1 <= args.cycles <= args.seconds / gait.gait_cycle - 1:
            raise ScalfError(f"--cycles {args.cycles} whole cycles of {gait.gait_cycle:g} s do not "
                             f"fit in --seconds {args.seconds:g} (at most 600) after the first")
    except ScalfError as exc:
        print(f"twin_energy: error: {exc}", file=sys.stderr)
        return 2
    run = run_twin(robot, physics, gait, args.support, args.seconds,
                   length_noise=LENGTH_NOISE, force_noise=FORCE_NOISE)
    if run.fell:
        print(f"the twin fell at {run.fall_time:.2f} s: {run.fell}")
        return 1
    period, n = gait.gait_cycle, args.cycles
    end = np.floor((run.duration + 1e-9) / period) * period      # whole cycles of the RF leg
    start = end - n * period
    keep = (run.t >= start - 1e-9) & (run.t <= end + 1e-9)
    sensing = SensorPathConfig()
    if args.sample_rate is not None:          # the samples nearest each tick of the slower rate
        ticks = np.arange(start, end + 1e-9, 1.0 / args.sample_rate)
        nearest = np.unique(np.clip(np.searchsorted(run.t, ticks), 0, run.t.size - 1))
        keep = np.zeros_like(keep)
        keep[nearest] = True
        sensing = SensorPathConfig(derivative_half_window=1, torque_half_window=0,
                                   fit_half_width=1.5 / args.sample_rate,
                                   torque_half_width=0.5 / args.sample_rate)
    est = process_batch(robot, run.t[keep], run.length[keep], run.force[keep], sensing).estimate
    t, dt = est.t, np.gradient(est.t)
    leg = robot.reference_index
    twin = est.power[:, leg, :]
    state = GaitSchedule(robot, gait, args.support, 0.0).state_at(t)
    mech, fric = joint_power(robot, state)
    model = (mech + fric)[:, leg, :]
    phase = np.mod(t / period, 1.0)            # the reference leg's phase (offset 0)
    stance = phase <= gait.duty_cycle
    names = robot.joint_names
    x = run.body_position[:, 0]
    print(f"{robot.reference_leg.upper()} leg, {n} cycles of {gait} on the twin "
          f"(trunk {robot.body_mass:g} kg, kp {physics.kp}, kd {physics.kd}, feed-forward "
          f"{physics.feedforward_gain:g}, contact "
          f"{physics.contact_time_constant:g} s; {(x[-1] - x[0]) / run.duration:.3f} m/s; sensors "
          f"at {args.sample_rate or physics.control_rate:g} Hz)")
    total_twin = float(_energy(twin, dt, np.ones_like(stance)).sum())
    total_model = float(_energy(model, dt, np.ones_like(stance)).sum())
    print(f"  energy: twin {total_twin:.1f} J ({total_twin / (n * period):.1f} W), model "
          f"{total_model:.1f} J; the real robot 393.69 J over 5 cycles (Sec. 5.1)")
    for label, mask in (("stance", stance), ("swing", ~stance)):
        a, b = _energy(twin, dt, mask) / n, _energy(model, dt, mask) / n
        joints = ", ".join(f"{j} {u:.1f}/{v:.1f}" for j, u, v in zip(names, a, b))
        print(f"  {label} per cycle, twin/model J: {a.sum():.1f}/{b.sum():.1f} ({joints})")
    pitch = robot.sagittal
    shapes = [(f"{j} {q}", np.corrcoef(a, b)[0, 1]) for q, twin_q, model_q in (
        ("angle", est.theta, state.theta), ("torque", est.torque, state.torque))
        for j, a, b in zip(names[pitch], twin_q[:, leg, pitch].T, model_q[:, leg, pitch].T)]
    shapes.append(("power", np.corrcoef(twin.sum(1), model.sum(1))[0, 1]))
    print("  shapes, twin against model (correlation over the cycles): "
          + ", ".join(f"{name} {r:.2f}" for name, r in shapes))
    print("  by tenth of the cycle, twin/model J per cycle:")
    tenth = np.minimum((phase * 10).astype(int), 9)
    for k in range(10):
        mask = tenth == k
        a, b = _energy(twin, dt, mask).sum() / n, _energy(model, dt, mask).sum() / n
        print(f"    {k / 10:.1f}-{(k + 1) / 10:.1f}: {a:6.1f} / {b:6.1f}")
    body = (run.body_t >= start - 1e-9) & (run.body_t < end - 1e-9)
    tenth = np.minimum((np.mod(run.body_t[body] / period, 1.0) * 10).astype(int), 9)
    feet = run.foot_force[body]
    print("  ground force on each foot by tenth, mean x / z N (" + ", ".join(robot.leg_names)
          + "):")
    for k in range(10):
        f = feet[tenth == k].mean(0)
        print(f"    {k / 10:.1f}-{(k + 1) / 10:.1f}: "
              + "  ".join(f"{fx:6.0f}/{fz:5.0f}" for fx, fz in f[:, [0, 2]]))
    if args.plot is not None:
        why = _plot(args.plot, robot, t, est, state, twin.sum(1), model.sum(1), physics)
        if why:
            print(f"twin_energy: error: {why}", file=sys.stderr)
            return 2
        print(f"  wrote {args.plot}")
    return 0


def _plot(path, robot, t, est, state, twin_power, model_power, physics):
    """The reference leg's pitch joints' angles and torques, and its power: twin and model.
    Returns why the file could not be written (None once it is)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    leg, pitch = robot.reference_index, robot.sagittal
    names = robot.joint_names[pitch]
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for ax, twin_q, model_q, unit in ((axes[0], est.theta, state.theta, "angle, rad"),
                                      (axes[1], est.torque, state.torque, "torque, N m")):
        for k, name in enumerate(names):
            line, = ax.plot(t, twin_q[:, leg, pitch][:, k], label=f"{name}, twin")
            ax.plot(t, model_q[:, leg, pitch][:, k], "--", color=line.get_color(),
                    label=f"{name}, model")
        ax.set_ylabel(unit)
    axes[2].plot(t, twin_power, label="twin (sensor path)")
    axes[2].plot(t, model_power, "--", label="model (Eq. 34)")
    axes[2].set_ylabel("leg power, W")
    axes[2].set_xlabel("time, s")
    axes[0].set_title(f"{robot.reference_leg.upper()} leg: feed-forward gain "
                      f"{physics.feedforward_gain:g}, kp {list(physics.kp)}, kd {list(physics.kd)}")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    try:
        fig.savefig(path, dpi=80)
    except OSError as exc:
        return f"cannot write {path}: {exc.strerror}"
    finally:
        plt.close(fig)
    return None


if __name__ == "__main__":
    raise SystemExit(main())
