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

from .energy import EnergyPrediction, predict_valid
from ..errors import ModelError
from ..description.params import Gait, RobotParameters, validate_gait, validate_support_model


def check_feasible(robot: RobotParameters, gait: Gait, support_model: str = "paper", *,
                   rate: Optional[float] = None) -> None:
    """Raise if any gait of the set is out of range or breaks a limit of the robot.

    Single gaits are remembered (a parameter service or a topic that repeats a gait costs a
    dictionary look-up: :func:`judged`).

    Raises:
        InvalidParameterError, UnreachableError, StrokeLimitError, GaitLimitError.
    """
    if gait.shape == ():
        judged(robot, gait, support_model, rate=rate)
        return
    validate_gait(gait)
    validate_support_model(support_model)
    predict_valid(robot, gait, support_model, rate=rate)   # raises with the first


def judged(robot: RobotParameters, gait: Gait, support_model: str = "paper", *,
           rate: Optional[float] = None, supply: bool = False) -> EnergyPrediction:
    """The prediction of one gait that is feasible (with the supply side: ``supply``),
    validated once and integrated once, and remembered: a gait entering the monitor is judged
    by the same integration that gives its predicted cost.

    Raises:
        InvalidParameterError, UnreachableError, StrokeLimitError, GaitLimitError.
    """
    validate_gait(gait)
    validate_support_model(support_model)
    key = tuple(float(v) for v in gait.as_dict().values())
    pred, error = _judge_one(robot, key, support_model, None if rate is None else float(rate),
                             bool(supply))
    if error is not None:
        raise error
    return pred


@functools.lru_cache(maxsize=256)
def _judge_one(robot: RobotParameters, values: tuple, support_model: str,
               rate: Optional[float], supply: bool):
    """(prediction, None) of one feasible gait, or (None, the error it raises), remembered."""
    try:
        return predict_valid(robot, Gait(*values), support_model, rate=rate,
                             supply=supply), None
    except ModelError as exc:
        return None, exc
