"""The twin's own constants (config ``physics.*``): what the paper does not give.

Every value is a documented choice (docs/physics.md); they are read from the same config file
as the robot, with the same flat names a node would declare.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Tuple

from ..model.errors import ConfigError, InvalidParameterError

BASES = ("rig", "free")


@dataclass(frozen=True)
class PhysicsParameters:
    """MuJoCo model, contact, controller and fall criteria of the twin."""

    base: str = "rig"                       # "rig" (x, z slides + pitch hinge) or "free"
    timestep: float = 0.0005                # s
    control_rate: float = 1000.0            # Hz
    body_size: Tuple[float, float, float] = (1.50, 0.40, 0.20)   # trunk box, m
    hip_offset_y: float = 0.20              # m
    left_legs: Tuple[str, ...] = ("lf", "lh")
    foot_radius: float = 0.02               # m
    foot_friction: float = 0.8
    contact_time_constant: float = 0.004    # s
    contact_damping_ratio: float = 1.0
    kp: Tuple[float, float] = (3000.0, 3000.0)   # N m/rad
    kd: Tuple[float, float] = (100.0, 100.0)     # N m s/rad
    setpoint_hold: float = 0.05             # s
    setpoint_delay: float = 0.01            # s
    fall_height: float = 0.35               # m
    fall_pitch: float = 0.6                 # rad

    @property
    def substeps(self) -> int:
        """MuJoCo steps per control tick."""
        return int(round(1.0 / (self.control_rate * self.timestep)))

    def replace(self, **changes: Any) -> "PhysicsParameters":
        """A copy with some fields changed (checked again)."""
        from dataclasses import replace
        out = replace(self, **changes)
        check_physics(out)
        return out


_FLOATS = ("timestep", "control_rate", "hip_offset_y", "foot_radius", "foot_friction",
           "contact_time_constant", "contact_damping_ratio", "setpoint_hold", "setpoint_delay",
           "fall_height",
           "fall_pitch")


def physics_from_params(params: Mapping[str, Any]) -> PhysicsParameters:
    """Build the twin's constants from flat ``physics.*`` parameters (missing ones: defaults).

    Raises:
        ConfigError: a value of the wrong type, size or range.
    """
    kw: dict = {}
    try:
        for name in _FLOATS:
            if f"physics.{name}" in params:
                kw[name] = float(params[f"physics.{name}"])
        if "physics.base" in params:
            kw["base"] = str(params["physics.base"])
        for name, size in (("body_size", 3), ("kp", 2), ("kd", 2)):
            if f"physics.{name}" in params:
                values = tuple(float(v) for v in params[f"physics.{name}"])
                if len(values) != size:
                    raise ConfigError(f"parameter 'physics.{name}' must have {size} values, "
                                      f"not {len(values)}")
                kw[name] = values
        if "physics.left_legs" in params:
            kw["left_legs"] = tuple(str(v) for v in params["physics.left_legs"])
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"physics parameter is malformed: {exc}") from None
    out = PhysicsParameters(**kw)
    check_physics(out)
    return out


def check_physics(p: PhysicsParameters) -> None:
    """The ranges of the twin's constants (one place; config and command line both call it)."""
    if p.base not in BASES:
        raise ConfigError(f"physics.base must be one of {list(BASES)}, not {p.base!r}")
    positive = {"timestep": p.timestep, "control_rate": p.control_rate,
                "foot_radius": p.foot_radius, "foot_friction": p.foot_friction,
                "contact_time_constant": p.contact_time_constant,
                "contact_damping_ratio": p.contact_damping_ratio,
                "setpoint_hold": p.setpoint_hold, "fall_height": p.fall_height,
                "fall_pitch": p.fall_pitch, "hip_offset_y": p.hip_offset_y}
    for name, value in positive.items():
        if not (math.isfinite(value) and value > 0):
            raise ConfigError(f"physics.{name} must be finite and > 0, not {value!r}")
    if not (math.isfinite(p.setpoint_delay) and 0.0 <= p.setpoint_delay <= 1.0):
        raise ConfigError(f"physics.setpoint_delay must lie in [0, 1] s, not {p.setpoint_delay}")
    if not all(math.isfinite(v) and v > 0 for v in p.body_size):
        raise ConfigError(f"physics.body_size must be three lengths > 0, not {list(p.body_size)}")
    if not all(math.isfinite(v) and v >= 0 for v in p.kp + p.kd):
        raise ConfigError("physics.kp and physics.kd must be finite and >= 0")
    if not 1e-5 <= p.timestep <= 0.01:
        raise ConfigError(f"physics.timestep must lie in [1e-5, 0.01] s, not {p.timestep}")
    ratio = 1.0 / (p.control_rate * p.timestep)
    if ratio < 0.999 or abs(ratio - round(ratio)) > 1e-6:
        raise ConfigError(f"physics.control_rate ({p.control_rate:g} Hz) must be 1/timestep "
                          f"divided by a whole number of steps (timestep {p.timestep:g} s)")
    if p.contact_time_constant < 2 * p.timestep:
        raise ConfigError("physics.contact_time_constant must be at least two timesteps "
                          "(MuJoCo's stability rule for solref)")


def ticks_per(control_rate: float, rate: float, name: str) -> int:
    """Control ticks per period of ``rate`` (a publisher's, a sensor's), which must divide
    ``control_rate`` into whole ticks.

    Raises:
        InvalidParameterError: naming ``name``.
    """
    every = control_rate / rate if rate > 0 else math.inf
    if not (every >= 1 and abs(every - round(every)) < 1e-9):
        raise InvalidParameterError(name, rate, f"must divide the twin's control rate "
                                                f"({control_rate:g} Hz) into whole ticks")
    return int(round(every))
