"""``scalf-energy sweep``: energies over one or two gait parameters (one model call)."""
from __future__ import annotations

import csv
import sys

from .common import (GAIT_OPTIONS, add_config_option, add_supply_option, add_support_option,
                     dump_json, fail, integer, load, maybe, seconds, speed, writable)
from .progress import terminal_bar
from .simulate import add_twin_options, twin_setup

TWIN_SECONDS = 10.0      # default simulated time a gait with --measure physics


def register(sub) -> None:
    """Add the sub-command."""
    p = sub.add_parser("sweep", help="energy over one or two gait parameters",
                       description="One vectorised model call over a grid; two --param give a "
                                   "2-D sweep and a heat map. Infeasible gaits are marked.")
    p.add_argument("--param", action="append", required=True, metavar="NAME",
                   help="step_length, gait_cycle, step_height, standing_height or duty_cycle")
    p.add_argument("--values", dest="specs", action="append", default=[], metavar="a,b,c",
                   type=lambda v: ("values", v),
                   help="the values of a --param: the first --values (or --range) is the first "
                        "--param's, the second the second's")
    p.add_argument("--range", dest="specs", action="append", metavar="start:stop:step",
                   type=lambda v: ("range", v), help="start:stop:step (stop included)")
    p.add_argument("--fixed", action="append", default=[], metavar="NAME=V",
                   help="other parameters (default: config)")
    p.add_argument("--velocity", type=speed, metavar="V",
                   help="hold the speed, m/s: each gait's step length is the support model's "
                        "velocity law solved for V (S = V beta T; paper: V T / 2), so the grid "
                        "compares gaits at one speed (not with step_length swept or fixed)")
    add_support_option(p)
    p.add_argument("--plot", metavar="FILE", help="PNG: bars + E_cost (1-D) or heat map (2-D)")
    out = p.add_mutually_exclusive_group()
    out.add_argument("--json", action="store_true", help="print the rows as one JSON list")
    out.add_argument("--csv", action="store_true", help="print the rows as CSV")
    p.add_argument("--samples", type=integer(100, 100_000), default=400,
                   help="samples per cycle (default 400, for speed over many gaits; predict "
                        "uses 2,000: the two differ by about 0.01 %%)")
    add_config_option(p)
    add_supply_option(p)
    twin = p.add_argument_group("measured on the physics twin (--measure physics)")
    twin.add_argument("--measure", choices=("model", "physics"), default="model",
                      help="physics: walk every feasible gait on the MuJoCo twin and put its "
                           "measured E_cost beside the model's (default: model only)")
    twin.add_argument("--duration", type=seconds(0.0, 600.0, open_low=True), default=None,
                      metavar="S", help=f"simulated seconds a gait (default {TWIN_SECONDS:g})")
    twin.add_argument("--bags", metavar="DIR",
                      help="keep each gait's bag under DIR (a new directory); default: discarded")
    add_twin_options(twin)
    p.set_defaults(func=run)


def _grid(args):
    """Pair each --param with its --values or --range, in the order given."""
    from ..studies.sweep import parse_values
    if len(args.specs) != len(args.param):
        raise ValueError(f"give one --values or --range per --param ({len(args.param)} "
                         f"--param, {len(args.specs)} value lists)")
    return {name: parse_values(v if kind == "values" else None, v if kind == "range" else None,
                               name)
            for name, (kind, v) in zip(args.param, args.specs)}


def run(args) -> int:
    """Sweep, print, plot."""
    from ..model.description.params import GAIT_PARAMETER_NAMES
    from ..model.prediction.energy import DEFAULT_SAMPLES_PER_CYCLE
    from ..studies.sweep import sweep
    for _, dest, _ in GAIT_OPTIONS:
        setattr(args, dest, None)
    for item in args.fixed:
        name, _, value = item.partition("=")
        if name not in GAIT_PARAMETER_NAMES:
            return fail(f"--fixed {item}: NAME must be one of {GAIT_PARAMETER_NAMES}")
        try:
            setattr(args, name, float(value))
        except ValueError:
            return fail(f"--fixed {item}: {value!r} is not a number")
    if args.velocity is not None and args.step_length is not None:
        return fail("--fixed step_length and --velocity: the speed sets the step length")
    robot, base, support = load(args)
    try:
        grid = _grid(args)
    except ValueError as exc:
        return fail(str(exc))
    if args.measure == "physics":
        return _run_physics(args, robot, base, support, grid)
    for flag in ("duration", "bags", "free_base", "start_time"):
        if getattr(args, flag) not in (None, False):
            return fail(f"--{flag.replace('_', '-')} is for --measure physics")
    bar, close = _bar(int(__import__("numpy").prod([v.size for v in grid.values()])))
    try:
        result = sweep(robot, base, grid, support, samples_per_cycle=args.samples, progress=bar,
                       velocity=args.velocity)
    finally:
        close()
    rows = result.rows()
    if _print_rows(args, rows):
        held = "" if args.velocity is None else f", S held to {args.velocity:g} m/s"
        print(f"model ({support} support{held}, {args.samples} samples a cycle; predict uses "
              f"{DEFAULT_SAMPLES_PER_CYCLE:,}), pump side for {robot.hydraulics.supply_mode}")
        print(" | ".join(f"{n:>15}" for n in result.params) + " | stance J | swing J | "
              "total J | E_cost J/m | supply J/m | hydr. eff. | feasible")
        for r in rows:
            vals = " | ".join(f"{r[n]:>15g}" for n in result.params)
            if r["feasible"]:
                print(f"{vals} | {r['stance_energy_j']:8.2f} | {r['swing_energy_j']:7.2f} | "
                      f"{r['total_energy_j']:7.2f} | {r['energy_cost_j_per_m']:10.2f} | "
                      f"{r['supply_energy_cost_j_per_m']:10.1f} | "
                      f"{100 * r['hydraulic_efficiency']:9.2f}% | yes")
            else:
                print(f"{vals} | {'-':>8} | {'-':>7} | {'-':>7} | {'-':>10} | {'-':>10} | "
                      f"{'-':>10} | no: {r['reason']}")
    if args.plot:
        from ..plots.studies import plot_sweep_1d, plot_sweep_2d
        (plot_sweep_1d if len(result.params) == 1 else plot_sweep_2d)(result, args.plot)
        if not (args.json or args.csv):
            print(f"wrote {args.plot}")
    return 0


def _print_rows(args, rows) -> bool:
    """JSON or CSV when asked (True: print the table instead)."""
    if args.json:
        dump_json(rows)
    elif args.csv:
        w = csv.DictWriter(sys.stdout, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return not (args.json or args.csv)


def _run_physics(args, robot, base, support, grid) -> int:
    """Each feasible gait walked on the twin; measured and predicted E_cost side by side."""
    import pathlib
    from ..analysis.steady import SETTLE_CYCLES
    from ..studies.physics_sweep import physics_sweep
    physics, start, why = twin_setup(args)
    if why:
        return fail(why)
    if args.plot:
        why = writable(pathlib.Path(args.plot))   # before minutes of simulation, not after
        if why:
            return fail(f"--plot {args.plot}: {why}")
    duration = TWIN_SECONDS if args.duration is None else args.duration
    keep = None
    if args.bags:
        keep = pathlib.Path(args.bags)
        if keep.exists() and (not keep.is_dir() or any(keep.iterdir())):
            return fail(f"--bags {keep}: exists and is not an empty directory")
        try:
            keep.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            return fail(f"--bags {keep}: {exc.strerror or exc}")
    bar = terminal_bar(total=1, unit="gait")

    def progress(done, total, label):
        bar.total = total
        bar.set_description_str(label or "done")
        bar.update(done - bar.n)

    try:
        result = physics_sweep(robot, physics, base, grid, support, duration, start=start,
                               keep_bags=keep, length_noise=args.length_noise,
                               force_noise=args.force_noise, seed=args.seed,
                               samples_per_cycle=args.samples, progress=progress,
                               velocity=args.velocity, start_cycles=args.start_cycles)
    finally:
        bar.close()
    rows = result.rows()
    if _print_rows(args, rows):
        print(f"measured on the MuJoCo twin ({result.base}, {result.duration:g} s a gait) and "
              f"predicted ({support} support model)")
        print(f"steady: the whole cycles after the first {SETTLE_CYCLES} (the start-up), "
              "as the model predicts them; measured: every whole cycle")
        print(" | ".join(f"{n:>15}" for n in result.params) + " | predicted J/m | measured J/m "
              "| measured/predicted | steady/predicted | velocity m/s | supply J/m predicted "
              "| measured | walked")
        for r in rows:
            vals = " | ".join(f"{r[n]:>15g}" for n in result.params)
            if not r["feasible"]:
                print(f"{vals} | {'-':>13} | {'-':>12} | {'-':>18} | {'-':>16} | {'-':>12} | "
                      f"{'-':>19} | {'-':>8} | infeasible: {r['reason']}")
                continue
            walked = "yes" if r["fell"] is None else f"fell at {r['fall_time_s']:.2f} s"
            print(f"{vals} | {r['energy_cost_j_per_m']:13.2f} | "
                  f"{maybe(r['measured_energy_cost_j_per_m']):>12} | "
                  f"{maybe(r['measured_over_predicted'], '{:.3f}'):>18} | "
                  f"{maybe(r['steady_over_predicted'], '{:.3f}'):>16} | "
                  f"{maybe(r['measured_velocity_m_s'], '{:.3f}'):>12} | "
                  f"{maybe(r['supply_energy_cost_j_per_m'], '{:.1f}'):>19} | "
                  f"{maybe(r['measured_supply_energy_cost_j_per_m'], '{:.1f}'):>8} | {walked}")
    if args.plot:
        from ..plots.studies import plot_physics_sweep
        plot_physics_sweep(result, args.plot)
        if not (args.json or args.csv):
            print(f"wrote {args.plot}")
    return 0


def _bar(total: int):
    bar = terminal_bar(total=total, unit="gait", disable=total <= 2000)

    def update(done, _total):
        bar.update(done - bar.n)

    return update, bar.close
