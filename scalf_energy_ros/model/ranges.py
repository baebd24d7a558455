"""The one rule table: each parameter that more than one door takes, with its type, unit and
range, stated once.

The doors are the ROS parameters (nodes/parameters.py declares their descriptors from here),
the command line (the gait options and ``record --flush-interval`` parse with
``cli.common.ruled``), the config loader and the model's own validation (:func:`.params.validate_gait`,
:class:`.rules.SensorPathConfig`). ``tests/test_ranges.py`` walks every entry through every
door: the bounds pass everywhere, a value just outside is refused everywhere with the same
words.

The ranges are a real robot's, not only what the equations can evaluate. Eq. 38-41 take any
duty cycle in (0, 1), but a swing or stance of less than 1 % of the cycle is not a trot, and a
ROS descriptor can only state a closed range. So beta is [0.01, 0.99] for the model too.
Feasibility (reach, stroke, joint speed: :mod:`.feasibility`) narrows each gait further.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Dict, Optional

import numpy as np


def is_number(value) -> bool:
    """What every door takes as a number: an int or a float (numpy's too), never a bool
    (``float(True)`` is 1.0) nor a text that reads as one (``ros2 param`` types it text)."""
    return isinstance(value, (int, float, np.number)) and not isinstance(value, bool)


@dataclass(frozen=True)
class Range:
    """A parameter's type, unit and closed range ``[lo, hi]``."""

    name: str
    kind: type          # float or int
    unit: str           # SI (REP-103); "" for a ratio or a count
    lo: float
    hi: float
    meaning: str

    def text(self) -> str:
        """``[lo, hi] unit``, as every door says it."""
        unit = f" {self.unit}" if self.unit else ""
        return f"[{_num(self.lo)}, {_num(self.hi)}]{unit}"

    def why_not(self, value) -> Optional[str]:
        """Why ``value`` is not valid (None if it is): the words of every door."""
        if self.kind is int:
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                return f"{self.name} must be a whole number in {self.text()}, not {value!r}"
        else:
            if not is_number(value):
                return f"{self.name} must be a number in {self.text()}, not {value!r}"
            if not math.isfinite(float(value)):
                return f"{self.name} must be a finite number in {self.text()}, not {value!r}"
        if not self.lo <= value <= self.hi:
            return f"{self.name}={value!r} is outside {self.text()}"
        return None

    def bad(self, values) -> np.ndarray:
        """The array form of :meth:`why_not` for numbers: true where a value is not valid."""
        v = np.asarray(values, dtype=float)
        with np.errstate(invalid="ignore"):
            return ~(np.isfinite(v) & (v >= self.lo) & (v <= self.hi))


def _num(v) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


RANGES: Dict[str, Range] = {r.name: r for r in (
    # the gait (Fig. 6, Eq. 38-41)
    Range("step_length", float, "m", 0.01, 1.0, "S, step length"),
    Range("gait_cycle", float, "s", 0.1, 5.0, "T, gait cycle"),
    Range("step_height", float, "m", 0.0, 0.4, "H, step height"),
    Range("standing_height", float, "m", 0.2, 0.95, "H0, standing height"),
    Range("duty_cycle", float, "", 0.01, 0.99, "β, duty cycle"),
    # a walk's start from standing (monitor/schedule.py): at most the steady walk's settling
    # cycles (analysis/steady.py's SETTLE_CYCLES), so the steady walk never holds the ramp
    Range("start_cycles", float, "", 0.0, 3.0,
          "cycles over which a walk's stride grows from stepping in place (0: full stride "
          "from the first step)"),
    # the sensor path (model/sensing/rules.py)
    Range("max_gap", float, "s", 1e-4, 10.0,
          "a longer step between samples is a gap, never integrated"),
    Range("max_future", float, "s", 1e-3, 60.0,
          "a sample stamped further ahead of its receive time is rejected"),
    Range("min_interval", float, "s", 1e-9, 1e-3,
          "stamps closer than this to the last one are rejected"),
    Range("derivative_half_window", int, "", 1, 50,
          "k: samples each side of the least-squares derivative (Eq. 43)"),
    Range("torque_half_window", int, "", 0, 50,
          "samples each side of the least-squares torque the power uses (0: each sample's "
          "own force, Eq. 44); at most derivative_half_window"),
    Range("fit_half_width", float, "s", 1e-4, 1.0,
          "the derivative's line fit uses the samples within this time of the centre (and "
          "always its nearest neighbours)"),
    Range("torque_half_width", float, "s", 0.0, 1.0,
          "the torque's line fit uses the samples within this time of the centre"),
    Range("clock_jump_samples", int, "", 2, 10_000,
          "consistent samples behind the time base after which the sensor clock is taken to "
          "have jumped"),
    # recording (bag/writer.py)
    Range("flush_interval", float, "s", 0.01, 3600.0,
          "time between durability points (what a hard kill can lose)"),
)}

GAIT_RANGES = tuple(RANGES[n] for n in ("step_length", "gait_cycle", "step_height",
                                        "standing_height", "duty_cycle"))
