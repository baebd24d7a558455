"""``scalf-energy sweep``: energies over one or two gait parameters (one model call)."""
from __future__ import annotations

import csv
import sys

from .common import GAIT_OPTIONS, add_config_option, dump_json, fail, integer, load


def register(sub) -> None:
    """Add the sub-command."""
    p = sub.add_parser("sweep", help="energy over one or two gait parameters",
                       description="One vectorised model call over a grid; two --param give a "
                                   "2-D sweep and a heat map. Infeasible gaits are marked.")
    p.add_argument("--param", action="append", required=True, metavar="NAME",
                   help="step_length, gait_cycle, step_height, standing_height or duty_cycle")
    p.add_argument("--values", dest="specs", action="append", default=[], metavar="a,b,c",
                   type=lambda v: ("values", v), help="values of the --param in the same place")
    p.add_argument("--range", dest="specs", action="append", metavar="start:stop:step",
                   type=lambda v: ("range", v), help="start:stop:step (stop included)")
    p.add_argument("--fixed", action="append", default=[], metavar="NAME=V",
                   help="other parameters (default: config)")
    p.add_argument("--support", choices=("paper", "physical"), default=None)
    p.add_argument("--plot", metavar="FILE", help="PNG: bars + E_cost (1-D) or heat map (2-D)")
    out = p.add_mutually_exclusive_group()
    out.add_argument("--json", action="store_true")
    out.add_argument("--csv", action="store_true")
    p.add_argument("--samples", type=integer(100, 100_000), default=400,
                   help="samples per cycle (default 400)")
    add_config_option(p)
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
    from ..model.params import GAIT_PARAMETER_NAMES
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
    robot, base, support = load(args)
    try:
        grid = _grid(args)
    except ValueError as exc:
        return fail(str(exc))
    bar, close = _bar(int(__import__("numpy").prod([v.size for v in grid.values()])))
    try:
        result = sweep(robot, base, grid, support, samples_per_cycle=args.samples, progress=bar)
    finally:
        close()
    rows = result.rows()
    if args.json:
        dump_json(rows)
    elif args.csv:
        w = csv.DictWriter(sys.stdout, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    else:
        names = result.params
        print(" | ".join(f"{n:>15}" for n in names) + " | stance J | swing J | total J | "
              "E_cost J/m | feasible")
        for r in rows:
            vals = " | ".join(f"{r[n]:>15g}" for n in names)
            if r["feasible"]:
                print(f"{vals} | {r['stance_energy_j']:8.2f} | {r['swing_energy_j']:7.2f} | "
                      f"{r['total_energy_j']:7.2f} | {r['energy_cost_j_per_m']:10.2f} | yes")
            else:
                print(f"{vals} | {'-':>8} | {'-':>7} | {'-':>7} | {'-':>10} | no: {r['reason']}")
    if args.plot:
        from ..plots.studies import plot_sweep_1d, plot_sweep_2d
        (plot_sweep_1d if len(result.params) == 1 else plot_sweep_2d)(result, args.plot)
        if not (args.json or args.csv):
            print(f"wrote {args.plot}")
    return 0


def _bar(total: int):
    from tqdm import tqdm
    bar = tqdm(total=total, unit="gait", disable=None if total > 2000 else True, leave=False,
               file=sys.stderr)

    def update(done, _total):
        bar.update(done - bar.n)

    return update, bar.close
