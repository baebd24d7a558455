"""Model speed: one gait cycle at 1 kHz, a 10,000-gait sweep, 1-D/2-D sweep throughput.

Baseline, measured in the same run: the same joint torques from Pinocchio's RNEA called per
sample in a Python loop (the way a per-sample implementation would compute them). Figures are
medians of repeated runs; the ratios are the result, the absolute times depend on the machine.

    .venv/bin/python benchmarks/model.py [--quick] [--support trunk|physical|paper]
"""
from __future__ import annotations

import argparse
import pathlib
import sys
import statistics
import time

import numpy as np

from scalf_energy_ros.model import SUPPORT_MODELS, load_config, predict_energy
from scalf_energy_ros.model.prediction.energy import cycle_quadrature
from scalf_energy_ros.model.equations.limits import feasibility
from scalf_energy_ros.model.prediction.robot_model import robot_state


def median_time(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def pinocchio_loop(robot, state, n_samples: int) -> float:
    """Seconds for RNEA per sample and per leg over the first ``n_samples`` of ``state``."""
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests"))
    from pinocchio_leg import build_leg, rnea   # the tests' independent reference
    model, data, knee = build_leg(robot.leg, robot.gravity)
    pitch = robot.sagittal                      # the joints the paper's dynamics covers
    theta = state.theta[..., pitch].reshape(-1, 2)[:n_samples]
    qd = state.theta_dot[..., pitch].reshape(-1, 2)[:n_samples]
    qdd = state.theta_ddot[..., pitch].reshape(-1, 2)[:n_samples]
    force = state.foot_force.reshape(-1, 2)[:n_samples]
    start = time.perf_counter()
    for i in range(n_samples):
        rnea(model, data, knee, robot.leg, theta[i], qd[i], qdd[i], force[i])
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repetitions")
    parser.add_argument("--support", choices=SUPPORT_MODELS, default=None,
                        help="the support model (default: the config's)")
    args = parser.parse_args()
    repeat = 3 if args.quick else 7
    robot, gait, support = load_config()
    support = args.support or support
    print(f"support model: {support}")

    # 1. one cycle at 1 kHz: T = 0.5 s -> 500 samples, all four legs
    n_cycle = int(round(gait.gait_cycle * 1000))
    t_cycle = median_time(lambda: predict_energy(robot, gait, support,
                                                 samples_per_cycle=n_cycle), repeat * 5)
    phase, _ = cycle_quadrature(robot, gait, n_cycle)
    state = robot_state(robot, gait, phase, support)
    n_leg_samples = state.foot_force.reshape(-1, 2).shape[0]
    t_pin_cycle = statistics.median(pinocchio_loop(robot, state, n_leg_samples)
                                    for _ in range(repeat))
    print(f"one gait cycle at 1 kHz ({n_cycle} samples x 4 legs)")
    print(f"  scalf_energy_ros predict (whole energy model): {1e3 * t_cycle:8.2f} ms")
    print(f"  baseline: Pinocchio RNEA per sample, torques only: {1e3 * t_pin_cycle:8.2f} ms")
    print(f"  ratio baseline / ours: {t_pin_cycle / t_cycle:6.1f} x")

    # 2. a 10,000-gait sweep at 200 samples per cycle
    n_gaits, spc = 10_000, 200
    sweep = gait.replace(step_length=np.linspace(0.15, 0.5, n_gaits))
    t_sweep = median_time(lambda: predict_energy(robot, sweep, support, samples_per_cycle=spc,
                                                 check=False), max(1, repeat // 2))
    sub = gait.replace(step_length=np.linspace(0.15, 0.5, 20))
    phase, _ = cycle_quadrature(robot, sub, spc)
    sub_state = robot_state(robot, sub, phase, support)
    n_sub = sub_state.foot_force.reshape(-1, 2).shape[0]
    t_pin_sub = pinocchio_loop(robot, sub_state, n_sub)
    per_sample = t_pin_sub / n_sub
    total_leg_samples = n_gaits * phase.shape[-1] * 4
    t_pin_sweep = per_sample * total_leg_samples
    print(f"\nsweep of {n_gaits} gaits at {spc} samples per cycle")
    print(f"  scalf_energy_ros predict (one call): {t_sweep:8.2f} s  "
          f"({n_gaits / t_sweep:,.0f} gaits/s)")
    print(f"  baseline: Pinocchio RNEA loop, {1e6 * per_sample:.1f} us per leg-sample measured "
          f"on {n_sub} samples, x {total_leg_samples:,} leg-samples: {t_pin_sweep:8.1f} s")
    print(f"  ratio baseline / ours: {t_pin_sweep / t_sweep:6.1f} x")
    t_rule = median_time(lambda: feasibility(robot, sweep), max(1, repeat // 2))
    print(f"  of which the feasibility rule's kinematic pass: {t_rule:8.2f} s "
          f"({100 * t_rule / t_sweep:.0f} %; the force limit is judged on the integration's "
          "own peaks, each gait integrated once)")

    # 3. sweep throughput, 1-D and 2-D (100 x 100)
    one_d = gait.replace(duty_cycle=np.linspace(0.2, 0.8, 1000))
    t1 = median_time(lambda: predict_energy(robot, one_d, support, samples_per_cycle=spc,
                                            check=False), repeat)
    two_d = gait.replace(step_length=np.linspace(0.15, 0.5, 100)[:, None],
                         gait_cycle=np.linspace(0.4, 1.0, 100)[None, :])
    t2 = median_time(lambda: predict_energy(robot, two_d, support, samples_per_cycle=spc,
                                            check=False), max(1, repeat // 2))
    print(f"\nsweep throughput at {spc} samples per cycle")
    print(f"  1-D, 1000 duty cycles:            {1000 / t1:10,.0f} gaits/s ({t1:.2f} s)")
    print(f"  2-D, 100 x 100 (S x T):           {10000 / t2:10,.0f} gaits/s ({t2:.2f} s)")


if __name__ == "__main__":
    main()
