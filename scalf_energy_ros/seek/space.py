"""What the energy seeker may try: the gaits at one commanded speed inside the config's box.

The search is over T, beta, H and H0 (any subset; the others stay at the configured gait) inside
``optimize.*`` of the config, H never below its lower bound (the step-height clearance). S is not
searched: it follows from the speed through the support model's velocity law
(:func:`model.support.step_length_for`), divided by the speed ratio measured/law that the robot
showed for the nearest gait measured so far (a trot with flight phases walks slower than its law
says). Every candidate passes the one feasibility rule (:func:`model.feasibility.check_feasible`)
before it is handed out.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Mapping, Optional, Sequence, Tuple

import numpy as np

from ..model.equations import support
from ..model.errors import InvalidParameterError, ModelError
from ..model.prediction.feasibility import check_feasible
from ..model.description.params import Gait, RobotParameters, validate_velocity
from ..studies.optimize import SCAN_SAMPLES, box_grid

SEARCHABLE = ("gait_cycle", "duty_cycle", "step_height", "standing_height")
ALIASES = {"T": "gait_cycle", "beta": "duty_cycle", "H": "step_height", "H0": "standing_height"}
DEFAULT_PARAMS = "T,beta,H,H0"      # everything searchable, as tune and the node name it


def parse_params(text: str) -> Tuple[str, ...]:
    """``T,beta,H,H0`` or config names: the searched parameters, in SEARCHABLE order.

    Raises:
        InvalidParameterError: an unknown or repeated name, or none.
    """
    names = [n.strip() for n in str(text).split(",") if n.strip()]
    full = [ALIASES.get(n, n) for n in names]
    bad = [n for n, f in zip(names, full) if f not in SEARCHABLE]
    if bad or not full or len(set(full)) != len(full):
        raise InvalidParameterError("--params", text, "a comma-separated list of T, beta, H, H0 "
                                    f"(or {', '.join(SEARCHABLE)}), each once")
    return tuple(n for n in SEARCHABLE if n in full)


@dataclass(frozen=True)
class SearchSpace:
    """The box, the speed and the law that turns a candidate into a gait."""

    robot: RobotParameters
    base: Gait                                  # the configured gait: unsearched parameters
    bounds: Mapping[str, Tuple[float, float]]   # config optimize.*
    velocity: float                             # commanded, m/s
    support_model: str = "trunk"
    params: Tuple[str, ...] = SEARCHABLE

    def __post_init__(self) -> None:
        validate_velocity(self.velocity, "target_velocity")
        for name in self.params + ("step_length",):
            lo, hi = self.bounds[name]
            if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                raise InvalidParameterError(f"optimize.{name}", [lo, hi], "needs finite lo < hi")

    def box(self) -> Dict[str, Tuple[float, float]]:
        """The searched parameters' bounds."""
        return {n: tuple(map(float, self.bounds[n])) for n in self.params}

    def gait(self, values: Mapping[str, float], speed_ratio: float = 1.0) -> Gait:
        """The gait of a candidate: its values, the base's others, S from the law / ratio."""
        g = self.base.replace(**{n: float(values[n]) for n in self.params})
        s = float(support.step_length_for(self.robot, self.support_model, self.velocity,
                                          g.gait_cycle, g.duty_cycle, g.standing_height)
                  ) / max(float(speed_ratio), 1e-3)
        return g.replace(step_length=s)

    def law_velocity(self, gait: Gait) -> float:
        """The speed the support model's law gives for ``gait``, m/s."""
        return float(support.law_velocity(self.robot, self.support_model, gait))

    def why_not(self, gait: Gait) -> Optional[str]:
        """None if ``gait`` may go out; else why not (the box, or the feasibility rule)."""
        lo, hi = self.bounds["step_length"]
        if not lo <= gait.step_length <= hi:
            return (f"step length {gait.step_length:.4g} m outside the box [{lo:g}, {hi:g}] "
                    f"at {self.velocity:g} m/s")
        for name in self.params:
            lo, hi = self.bounds[name]
            if not lo - 1e-12 <= getattr(gait, name) <= hi + 1e-12:
                return f"{name} {getattr(gait, name):.4g} outside the box [{lo:g}, {hi:g}]"
        try:
            check_feasible(self.robot, gait, self.support_model)
        except (ModelError, ValueError) as exc:
            return str(exc)
        return None

    def reachable(self, samples: int = SCAN_SAMPLES) -> bool:
        """Whether any feasible gait of the box's coarse grid (the one ``optimize`` also
        searches from: :func:`studies.optimize.box_grid`) reaches the speed."""
        for point in box_grid(self.bounds, self.params, samples).T:
            if self.why_not(self.gait(dict(zip(self.params, point)))) is None:
                return True
        return False


def nearest_ratio(space: SearchSpace, values: Mapping[str, float],
                  measured: Sequence[Tuple[Mapping[str, float], float]], k: int = 3) -> float:
    """The speed ratio (measured / law) predicted for ``values``: the inverse-distance weighted
    mean of the ``k`` nearest measured gaits in the box's normalised coordinates (1 before
    anything was measured), clipped to [0.5, 2]."""
    if not measured:
        return 1.0
    box = space.box()

    def coords(v) -> np.ndarray:
        return np.array([(v[n] - lo) / (hi - lo) for n, (lo, hi) in box.items()])

    x = np.array([coords(m[0]) for m in measured])
    r = np.array([m[1] for m in measured], dtype=float)
    d = np.sqrt(((x - coords(values)) ** 2).sum(1))
    near = np.argsort(d, kind="stable")[:k]
    w = 1.0 / np.maximum(d[near], 1e-3)
    return float(np.clip((w * r[near]).sum() / w.sum(), 0.5, 2.0))
