"""``scalf-energy optimize``: the gait of lowest energy cost at a given speed."""
from __future__ import annotations

from .common import add_config_option, dump_json, integer, number


def register(sub) -> None:
    """Add the sub-command."""
    p = sub.add_parser("optimize", help="the energy-optimal gait at a speed",
                       description="Minimise E_cost over T, H, H0 and beta (S follows from the "
                                   "speed) inside the bounds, subject to reachability and "
                                   "the cylinder stroke (scipy differential evolution).")
    p.add_argument("--velocity", type=number, required=True, metavar="V", help="m/s")
    p.add_argument("--bounds", action="append", default=[], metavar="NAME=lo:hi",
                   help="override a bound of config optimize.* (e.g. step_height=0.1:0.2)")
    p.add_argument("--support", choices=("paper", "physical"), default=None)
    p.add_argument("--json", action="store_true")
    p.add_argument("--seed", type=integer(0, 2 ** 32 - 1), default=1,
                   help="random seed of the optimiser (default 1)")
    add_config_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    """Optimise and print beside the paper's recommended gait."""
    from ..model.config import load_params, robot_from_params, support_from_params
    from ..model.energy import predict_energy
    from ..model.params import Gait
    from ..studies import paper_data
    from ..studies.optimize import bounds_from_params, optimize_gait, parse_bounds
    params = load_params(args.config)
    robot = robot_from_params(params)
    support = args.support or support_from_params(params)
    bounds = parse_bounds(args.bounds, bounds_from_params(params))
    opt = optimize_gait(robot, args.velocity, bounds, support, seed=args.seed)
    rec_gait = Gait(**paper_data.RECOMMENDED_GAIT)
    rec = predict_energy(robot, rec_gait, support).as_dict()
    best = opt.prediction
    if args.json:
        dump_json({**{k: best[k] for k in ("step_length", "gait_cycle", "step_height",
                                           "standing_height", "duty_cycle", "velocity_m_s",
                                           "energy_cost_j_per_m", "stance_energy_j",
                                           "swing_energy_j", "total_energy_j", "mean_power_w",
                                           "cost_of_transport")},
                   "support_model": support, "bounds": bounds,
                   "evaluations": opt.evaluations, "generations": opt.generations,
                   "converged": opt.converged,
                   "paper_recommended": {k: rec[k] for k in (
                       "step_length", "gait_cycle", "step_height", "standing_height",
                       "duty_cycle", "velocity_m_s", "energy_cost_j_per_m", "stance_energy_j",
                       "swing_energy_j", "total_energy_j")}})
        return 0
    print(f"energy-optimal gait at {args.velocity:g} m/s ({support} support model, "
          f"{opt.evaluations} model evaluations, {opt.generations} generations)")
    print(f"{'':24} {'optimum':>10} {'paper Sec. 5.3':>15}")
    for key, label in (("step_length", "S (m)"), ("gait_cycle", "T (s)"),
                       ("step_height", "H (m)"), ("standing_height", "H0 (m)"),
                       ("duty_cycle", "beta"), ("velocity_m_s", "velocity (m/s)"),
                       ("stance_energy_j", "stance J/cycle"), ("swing_energy_j", "swing J/cycle"),
                       ("total_energy_j", "total J/cycle"), ("mean_power_w", "mean power W"),
                       ("energy_cost_j_per_m", "E_cost J/m")):
        print(f"{label:24} {best[key]:10.4g} {rec[key]:15.4g}")
    print("bounds: " + ", ".join(f"{k} {lo:g}..{hi:g}" for k, (lo, hi) in bounds.items()))
    return 0
