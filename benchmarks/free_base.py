"""The twin on its free base, against the rig: survival, speed, energy and the real-time factor.

    .venv/bin/python benchmarks/free_base.py [--seconds 60] [--energy-seconds 20] [--out F]
                                             [--config C] [--support MODEL]

Prints, for the twin walking free under its balance controller (physics/balance.py):
  * a survival table over the gait grid of issue 33 (beta 0.4-0.6, T 0.4-0.8 s, 0.5 and
    1.2 m/s of 2S/T): walked the whole ``--seconds`` or fell, and when; the speed against the
    support model's velocity law S/(beta T) (what the rig walks) and 2S/T;
  * at three gaits of 1 m/s, the rig against the free base over ``--energy-seconds``: joint and
    pump energy cost (the bag analysed as any bag), the rolling hips' share of the joint energy
    (the balance's work: the bus's trot holds them at 0) and the real-time factor of each;
  * a lateral push of ``--push`` N s at mid-run on the default gait: walked or fell.
Every walk's feed-forward is ``--support``'s (default: the config's ``support_model``, as the
bus's trajectory publisher sends it). Each figure is measured in this run; ``--out`` writes them
as JSON.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import sys
import tempfile

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from scalf_energy_ros.model.description.config import (gait_from_params, load_params,  # noqa: E402
                                                       robot_from_params, support_from_params)
from scalf_energy_ros.model.equations.support import law_velocity  # noqa: E402
from scalf_energy_ros.model.errors import ScalfError  # noqa: E402
from scalf_energy_ros.model.prediction.feasibility import check_feasible  # noqa: E402
from scalf_energy_ros.physics.measure import measure_gait  # noqa: E402
from scalf_energy_ros.physics.offline import run_twin  # noqa: E402
from scalf_energy_ros.physics.params import physics_from_params  # noqa: E402


def survival(robot, physics, gait, support, seconds):
    """One free-base walk: walked or fell, and its speed."""
    run = run_twin(robot, physics, gait, support, seconds)
    x = run.body_position[:, 0]
    travelled = float(x[-1] - x[0]) if x.size else 0.0
    return {"fell": run.fell, "fall_time_s": run.fall_time,
            "velocity_m_s": travelled / run.duration if run.duration > 0 else 0.0,
            "lateral_drift_m": float(run.body_position[-1, 1] - run.body_position[0, 1]),
            "real_time_factor": run.duration / run.wall_seconds}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="simulated seconds per walk")
    ap.add_argument("--energy-seconds", type=float, default=20.0,
                    help="simulated seconds of each rig/free energy comparison")
    ap.add_argument("--push", type=float, default=30.0, help="lateral impulse, N s")
    ap.add_argument("--out", type=pathlib.Path, default=None, help="write the figures as JSON")
    ap.add_argument("--config", type=pathlib.Path, default=None,
                    help="ros2-param YAML (default: the installed config/scalf.yaml)")
    ap.add_argument("--support", choices=("paper", "physical", "trunk"), default=None,
                    help="the feed-forward's support model (default: the config's)")
    args = ap.parse_args()
    params = load_params(args.config)
    robot, default = robot_from_params(params), gait_from_params(params)
    support = args.support or support_from_params(params)
    rig = physics_from_params(params).replace(base="rig")
    free = rig.replace(base="free")
    out = {"survival": [], "rig_vs_free": [], "push": None, "seconds": args.seconds,
           "support_model": support, "balance": dataclasses.asdict(free.balance)}

    print(f"survival on the free base, {args.seconds:g} s each (S = v T / 2), "
          f"{support} feed-forward, foot placement {free.balance.foot_placement} "
          f"(k_v {free.balance.lateral_velocity_gain:g} s):")
    print("  beta    T     v   |  result             velocity  law(S)      2S/T   drift y")
    for beta in (0.4, 0.5, 0.6):
        for cycle in (0.4, 0.6, 0.8):
            for speed in (0.5, 1.2):
                gait = default.replace(step_length=speed * cycle / 2, gait_cycle=cycle,
                                       duty_cycle=beta)
                row = {"duty_cycle": beta, "gait_cycle": cycle, "paper_velocity_m_s": speed,
                       "law_velocity_m_s": float(law_velocity(robot, support, gait))}
                try:
                    check_feasible(robot, gait, support)
                except ScalfError as exc:
                    row["infeasible"] = str(exc)
                    print(f"  {beta:.1f}  {cycle:.1f}  {speed:.1f}  |  infeasible: {str(exc)[:60]}")
                    out["survival"].append(row)
                    continue
                row.update(survival(robot, free, gait, support, args.seconds))
                result = ("walked" if row["fell"] is None
                          else f"fell at {row['fall_time_s']:.1f} s")
                print(f"  {beta:.1f}  {cycle:.1f}  {speed:.1f}  |  {result:<18} "
                      f"{row['velocity_m_s']:6.3f}    {row['law_velocity_m_s']:6.3f}   "
                      f"{speed:5.2f}  {row['lateral_drift_m']:+6.2f} m")
                out["survival"].append(row)

    print(f"\nrig against free base at 1 m/s (2S/T), {args.energy_seconds:g} s each:")
    print("  gait        base  |  J/m joints   J/m pump   rolling hips   velocity   RTF")
    with tempfile.TemporaryDirectory() as tmp:
        for name, gait in (("beta 0.5", default), ("beta 0.4", default.replace(duty_cycle=0.4)),
                           ("beta 0.6", default.replace(duty_cycle=0.6))):
            for base, physics in (("rig", rig), ("free", free)):
                _, s = measure_gait(robot, physics, gait, support, args.energy_seconds,
                                    pathlib.Path(tmp) / f"{name}-{base}", start=1.7e9)
                share = s["rolling_hip_share"]
                row = {"gait": name, "base": base, **{k: s[k] for k in (
                    "fell", "measured_energy_cost_j_per_m", "measured_supply_energy_cost_j_per_m",
                    "rolling_hip_share", "velocity_m_s", "real_time_factor", "joint_energy_j")}}
                out["rig_vs_free"].append(row)
                print(f"  {name:<10}  {base:<4}  |  {s['measured_energy_cost_j_per_m']:9.1f}  "
                      f"{s['measured_supply_energy_cost_j_per_m']:9.0f}   "
                      f"{100 * share:9.1f} %   {s['velocity_m_s']:7.3f}  "
                      f"{s['real_time_factor']:5.1f}x" + ("" if s["fell"] is None
                                                         else f"  fell: {s['fell']}"))
    run = run_twin(robot, free, default, support, args.energy_seconds, push_lateral=args.push)
    out["push"] = {"impulse_n_s": args.push, "fell": run.fell, "fall_time_s": run.fall_time}
    print(f"\nlateral push of {args.push:g} N s at {args.energy_seconds / 2:g} s, default gait: "
          + ("recovered, walked on" if run.fell is None else f"fell: {run.fell}"))
    if args.out:
        args.out.write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
