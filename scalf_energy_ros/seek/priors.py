"""The model's starts for a search on the robot: its optimum with and without flight phases.

The support models change regime at beta = 0.5: below it the trot has flight phases (the
``trunk`` model's bounce), above it a foot is always down. At some speeds the model's best gait
of each regime costs the same within the model's accuracy (1 m/s on the default config:
712.9 J/m at beta 0.39, T 0.30 s against 711.6 J/m at beta 0.50, T 0.46 s), while the robot
tells them apart (the twin: 704.9 against 664.6 J/m). One start would leave the other regime to
the search's luck, so the search starts from both, the model's better one first.
"""
from __future__ import annotations

from typing import Dict, List, Tuple

from ..model.errors import InvalidParameterError
from ..model.description.params import RobotParameters
from ..model.equations.trunk import FLIGHT_DUTY_CYCLE as FLIGHT_EDGE
from .space import SearchSpace


def model_priors(robot: RobotParameters, space: SearchSpace,
                 objective: str = "joint") -> List[Tuple[str, Dict[str, float]]]:
    """``[(source, values)]``: the model's optimum at the space's speed in each regime the box
    spans (a quick differential evolution each), best predicted first.

    Raises:
        KeyboardInterrupt: Ctrl-C during a search (a half-finished optimum would change the
            search).
        InvalidParameterError: no feasible gait in the box.
    """
    from ..studies.optimize import optimize_gait
    lo, hi = space.bounds["duty_cycle"]
    boxes = [("model", dict(space.bounds))]
    if "duty_cycle" in space.params and lo < FLIGHT_EDGE < hi:
        boxes = [("model, flight", {**space.bounds, "duty_cycle": (lo, FLIGHT_EDGE)}),
                 ("model, no flight", {**space.bounds, "duty_cycle": (FLIGHT_EDGE, hi)})]
    found, error = [], None
    for source, bounds in boxes:
        try:
            opt = optimize_gait(robot, space.velocity, bounds, space.support_model, maxiter=40,
                                popsize=10, samples_per_cycle=200, objective=objective)
        except InvalidParameterError as exc:       # no feasible gait in this half of the box
            error = error or exc
            continue
        if opt.interrupted:
            raise KeyboardInterrupt
        values = {n: float(getattr(space.base, n)) for n in space.params}
        values.update({n: float(getattr(opt.gait, n)) for n in space.params})
        cost = (opt.prediction["supply"]["supply_energy_cost_j_per_m"] if objective == "supply"
                else opt.prediction["energy_cost_j_per_m"])
        found.append((float(cost), source, values))
    if not found:
        raise error
    found.sort(key=lambda item: item[0])
    return [(source, values) for _, source, values in found]
