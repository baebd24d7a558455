"""Is a gait a trot the robot can walk? The one feasibility rule of every tool and node.

A gait is feasible when, over a whole cycle, the foot stays in the leg's workspace (Eq. 2-3),
the cylinders inside their stroke (Eq. 36), the swing lasts at least ``min_swing_time`` (and,
at a publisher's rate, spans ``min_swing_setpoints`` setpoints), the joints turn no faster
than ``max_joint_speed``, the pistons move no faster than the valve's ``max_velocity`` and the
cylinders need no more push or pull than the supply gives them (:mod:`.limits` states each
limit; :func:`.energy.predict_energy` judges them all in one integration).

:func:`check_feasible` raises with the first limit a gait breaks; every caller (the trajectory
publisher, the simulator, the energy monitor, ``predict``, the optimiser and the sweeps) ends
in it.
"""
from __future__ import annotations

import functools
from typing import Optional

from .energy import predict_energy
from .errors import ModelError
from .params import Gait, RobotParameters, validate_gait, validate_support_model


def check_feasible(robot: RobotParameters, gait: Gait, support_model: str = "paper", *,
                   rate: Optional[float] = None) -> None:
    """Raise if any gait of the set is out of range or breaks a limit of the robot.

    Single gaits are remembered (a parameter service or a topic that repeats a gait costs a
    dictionary look-up).

    Raises:
        InvalidParameterError, UnreachableError, StrokeLimitError, GaitLimitError.
    """
    validate_gait(gait)
    validate_support_model(support_model)
    if gait.shape != ():
        predict_energy(robot, gait, support_model, rate=rate)   # raises with the first
        return
    key = tuple(float(v) for v in gait.as_dict().values())
    error = _check_one(robot, key, support_model, None if rate is None else float(rate))
    if error is not None:
        raise error


@functools.lru_cache(maxsize=256)
def _check_one(robot: RobotParameters, values: tuple, support_model: str,
               rate: Optional[float]) -> Optional[Exception]:
    """The error one gait raises (None when feasible), remembered."""
    try:
        predict_energy(robot, Gait(*values), support_model, rate=rate)
    except ModelError as exc:
        return exc
    return None
