"""The energy-optimal gait at a given speed (Sec. 5.3), with scipy.optimize.

The speed fixes the step length through the support model's distance per cycle (paper:
v = 2S/T, Eq. 38; physical: v = S/(beta T)), so the search is over T, H, H0 and beta inside the
bounds (config ``optimize.*``, overridable), subject to reachability and the cylinder stroke.
Differential evolution evaluates its whole population in one vectorised model call per
generation; infeasible gaits get a penalty above every feasible energy cost.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Mapping, Tuple

import numpy as np

from ..model.equations import support
from ..model.prediction.energy import predict_energy
from ..model.errors import ConfigError, InvalidParameterError
from ..model.ranges import RANGES
from ..model.description.config import check_finite, number
from ..model.description.params import (GAIT_PARAMETER_NAMES, Gait, RobotParameters,
                                        validate_support_model, validate_velocity)

SEARCHED = ("gait_cycle", "step_height", "standing_height", "duty_cycle")
PENALTY = 1e7
OBJECTIVES = ("joint", "supply")    # the paper's E_cost at the joints, or the pump's
# The search ends when its population's costs lie within this fraction of their mean (scipy's
# ``tol``). At 1 m/s, 1e-4 takes 49 generations (paper support), 79 (physical) and 45 (the
# pump's objective) where 1e-8 took 120, 160 and 99; the optima differ by 0.002 % in cost and
# 0.0025 s in T: 1e-8 spent over half the search on digits the model does not have.
TOLERANCE = 1e-4
# Points a side of the coarse grid of a box: where tune and the optimizer node look for a
# feasible gait before a search (seek/space.py), and where optimize looks when its search
# found none (a feasible region smaller than the population's spacing: :func:`optimize_gait`)
SCAN_SAMPLES = 7
SCAN_SAMPLES_PER_CYCLE = 100    # the rescue's integration: 7^4 gaits in about 1.3 s


def box_grid(bounds: Mapping[str, Tuple[float, float]], names, samples: int = SCAN_SAMPLES
             ) -> np.ndarray:
    """The coarse grid of the box over ``names``: shape (len(names), samples ** len(names)),
    each parameter at ``samples`` evenly spaced values from its lower to its upper bound."""
    axes = [np.linspace(*map(float, bounds[n]), samples) for n in names]
    return np.array(np.meshgrid(*axes, indexing="ij")).reshape(len(axes), -1)


def bounds_from_params(params: Mapping[str, object]) -> Dict[str, Tuple[float, float]]:
    """``optimize.<name>: [lo, hi]`` of the config (finite, lo < hi)."""
    check_finite(params, "optimize.")
    out = {}
    for name in GAIT_PARAMETER_NAMES:
        value = params.get(f"optimize.{name}")
        if value is None:
            raise ConfigError(f"parameter 'optimize.{name}' is missing from the configuration")
        try:
            lo, hi = (number(v, f"optimize.{name}") for v in value)
        except (TypeError, ValueError, ConfigError):
            raise ConfigError(f"parameter 'optimize.{name}' must be [lo, hi], not {value!r}") \
                from None
        if not lo < hi:
            raise ConfigError(f"parameter 'optimize.{name}' must be [lo, hi] with lo < hi, "
                              f"not {value!r}")
        out[name] = (lo, hi)
    return out


def parse_bounds(items, bounds: Dict[str, Tuple[float, float]]) -> Dict[str, Tuple[float, float]]:
    """Apply ``NAME=lo:hi`` overrides."""
    out = dict(bounds)
    for item in items or []:
        name, _, span = item.partition("=")
        if name not in GAIT_PARAMETER_NAMES:
            raise InvalidParameterError("--bounds", item,
                                        f"NAME must be one of {GAIT_PARAMETER_NAMES}")
        try:
            lo, hi = (float(v) for v in span.split(":"))
        except ValueError:
            raise InvalidParameterError("--bounds", item, "must read NAME=lo:hi") from None
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise InvalidParameterError("--bounds", item, "needs finite lo < hi")
        out[name] = (lo, hi)
    return out


def step_length_for(robot, velocity: float, gait_cycle, duty_cycle, standing_height,
                    support_model: str):
    """S that gives ``velocity`` (:func:`model.support.step_length_for`)."""
    return support.step_length_for(robot, support_model, velocity, gait_cycle, duty_cycle,
                                   standing_height)


@dataclass
class Optimum:
    """The result: the best gait, its prediction, and the search's own figures."""

    gait: Gait
    prediction: dict
    evaluations: int
    generations: int
    converged: bool
    interrupted: bool = False      # Ctrl-C: the best of the generations that finished


def energy_cost_of(robot, x: np.ndarray, velocity: float, bounds, support_model: str,
                   samples_per_cycle: int, objective: str = "joint") -> np.ndarray:
    """E_cost of candidate(s) x = (T, H, H0, beta), shape (4,) or (4, n), at the joints or
    (``objective="supply"``) at the pump (robot.hydraulics); penalised."""
    x = np.atleast_2d(np.asarray(x, dtype=float).T).T if np.ndim(x) == 1 else np.asarray(x)
    x = x.reshape(4, -1)
    period, height, h0, beta = x
    s = step_length_for(robot, velocity, period, beta, h0, support_model)
    lo, hi = bounds["step_length"]
    # the law's S may leave the rule table's range: such a candidate is out of the box (which
    # lies inside that range) and penalised below; it is evaluated at the range's edge
    rule = RANGES["step_length"]
    gait = Gait(np.clip(s, rule.lo, rule.hi), period, height, h0, beta)
    with np.errstate(invalid="ignore"):
        pred = predict_energy(robot, gait, support_model, samples_per_cycle=samples_per_cycle,
                              check=False,
                              supply=objective == "supply")
    cost = np.asarray(pred.energy_cost if objective == "joint" else pred.supply.energy_cost,
                      dtype=float)
    out_of_box = (s < lo) | (s > hi)
    bad = ~pred.extras["feasible"] | out_of_box | ~np.isfinite(cost)
    # infeasible: a penalty that still points back into the feasible set
    excess = np.maximum(lo - s, 0) + np.maximum(s - hi, 0)
    return np.where(bad, PENALTY * (1.0 + excess), cost)


def _feasible_starts(robot, velocity, bounds, support_model, objective, size, seed):
    """A population of ``size`` for :func:`optimize_gait`'s second search: the feasible gaits
    of the box's coarse grid (:func:`box_grid`), cheapest first, filled up with points drawn
    uniformly in the box; None where the grid holds no feasible gait."""
    grid = box_grid(bounds, SEARCHED)
    cost = energy_cost_of(robot, grid, velocity, bounds, support_model,
                          SCAN_SAMPLES_PER_CYCLE, objective)
    feasible = np.flatnonzero(cost < PENALTY)
    if feasible.size == 0:
        return None
    chosen = grid[:, feasible[np.argsort(cost[feasible], kind="stable")]].T[:size]
    lo, hi = (np.array([bounds[n][i] for n in SEARCHED]) for i in (0, 1))
    rng = np.random.default_rng(seed)
    # SciPy takes a population of at least 5
    fill = lo + (hi - lo) * rng.random((max(size, 5) - len(chosen), len(SEARCHED)))
    return np.vstack([chosen, fill])


def optimize_gait(robot: RobotParameters, velocity: float,
                  bounds: Dict[str, Tuple[float, float]], support_model: str = "paper", *,
                  samples_per_cycle: int = 400, seed: int = 1, maxiter: int = 300,
                  popsize: int = 20, progress=None, objective: str = "joint") -> Optimum:
    """The feasible gait of lowest energy cost at ``velocity`` inside ``bounds``, at the
    joints (``objective="joint"``, the paper's) or at the pump (``"supply"``);
    ``progress(generation, maxiter)`` is told after each generation. The prediction holds
    both sides (``prediction["supply"]``).

    Raises:
        InvalidParameterError: a non-positive or non-finite velocity, an unknown objective,
            or no feasible gait.
        KeyboardInterrupt: Ctrl-C before the first generation, or before any gait met the
            limits (a search stopped early is not "no feasible gait").
    """
    validate_support_model(support_model)
    if objective not in OBJECTIVES:
        raise InvalidParameterError("objective", objective, f"must be one of {OBJECTIVES}")
    validate_velocity(velocity)
    for name in SEARCHED + ("step_length",):
        rule = RANGES[name]
        lo, hi = bounds[name]
        if not rule.lo <= lo < hi <= rule.hi:
            raise InvalidParameterError.plain(
                "--bounds", [lo, hi], f"the bounds of {name}, [{lo:g}, {hi:g}], must lie "
                f"inside its range {rule.text()}")
    box = [bounds[n] for n in SEARCHED]
    calls = {"n": 0}

    def cost_of(x):
        calls["n"] += np.shape(x)[-1] if np.ndim(x) > 1 else 1
        return energy_cost_of(robot, x, velocity, bounds, support_model, samples_per_cycle,
                              objective)

    generation = {"n": 0, "x": None, "fun": None}

    def tell(intermediate_result):      # the name scipy passes the best-so-far by
        generation["n"] += 1
        generation["x"] = np.asarray(intermediate_result.x, dtype=float)
        generation["fun"] = float(intermediate_result.fun)
        if progress is not None:
            progress(generation["n"], maxiter)

    # imported here, not with the module: the box and its rules (bounds_from_params, used by
    # tune's and the optimizer node's checks of their input) need no SciPy, whose import is
    # 0.4-0.6 s of every such process
    from scipy.optimize import differential_evolution

    def search(init):
        try:
            res = differential_evolution(cost_of, box, vectorized=True, updating="deferred",
                                         seed=seed, maxiter=maxiter, popsize=popsize,
                                         tol=TOLERANCE, atol=1e-6, polish=False, init=init,
                                         mutation=(0.5, 1.0), recombination=0.9, callback=tell)
            return res.x, float(res.fun), bool(res.success), res.nit, False
        except KeyboardInterrupt:           # Ctrl-C: the best of the finished generations
            if generation["x"] is None:
                raise
            return generation["x"], generation["fun"], False, generation["n"], True

    x, best, converged, generations, interrupted = search("sobol")
    if best >= PENALTY and not interrupted:
        # no member of the population ever met the limits: a feasible region narrower than its
        # spacing (7 m/s on SCalf: one gait of the coarse grid) is looked for on the grid that
        # tune's reachability uses, and the search starts again from what it finds
        starts = _feasible_starts(robot, velocity, bounds, support_model, objective,
                                  popsize * len(SEARCHED), seed)
        if starts is not None:
            before = generations
            x, best, converged, generations, interrupted = search(starts)
            generations += before
    if best >= PENALTY:
        if interrupted:         # stopped before any gait met the limits: nothing to report
            raise KeyboardInterrupt
        raise InvalidParameterError("velocity", velocity,
                                    "no feasible gait reaches this speed inside the bounds "
                                    f"(step length {bounds['step_length']} m)")
    period, height, h0, beta = (float(v) for v in x)
    gait = Gait(float(step_length_for(robot, velocity, period, beta, h0, support_model)), period,
                height, h0, beta)
    full = predict_energy(robot, gait, support_model, supply=True)
    pred = {**full.as_dict(), "supply": full.supply.as_dict()}
    return Optimum(gait=gait, prediction=pred, evaluations=calls["n"], generations=generations,
                   converged=converged, interrupted=interrupted)
