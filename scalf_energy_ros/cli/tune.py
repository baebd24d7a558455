"""``scalf-energy tune``: the gait that is cheapest on the twin, found by measuring it.

The energy seeker (:mod:`scalf_energy_ros.seek`) against the MuJoCo twin in this process,
faster than real time: every trial is walked, recorded and analysed like a bag of the robot.
"""
from __future__ import annotations

import pathlib
import sys
import time

from ..errors import ScalfError
from ..model.description.params import SUPPORT_MODELS, validate_support_model
from ..seek.evaluation import OBJECTIVES, EvaluationRule
from ..seek.seeker import DEFAULT_BUDGET
from ..seek.space import DEFAULT_PARAMS
from .common import (add_config_option, add_out_option, check_output_directory, config_names,
                     dump_json, fail, integer, output_directory, sigint_deferred, speed)
from .interrupts import interrupt_checkpoint
from .progress import on_terminal, terminal_bar

OWN = ("trials.csv", "trials.json", "best_gait.yaml", "convergence.png",
       "measured_vs_predicted.png", "bags")                # what --overwrite replaces
_RULE = EvaluationRule()     # the measurement's defaults, stated once (seek/evaluation.py)


def register(sub) -> None:
    """Add the sub-command."""
    p = sub.add_parser(
        "tune", help="find the gait of lowest measured energy cost at a speed, on the twin",
        description="Search T, beta, H and H0 at a commanded speed (S from the support model's "
                    "velocity law, corrected by the measured speed) by walking each candidate "
                    "on the MuJoCo twin and measuring its energy cost; the search is optuna's "
                    "TPE sampler, started from the configured gait and the model's optimum.")
    p.add_argument("--velocity", type=speed, required=True, metavar="V",
                   help="commanded speed, m/s")
    p.add_argument("--objective", choices=OBJECTIVES, default=_RULE.objective,
                   help="what is minimised: 'joint', the paper's energy at the joints, or "
                        "'supply', what the pump pays for the same cycles (the config's "
                        "robot.hydraulics; the model's starts are its supply optima) "
                        f"(default {_RULE.objective})")
    p.add_argument("--budget", type=integer(1, 10_000), default=DEFAULT_BUDGET, metavar="N",
                   help=f"gaits measured on the twin at most (default {DEFAULT_BUDGET})")
    p.add_argument("--params", default=DEFAULT_PARAMS, metavar="NAMES",
                   help="the searched parameters, of T, beta, H, H0 (default all four; the "
                        "others stay at the configured gait)")
    p.add_argument("--seed", type=integer(0, 2 ** 31 - 1), default=1,
                   help="seed of the search (default 1)")
    p.add_argument("--support", choices=SUPPORT_MODELS, default=None,
                   help="the support model: its velocity law turns the speed into S, its "
                        "feed-forward is what the twin tracks, its optima with and without "
                        "flight the search's next starts (default: the config's support_model)")
    p.add_argument("--settle-cycles", type=integer(0, 100), default=_RULE.settle_cycles,
                   metavar="N", help="whole cycles skipped after a gait starts (default "
                                     f"{_RULE.settle_cycles})")
    p.add_argument("--eval-cycles", type=integer(1, 1000), default=_RULE.eval_cycles,
                   metavar="N", help=f"whole cycles measured (default {_RULE.eval_cycles})")
    p.add_argument("--no-model-prior", action="store_true",
                   help="do not start from the model's optimum (only the configured gait)")
    p.add_argument("--free-base", action="store_true",
                   help="tune on the twin walking free under its balance controller instead of "
                        "on the sagittal rig (a fall is a failed trial, never the best)")
    p.add_argument("--keep-bags", action="store_true",
                   help="keep every trial's bag in OUT/bags (default: removed once measured)")
    add_out_option(p, "directory for trials.csv, trials.json, best_gait.yaml, convergence.png, "
                      "measured_vs_predicted.png (and bags/ with --keep-bags)", required=True)
    p.add_argument("--json", action="store_true",
                   help="print one JSON object: best_gait, measured_energy_cost_j_per_m, "
                        "measured_velocity_m_s, evaluations")
    add_config_option(p)
    p.add_argument("--twin-config", default=None, metavar="FILE", action="append",
                   help="the twin walks the robot and physics of this ros2-param YAML "
                        "(repeatable, later files winning, as --config), while "
                        "the model, the feed-forward and the measurement keep --config's: a "
                        "robot the model is wrong about (a payload, other seals, softer gains; "
                        "default: --config's)")
    p.set_defaults(func=run)


def run(args) -> int:
    """Search, write the results, print the best gait."""
    from ..model.description.config import (gait_from_params, load_params, robot_from_params,
                                            start_cycles_from_params)
    from ..physics.params import physics_from_params
    from ..seek import report
    from ..seek.evaluation import EvaluationRule
    from ..seek.seeker import EnergySeeker
    from ..seek.priors import model_priors
    from ..seek.space import SearchSpace, parse_params
    from ..seek.twin import TwinEvaluator
    from ..studies.optimize import bounds_from_params
    params = load_params(args.config)
    robot, base = robot_from_params(params), gait_from_params(params)
    physics = physics_from_params(params)
    twin_robot = None
    if args.twin_config is not None:          # the robot that walks, not the one modelled
        twin_params = load_params(args.twin_config)
        twin_robot, physics = robot_from_params(twin_params), physics_from_params(twin_params)
        if twin_robot.actuator_names != robot.actuator_names:
            return fail(f"--twin-config {config_names(args.twin_config)}: its cylinders "
                        f"{list(twin_robot.actuator_names)} are not --config's "
                        f"{list(robot.actuator_names)}")
    if args.free_base:
        physics = physics.replace(base="free")
    from ..physics.params import check_against
    check_against(robot, physics)                 # before any trial: one line, exit 2
    if twin_robot is not None:
        check_against(twin_robot, physics)
    support = args.support or validate_support_model(str(params["support_model"]))
    space = SearchSpace(robot, base, bounds_from_params(params), args.velocity, support,
                        parse_params(args.params))
    if not space.reachable():
        return fail(f"no feasible gait reaches {args.velocity:g} m/s inside the config's "
                    f"optimize box (step length {space.bounds['step_length']} m): no search")
    check_output_directory(args.out, args.overwrite)   # before the model's search, not after
    priors = [("config", {n: float(getattr(base, n)) for n in space.params})]
    interrupted_since = interrupt_checkpoint()    # a Ctrl-C a library swallowed still stops
    if not args.no_model_prior:
        print(f"tune: the model's optima at {args.velocity:g} m/s, with and without flight "
              "phases (the search's next starts)",
              file=sys.stderr, flush=True)
        priors.extend(model_priors(robot, space, args.objective))   # Ctrl-C: nothing written
        interrupted_since()
    created = not pathlib.Path(args.out).exists()
    out = output_directory(args.out, args.overwrite, OWN)
    rule = EvaluationRule(settle_cycles=args.settle_cycles, eval_cycles=args.eval_cycles,
                          objective=args.objective)
    seeker = EnergySeeker(space, args.budget, seed=args.seed, priors=priors,
                          objective=rule.objective)      # what it ranks: what the rule judges
    twin = TwinEvaluator(robot, physics, space, rule, out / "bags",
                         start=float(int(time.time())), keep_bags=args.keep_bags,
                         twin_robot=twin_robot,
                         start_cycles=start_cycles_from_params(params))
    interrupted, stopped = False, None
    bar, close = _bar(args.budget)
    try:
        while (trial := seeker.ask()) is not None:
            seeker.tell(trial, twin.evaluate(trial))
            bar(seeker)
            interrupted_since()
    except KeyboardInterrupt:
        interrupted = True
    except ScalfError as exc:        # e.g. no feasible proposal left (the speed out of reach)
        if seeker.evaluations == 0:   # nothing measured: no directory left behind
            _remove_empty(out / "bags")
            if created:
                _remove_empty(out)
            raise
        stopped = str(exc)            # what was measured is written, then the reason, exit 2
    finally:
        close()
        if not args.keep_bags:
            _remove_empty(out / "bags")
    print(f"tune: writing the results into {out}", file=sys.stderr, flush=True)
    with sigint_deferred() as late:          # a Ctrl-C now waits for the files to be whole
        names = report.write(seeker, out)
    interrupted = interrupted or late.pending
    result = report.summary(seeker)
    if args.json:
        dump_json(result)
    else:
        _print(result, out, names)
    if interrupted:
        print(f"scalf-energy: note: interrupted after {seeker.evaluations} of {seeker.budget} "
              "evaluations: the results so far are written", file=sys.stderr)
        return 130
    if stopped is not None:
        return fail(f"{stopped}: the search stopped after {seeker.evaluations} evaluation(s), "
                    f"written in {out}")
    if seeker.best is None:
        return fail(f"no measured gait counted in {seeker.evaluations} evaluations "
                    f"(see {out / 'trials.csv'})")
    return 0


def _bar(total: int):
    """Trial k/N and the best measured cost so far: a bar on a terminal, else a line a trial
    (a log, CI, ``nohup``: long work shows progress there too)."""
    if not on_terminal():
        def line(seeker) -> None:
            best = seeker.best
            tail = f", best {best.evaluation.cost:.1f} J/m" if best is not None else ""
            print(f"tune: trial {seeker.evaluations}/{total} measured{tail}", file=sys.stderr,
                  flush=True)
        return line, lambda: None
    bar = terminal_bar(total=total, unit="trial", desc="tune")

    def update(seeker) -> None:
        best = seeker.best
        if best is not None:
            bar.set_postfix_str(f"best {best.evaluation.cost:.1f} J/m", refresh=False)
        bar.update(seeker.evaluations - bar.n)

    return update, bar.close


def _remove_empty(path: pathlib.Path) -> None:
    try:
        path.rmdir()
    except OSError:
        pass


def _print(result: dict, out: pathlib.Path, names) -> None:
    g = result["best_gait"]
    print(f"energy seeking at {result['target_velocity_m_s']:g} m/s on the twin "
          f"({result['evaluations']} of {result['budget']} evaluations, searched "
          f"{', '.join(result['searched'])})")
    if g is None:
        print("  no measured gait counted")
    else:
        print(f"  best (trial {result['best_trial']}, {result['best_source']}): "
              f"S={g['step_length']:.4f} m  T={g['gait_cycle']:.4f} s  "
              f"H={g['step_height']:.4f} m  H0={g['standing_height']:.4f} m  "
              f"beta={g['duty_cycle']:.4f}")
        print(f"  measured {result['measured_energy_cost_j_per_m']:.1f} J/m at the joints "
              f"and {result['measured_supply_energy_cost_j_per_m']:.1f} J/m at the pump, at "
              f"{result['measured_velocity_m_s']:.3f} m/s; the model predicts "
              f"{result['predicted_energy_cost_j_per_m']:.1f} and "
              f"{result['predicted_supply_energy_cost_j_per_m']:.1f} J/m for it "
              f"(minimised: {'the pump' if result['objective'] == 'supply' else 'the joints'})")
    print(f"wrote {out}/" + ", ".join(names))
