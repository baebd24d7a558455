"""``scalf-energy simulate``: the trajectory and the MuJoCo twin in one process, faster than real
time, into a rosbag2 bag and a report of measured against predicted energy."""
from __future__ import annotations

import math
import sys
import time

from ..bag.storage import STORAGES
from .common import (add_config_option, add_gait_options, add_out_option, add_supply_option,
                     dump_json, fail, integer, json_text, load, maybe, number, output_directory,
                     ruled, seconds)
from ..model.ranges import RANGES
from .progress import terminal_bar

MAX_PUSH = 1000.0     # N s: a 225 kg robot at 4.4 m/s sideways; beyond it is no push but a crash
PRESSURE_NOISE = 5e4  # Pa: the chamber transducers' noise, 0.25 % of a 0-21 MPa span
OWN = ("bag", "simulate.json", "simulate_power.png")     # what --overwrite replaces


def register(sub) -> None:
    """Add the sub-command."""
    p = sub.add_parser("simulate", help="walk a gait on the MuJoCo physics twin (no DDS), "
                                        "record its bag, compare with the model",
                       description="The trajectory and the MuJoCo twin in one process, faster than "
                                   "real time, into a rosbag2 bag and a report of measured "
                                   "against predicted energy, at the joints and at the pump.")
    add_gait_options(p)
    add_config_option(p)
    add_supply_option(p)
    p.add_argument("--duration", type=seconds(0.0, 3600.0, open_low=True), default=20.0,
                   metavar="S", help="simulated seconds (default 20)")
    add_out_option(p, "directory for the bag, simulate.json and simulate_power.png",
                   required=True)
    add_twin_options(p)
    p.add_argument("--storage", choices=STORAGES, default="mcap",
                   help="storage of the bag (default mcap)")
    p.add_argument("--push-lateral", type=number, default=0.0, metavar="IMPULSE",
                   help="push the trunk sideways at mid-run with this impulse, N s (+: to "
                        "its left; spread over 0.1 s; --free-base only)")
    p.add_argument("--pressure-noise", type=number, default=PRESSURE_NOISE, metavar="PA",
                   help="std of the chamber pressure sensors' noise, Pa, with --seals (default "
                        f"{PRESSURE_NOISE:g}: 0.25 %% of a 21 MPa transducer's span)")
    p.add_argument("--seals", action="store_true",
                   help="give the cylinders the config's seals (Eq. 35) and record the chambers' "
                        "pressures and the supply's flow (scalf/hydraulic_state; "
                        "docs/physics.md), which calibrate fits friction and leakage from")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    """Simulate, record, analyse; 0 when the robot walked the whole duration, 1 when it fell
    (the report says when), 2 for invalid input."""
    from ..model.prediction.feasibility import check_feasible
    robot, gait, support = load(args)
    check_feasible(robot, gait, support)
    physics, start, why = twin_setup(args)
    if why:
        return fail(why)
    from ..physics.params import check_against
    check_against(robot, physics)          # the twin's options and the robot agree, before output
    out = output_directory(args.out, args.overwrite, OWN)
    from ..physics.measure import measure_gait
    from ..physics.report import plot_leg_power
    progress, close = _progress(args.duration)
    try:
        result, summary = measure_gait(robot, physics, gait, support, args.duration, out / "bag",
                                       start=start, length_noise=args.length_noise,
                                       force_noise=args.force_noise, seed=args.seed,
                                       storage=args.storage, progress=progress,
                                       push_lateral=args.push_lateral,
                                       pressure_noise=args.pressure_noise, seals=args.seals,
                                       start_cycles=args.start_cycles)
    except KeyboardInterrupt:            # Ctrl-C: no half-written bag left behind
        close()
        import shutil
        shutil.rmtree(out / "bag", ignore_errors=True)
        print(f"scalf-energy: interrupted (simulate): the run was not finished, so no bag or "
              f"report was written into {out}", file=sys.stderr)
        return 130
    finally:
        close()
    (out / "simulate.json").write_text(json_text(summary))
    if result.duration >= 5 * gait.gait_cycle:
        plot_leg_power(robot, result, out / "simulate_power.png", summary=summary)
    if args.json:
        dump_json(summary)
    else:
        _print(summary)
    return 0 if result.fell is None else 1


def add_twin_options(p) -> None:
    """The twin's options, shared by ``simulate`` and ``sweep --measure physics``."""
    p.add_argument("--free-base", action="store_true",
                   help="a free (6 DoF) trunk instead of the sagittal rig")
    p.add_argument("--seed", type=integer(0, 2 ** 31 - 1), default=1,
                   help="seed of the sensor noise (default 1)")
    p.add_argument("--length-noise", type=number, default=1e-5, metavar="M",
                   help="std of the length sensors' noise, m (default 1e-5)")
    p.add_argument("--force-noise", type=number, default=20.0, metavar="N",
                   help="std of the force sensors' noise, N (default 20)")
    p.add_argument("--start-time", type=number, default=None, metavar="SEC",
                   help="stamp of the first sample, s since the epoch (default: now)")
    p.add_argument("--start-cycles", type=ruled("start_cycles"), default=None, metavar="N",
                   help="cycles over which the walk's stride grows from stepping in place, in "
                        f"{RANGES['start_cycles'].text()} (default: the config's start_cycles; "
                        "config/twins/free_base.yaml's 3 walks a free base through the "
                        "long-flight trots that 0 falls in)")


def twin_setup(args):
    """(physics parameters, start stamp, None) from the options, or (None, None, why);
    ``args.start_cycles`` becomes the config's where the option was not given."""
    from ..nodes.parameters import SCALF_PHYSICS_SIM, by_name
    from ..model.description.config import load_params, start_cycles_from_params
    from ..physics.params import physics_from_params
    params = load_params(args.config)
    physics = physics_from_params(params)
    if args.start_cycles is None:
        args.start_cycles = start_cycles_from_params(params)
    if args.free_base:
        physics = physics.replace(base="free")
    push = getattr(args, "push_lateral", 0.0)
    if not math.isfinite(push) or abs(push) > MAX_PUSH:
        return None, None, (f"--push-lateral must be a finite impulse of at most {MAX_PUSH:g} "
                            f"N s, not {push}")
    if push and physics.base != "free":
        return None, None, ("--push-lateral pushes a free trunk sideways: the rig holds it "
                            "(add --free-base)")
    noises = ("length_noise", "force_noise") + (("pressure_noise",)
                                                 if hasattr(args, "pressure_noise") else ())
    for name in noises:                              # the node's ranges, stated once
        why = by_name(SCALF_PHYSICS_SIM)[name].check(getattr(args, name))
        if why is not None:
            return None, None, f"--{name.replace('_', '-')}: {why}"
    start = float(int(time.time())) if args.start_time is None else float(args.start_time)
    if not 0.0 <= start <= 4e9:
        return None, None, f"--start-time must lie in [0, 4e9] s, not {start}"
    return physics, start, None


def _progress(total: float):
    bar = terminal_bar(total=round(total, 1), unit="sim s", desc="twin",
                       bar_format="{desc}: {n:.1f}/{total:.1f} sim s {rate_fmt}")

    def update(t: float) -> None:
        bar.n = round(t, 1)
        bar.refresh()

    return update, bar.close


def _print(s: dict) -> None:
    g = s["gait"]
    print(f"physics twin ({s['twin']['base']}): S={g['step_length']:g} m  T={g['gait_cycle']:g} s  "
          f"H={g['step_height']:g} m  H0={g['standing_height']:g} m  beta={g['duty_cycle']:g}  "
          f"support={s['support_model']}" + (
              f"  (from stepping in place over {s['twin']['start_cycles']:g} cycles)"
              if s["twin"].get("start_cycles") else ""))
    walked = "walked" if s["fell"] is None else f"fell at {s['fall_time_s']:.2f} s ({s['fell']})"
    print(f"  {walked}: {s['simulated_s']:.1f} s simulated in {s['wall_s']:.1f} s "
          f"({maybe(s['real_time_factor'], '{:.1f}')}x real time)")
    print(f"  distance {s['distance_m']:.2f} m, velocity {s['velocity_m_s']:.3f} m/s "
          f"(2S/T {s['velocity_paper_m_s']:.3f}, S/(beta T) {s['velocity_physical_m_s']:.3f})")
    print(f"  energy cost measured {maybe(s['measured_energy_cost_j_per_m'])} J/m, "
          f"predicted {maybe(s['predicted_energy_cost_j_per_m'])} J/m, "
          f"measured/predicted {maybe(s['measured_over_predicted'], '{:.3f}')}")
    print(f"  at the pump ({s['supply_mode']}): measured "
          f"{maybe(s['measured_supply_energy_cost_j_per_m'], '{:.0f}')} J/m, predicted "
          f"{maybe(s['predicted_supply_energy_cost_j_per_m'], '{:.0f}')} J/m, measured/predicted "
          f"{maybe(s['measured_over_predicted_supply'], '{:.3f}')}; hydraulic efficiency "
          f"{maybe(100 * (s['measured_hydraulic_efficiency'] or float('nan')), '{:.1f}')} % "
          f"measured, {maybe(100 * (s['predicted_hydraulic_efficiency'] or float('nan')), '{:.1f}')}"
          f" % predicted" + (f"; {s['samples_beyond_supply']} sample(s) beyond supply"
                            if s["samples_beyond_supply"] else ""))
    if s["steady_cycles"]:
        print(f"  steady walk ({s['steady_cycles']} whole cycles after the first "
              f"{s['settle_cycles']}): {maybe(s['steady_energy_cost_j_per_m'])} J/m at "
              f"{maybe(s['steady_velocity_m_s'], '{:.3f}')} m/s, measured/predicted "
              f"{maybe(s['steady_over_predicted'], '{:.3f}')}; at the pump "
              f"{maybe(s['steady_over_predicted_supply'], '{:.3f}')}")
    else:
        print("  steady walk: no whole cycle after the start-up ones (walk longer, --duration)")
    print(f"  bag: {s['bag']}")
