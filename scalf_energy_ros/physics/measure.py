"""One gait measured on the twin: walk it, record its bag, analyse the bag against the model.

``scalf-energy simulate`` measures one gait; ``scalf-energy sweep --measure physics`` measures a
grid of them. Both go through the bag, so "measured" means what ``scalf-energy analyze`` (and, by
construction, the live monitor) makes of the twin's sensors.
"""
from __future__ import annotations

import pathlib
from typing import Callable, Optional, Tuple

from ..model.description.params import Gait, RobotParameters
from .offline import TwinRun, run_twin
from .params import PhysicsParameters
from .recording import write_run_bag
from .report import summarize


def measure_gait(robot: RobotParameters, physics: PhysicsParameters, gait: Gait,
                 support_model: str, duration: float, bag: pathlib.Path, *, start: float,
                 length_noise: float = 0.0, force_noise: float = 0.0, seed: int = 1,
                 storage: str = "mcap", push_lateral: float = 0.0, pressure_noise: float = 0.0,
                 seals: bool = False, twin_robot: Optional[RobotParameters] = None,
                 start_cycles: float = 0.0,
                 progress: Optional[Callable[[float], None]] = None) -> Tuple[TwinRun, dict]:
    """Run the twin for ``duration`` s, write the run to ``bag`` and summarise it.

    ``twin_robot``: the robot MuJoCo walks, where it differs from ``robot`` (the config the
    setpoints, the analysis and the prediction use); see :func:`.offline.run_twin`, as for
    ``start_cycles`` (the walk's start ramp).

    Returns the run and the summary (``report.summarize`` plus the bag's path)."""
    run = run_twin(robot, physics, gait, support_model, duration, length_noise=length_noise,
                   force_noise=force_noise, seed=seed, progress=progress,
                   push_lateral=push_lateral, pressure_noise=pressure_noise, seals=seals,
                   twin_robot=twin_robot, start_cycles=start_cycles)
    write_run_bag(bag, robot, run, start, storage=storage)
    summary = summarize(robot, run, bag)
    summary["bag"] = str(bag)
    return run, summary
