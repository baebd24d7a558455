"""Velocity commands to step lengths, in constant time per command.

A ``/cmd_vel`` forward speed v asks for the step length whose body velocity, by the support
model's own distance per cycle (2S/T for ``paper``, S/(beta T) for ``physical``), is v. The
feasible step lengths of the other gait parameters are found once, on a 5 mm grid, by one
vectorised call of the feasibility rule (``predict_energy`` over the grid, force limit
included); a command is then a look-up on that grid. The grid is rebuilt only when T, H, H0,
beta, the support model or the setpoint rate change.
"""
from __future__ import annotations

from typing import Optional, Tuple

import numpy as np

from ..model.prediction.energy import predict_energy
from ..model.description.params import Gait, RobotParameters
from ..model.equations.support import distance_per_cycle

GRID_STEP = 0.005   # m


class StepLengthForSpeed:
    """The largest feasible step length that does not exceed a commanded speed."""

    def __init__(self, robot: RobotParameters, lo: float, hi: float) -> None:
        self.robot = robot
        # the grid's values as people write them (0.2, not 0.19999999999999998: the step
        # length the publisher logs and `ros2 param get` shows)
        self.grid = np.round(np.arange(lo, hi + 1e-12, GRID_STEP), 9)
        self._key: Optional[Tuple] = None
        self._feasible = np.zeros(self.grid.size, dtype=bool)
        self.rebuilds = 0

    def _update(self, gait: Gait, support_model: str, rate: Optional[float]) -> None:
        key = (float(gait.gait_cycle), float(gait.step_height), float(gait.standing_height),
               float(gait.duty_cycle), support_model, rate)
        if key == self._key:
            return
        grid = gait.replace(step_length=self.grid)
        pred = predict_energy(self.robot, grid, support_model, check=False, rate=rate)
        self._feasible = np.asarray(pred.extras["feasible"], dtype=bool)
        self._key = key
        self.rebuilds += 1

    def step_length(self, speed: float, gait: Gait, support_model: str,
                    rate: Optional[float] = None) -> Optional[float]:
        """The step length for ``speed`` (m/s) with the other parameters of ``gait``; None when
        no step length of the grid is feasible."""
        self._update(gait, support_model, rate)
        if not self._feasible.any():
            return None
        per_metre = float(distance_per_cycle(support_model, gait.replace(step_length=1.0)))
        wanted = speed * float(gait.gait_cycle) / per_metre      # distance is linear in S
        ok = self.grid[self._feasible]
        below = ok[ok <= wanted + 1e-12]
        return float(below[-1]) if below.size else float(ok[0])
