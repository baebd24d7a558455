"""``scalf-energy optimize``: the gait of lowest energy cost at a given speed."""
from __future__ import annotations

import sys

from .common import (add_config_option, add_supply_option, add_support_option, dump_json,
                     fail, integer, maybe, speed, with_supply_mode)
from .interrupts import interrupt_checkpoint
from .progress import terminal_bar


def register(sub) -> None:
    """Add the sub-command."""
    p = sub.add_parser("optimize", help="the energy-optimal gait at a speed",
                       description="Minimise E_cost over T, H, H0 and beta (S follows from the "
                                   "speed) inside the bounds, subject to reachability and "
                                   "the cylinder stroke (scipy differential evolution).")
    p.add_argument("--velocity", type=speed, required=True, metavar="V",
                   help="the commanded speed, m/s (> 0)")
    p.add_argument("--bounds", action="append", default=[], metavar="NAME=lo:hi",
                   help="override a bound of config optimize.*: NAME one of step_length, "
                        "gait_cycle, step_height, standing_height, duty_cycle (e.g. "
                        "step_height=0.1:0.2)")
    add_support_option(p, "support model, which sets S from the speed")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object (the optimum, the paper's gait, warnings and, "
                        "with --measure physics, the twin's measurement)")
    p.add_argument("--seed", type=integer(0, 2 ** 32 - 1), default=1,
                   help="random seed of the optimiser (default 1)")
    p.add_argument("--measure", choices=("model", "physics"), default="model",
                   help="'physics': also walk the optimum on the MuJoCo twin and print its "
                        "measured energy cost beside the predicted one (default model)")
    p.add_argument("--free-base", action="store_true",
                   help="with --measure physics: walk it on a free (6 DoF) trunk under the "
                        "twin's balance controller instead of the sagittal rig")
    p.add_argument("--objective", choices=("joint", "supply"), default="joint",
                   help="what to minimise: 'joint', the paper's E_cost at the joints (default), "
                        "or 'supply', the pump's (robot.hydraulics, --supply-mode)")
    add_supply_option(p)
    add_config_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    """Optimise and print beside the paper's recommended gait."""
    from ..model.description.config import load_params, robot_from_params, support_from_params
    from ..model.prediction.energy import predict_energy
    from ..model.description.params import Gait
    from ..studies import paper_data
    from ..studies.optimize import bounds_from_params, optimize_gait, parse_bounds
    params = load_params(args.config)
    robot = with_supply_mode(robot_from_params(params), args.supply_mode)
    support = args.support or support_from_params(params)
    bounds = parse_bounds(args.bounds, bounds_from_params(params))
    physics = None
    if args.measure == "physics":           # the twin's options judged before the search
        from ..physics.params import check_against, physics_from_params
        physics = physics_from_params(params)
        if args.free_base:
            physics = physics.replace(base="free")
        check_against(robot, physics)
    elif args.free_base:
        return fail("--free-base is for --measure physics (the twin's base)")
    from ..seek.validity import model_warnings
    update, close = _bar()
    interrupted_since = interrupt_checkpoint()    # one SciPy's import swallowed still stops

    def generation_done(n, total):
        update(n, total)
        interrupted_since()

    try:
        opt = optimize_gait(robot, args.velocity, bounds, support, seed=args.seed,
                            progress=generation_done, objective=args.objective)
    finally:
        close()
    rec_gait = Gait(**paper_data.RECOMMENDED_GAIT)
    rec_pred = predict_energy(robot, rec_gait, support, supply=True)
    rec = {**rec_pred.as_dict(), "supply": rec_pred.supply.as_dict()}
    rec["supply_energy_cost_j_per_m"] = rec["supply"]["supply_energy_cost_j_per_m"]
    best = dict(opt.prediction)
    best["supply_energy_cost_j_per_m"] = best["supply"]["supply_energy_cost_j_per_m"]
    warnings = model_warnings(opt.gait)
    measured = _measure(params, robot, physics, opt.gait, support, args.velocity) \
        if physics is not None and not opt.interrupted else None
    if args.json:
        dump_json({**{k: best[k] for k in ("step_length", "gait_cycle", "step_height",
                                           "standing_height", "duty_cycle", "velocity_m_s",
                                           "energy_cost_j_per_m", "stance_energy_j",
                                           "swing_energy_j", "total_energy_j", "mean_power_w",
                                           "cost_of_transport",
                                           "supply_energy_cost_j_per_m")},
                   "supply": best["supply"], "objective": args.objective,
                   "support_model": support, "bounds": bounds,
                   "evaluations": opt.evaluations, "generations": opt.generations,
                   "converged": opt.converged, "interrupted": opt.interrupted,
                   "paper_recommended": {k: rec[k] for k in (
                       "step_length", "gait_cycle", "step_height", "standing_height",
                       "duty_cycle", "velocity_m_s", "energy_cost_j_per_m", "stance_energy_j",
                       "swing_energy_j", "total_energy_j", "supply_energy_cost_j_per_m")},
                   "warnings": warnings, "measured": measured})
        return 130 if opt.interrupted else 0
    side = ("at the joints" if args.objective == "joint" else
            f"at the pump, {robot.hydraulics.supply_mode}")
    print(f"energy-optimal gait at {args.velocity:g} m/s ({side}; {support} support model, "
          f"{opt.evaluations} model evaluations, {opt.generations} generations)")
    print(f"{'':24} {'best so far' if opt.interrupted else 'optimum':>11} {'paper Sec. 5.3':>15}")
    for key, label in (("step_length", "S (m)"), ("gait_cycle", "T (s)"),
                       ("step_height", "H (m)"), ("standing_height", "H0 (m)"),
                       ("duty_cycle", "beta"), ("velocity_m_s", "velocity (m/s)"),
                       ("stance_energy_j", "stance J/cycle"), ("swing_energy_j", "swing J/cycle"),
                       ("total_energy_j", "total J/cycle"), ("mean_power_w", "mean power W"),
                       ("energy_cost_j_per_m", "energy cost J/m"),
                       ("supply_energy_cost_j_per_m", "pump's energy cost J/m")):
        print(f"{label:24} {_figure(best[key]):>11} {_figure(rec[key]):>15}")
    print("bounds: " + ", ".join(f"{k} {lo:g}..{hi:g}" for k, (lo, hi) in bounds.items()))
    if measured is not None:
        print(f"walked on the twin: measured {measured['energy_cost_j_per_m']:.1f} J/m at "
              f"{measured['velocity_m_s']:.3f} m/s against {best['energy_cost_j_per_m']:.1f} "
              f"J/m predicted ({measured['measured_over_predicted']:.2f}x; "
              f"{measured['status']}); at the pump "
              f"{maybe(measured['supply_energy_cost_j_per_m'], '{:.0f}')} J/m measured, "
              f"{maybe(measured['predicted_supply_energy_cost_j_per_m'], '{:.0f}')} J/m predicted")
    if args.objective == "supply" and robot.hydraulics.supply_mode == "fixed_displacement":
        print("scalf-energy: warning: with a fixed-displacement pump every gait at one speed "
              "costs the same at the pump (p_s x pump_flow / velocity): the supply objective "
              "cannot choose a gait", file=sys.stderr)
    advice = ("the twin's measurement above is the figure to trust" if measured is not None
              else "measure it ('--measure physics') or search on the robot ('scalf-energy tune')")
    for w in warnings:
        print(f"scalf-energy: warning: the model is known to be wrong here: {w}; {advice}",
              file=sys.stderr)
    if opt.interrupted:
        print(f"scalf-energy: interrupted after {opt.generations} generation(s): the gait above "
              "is the best found so far, not the optimum", file=sys.stderr)
        return 130
    return 0


def _bar():
    """Generations done of the differential evolution."""
    bar = terminal_bar(unit="generation", desc="optimize")

    def update(generation: int, total: int) -> None:
        bar.total = total
        bar.update(generation - bar.n)

    return update, bar.close


def _measure(params, robot, physics, gait, support, velocity) -> dict:
    """The optimum walked on the twin (``physics``: the rig or the free base), judged as the
    energy seeker judges a trial."""
    import tempfile
    import time
    from ..seek.evaluation import EvaluationRule
    from ..seek.seeker import Trial
    from ..seek.space import SearchSpace
    from ..seek.twin import TwinEvaluator
    from ..studies.optimize import bounds_from_params
    from ..model.description.config import start_cycles_from_params
    space = SearchSpace(robot, gait, bounds_from_params(params), velocity, support)
    with tempfile.TemporaryDirectory(prefix="scalf_optimize_") as tmp:
        twin = TwinEvaluator(robot, physics, space, EvaluationRule(),
                             tmp, start=float(int(time.time())),
                             start_cycles=start_cycles_from_params(params))
        trial = Trial(0, {}, gait, 1.0, "model")
        ev = twin.evaluate(trial)
    return {"energy_cost_j_per_m": ev.energy_cost, "velocity_m_s": ev.velocity,
            "predicted_energy_cost_j_per_m": trial.predicted_energy_cost,
            "measured_over_predicted": ev.energy_cost / trial.predicted_energy_cost
            if trial.predicted_energy_cost else float("nan"),
            "cycles": ev.cycles, "status": ev.status,
            "supply_energy_cost_j_per_m": ev.supply_energy_cost,     # the same cycles
            "predicted_supply_energy_cost_j_per_m": trial.predicted_supply_energy_cost,
            "base": physics.base, "rolling_hip_share": ev.details.get("rolling_hip_share")}


def _figure(value: float) -> str:
    """A table figure as people read it: four significant digits, never an exponent below a
    million (12,420 rather than 1.242e+04)."""
    value = float(value)
    if abs(value) >= 1000 and abs(value) < 1e6:
        return f"{value:,.0f}"
    return f"{value:.4g}"
