"""The twin's own constants (config ``physics.*``): what the paper does not give.

Every value is a documented choice (docs/physics.md); they are read from the same config file
as the robot, with the same flat names a node would declare.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Tuple

from ..model.errors import ConfigError, InvalidParameterError
from ..model.description.config import check_finite, number, refuse_moved

BASES = ("rig", "free")
FOOT_PLACEMENTS = ("capture_point", "raibert")   # physics.balance.foot_placement (balance.py)
# The physics.* parameters a config may leave out, each with what a config written before it
# meant: the servo loops added the whole feed-forward, and nothing steered by the strides.
OPTIONAL = {"feedforward_gain": 1.0,
            "balance.stride_yaw_gain": 0.0,
            "balance.stride_yaw_rate_gain": 0.0}


@dataclass(frozen=True)
class BalanceGains:
    """The free base's balance controller (config ``physics.balance.*``; docs/physics.md)."""

    roll_stiffness: float         # k_roll, N m/rad (the whole trunk's)
    roll_damping: float           # d_roll, N m s/rad
    lateral_velocity_gain: float  # k_v, s (velocity feedback added to the placement law)
    yaw_gain: float               # m of foot offset per rad of heading error
    yaw_rate_gain: float          # m per rad/s of yaw rate
    stance_damping: float         # a stance rolling hip's own joint damping, N m s/rad
    foot_placement: str           # the swing feet's lateral law (FOOT_PLACEMENTS)
    # the strides' steering (balance.py): the stretch per rad of heading error and per rad/s of
    # yaw rate; 0 (a config of before them: OPTIONAL) steers by the feet's lateral offsets alone
    stride_yaw_gain: float        # 1/rad
    stride_yaw_rate_gain: float   # s/rad

    def gains(self) -> dict:
        """The numeric fields by name (each finite and >= 0: :func:`check_physics`)."""
        return {k: v for k, v in vars(self).items() if k != "foot_placement"}


@dataclass(frozen=True)
class PhysicsParameters:
    """MuJoCo model, contact, controller and fall criteria of the twin (config ``physics.*``;
    the values live there only)."""

    base: str  # "rig" (x, z slides + pitch hinge) or "free"
    timestep: float  # s
    control_rate: float  # Hz
    body_size: Tuple[float, float, float]  # trunk box, m
    hip_offset_y: float  # m
    hip_link_mass: float  # kg, a rolling hip's link (taken from the trunk's body_mass)
    left_legs: Tuple[str, ...]
    foot_friction: float
    contact_time_constant: float  # s
    contact_damping_ratio: float
    kp: Tuple[float, ...]  # per joint, N m/rad
    kd: Tuple[float, ...]  # per joint, N m s/rad
    # the share of the bus's feed-forward torque the servo loops add to their PD (1: all of
    # it; 0: position loops alone, config/twins/position_loops.yaml; docs/physics.md)
    feedforward_gain: float
    setpoint_hold: float  # s
    setpoint_delay: float  # s
    fall_height: float  # m
    fall_pitch: float  # rad
    balance: BalanceGains  # the free base's balance controller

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


_FLOATS = ("timestep", "control_rate", "hip_offset_y", "hip_link_mass", "foot_friction",
           "contact_time_constant", "contact_damping_ratio", "setpoint_hold", "setpoint_delay",
           "fall_height",
           "fall_pitch")


def physics_from_params(params: Mapping[str, Any]) -> PhysicsParameters:
    """Build the twin's constants from flat ``physics.*`` parameters (every one is needed, but
    those of ``OPTIONAL``, which a config of before them may leave out).

    Raises:
        ConfigError: a value of the wrong type, size or range, or not finite.
    """
    check_finite(params, "physics.")
    refuse_moved(params)

    def get(name):
        try:
            return params[f"physics.{name}"]
        except KeyError:
            if name in OPTIONAL:
                return OPTIONAL[name]
            raise ConfigError(f"parameter 'physics.{name}' is missing from the configuration"
                              ) from None
    kw: dict = {}
    try:
        for name in _FLOATS:
            kw[name] = number(get(name), f"physics.{name}")
        kw["feedforward_gain"] = number(get("feedforward_gain"), "physics.feedforward_gain")
        kw["base"] = str(get("base"))
        for name in ("body_size", "kp", "kd"):
            values = tuple(number(v, f"physics.{name}") for v in get(name))
            if name == "body_size" and len(values) != 3:
                raise ConfigError(f"parameter 'physics.body_size' must have 3 values, "
                                  f"not {len(values)}")
            kw[name] = values
        kw["left_legs"] = tuple(str(v) for v in get("left_legs"))
        kw["balance"] = BalanceGains(
            **{f: number(get(f"balance.{f}"), f"physics.balance.{f}")
               for f in BalanceGains.__dataclass_fields__
               if f != "foot_placement"},
            foot_placement=str(_foot_placement(params)))
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"physics parameter is malformed: {exc}") from None
    out = PhysicsParameters(**kw)
    check_physics(out)
    return out


def _foot_placement(params: Mapping[str, Any]) -> str:
    """``physics.balance.foot_placement``; a config written before it existed (2026-12-25)
    is told what to add, not given a law its gains were not chosen for."""
    try:
        return params["physics.balance.foot_placement"]
    except KeyError:
        raise ConfigError(
            "parameter 'physics.balance.foot_placement' is missing from the configuration: "
            "add 'foot_placement: capture_point' with 'lateral_velocity_gain: 0.0' (the "
            "default since 2026-12-25), or 'foot_placement: raibert' to keep a config's "
            "gains of before (docs/physics.md)") from None


def check_against(robot, p: PhysicsParameters) -> None:
    """The twin's per-joint options agree with the robot description's joints (one place:
    every twin path builds its model through :func:`.mjcf.build_mjcf`, which calls this).

    Raises:
        ConfigError: physics.kp or physics.kd without one value per joint.
    """
    if not robot.foot_radius > 0:
        raise ConfigError(f"robot.foot_radius {robot.foot_radius} m: the twin's foot is a "
                          "sphere, and needs a radius > 0")
    if p.base == "free" and not robot.rolling_hip:
        raise ConfigError(f"physics.base free needs a rolling hip to balance the trunk: "
                          f"robot.joint_names {list(robot.joint_names)} is the paper's planar "
                          "leg (use the rig, physics.base: rig)")
    for name in ("kp", "kd"):
        values = getattr(p, name)
        if len(values) != robot.n_joints:
            raise ConfigError(f"parameter 'physics.{name}' must have {robot.n_joints} values, "
                              f"one per joint of robot.joint_names {list(robot.joint_names)}, "
                              f"not {len(values)}")


def check_physics(p: PhysicsParameters) -> None:
    """The ranges of the twin's constants (one place; config and command line both call it)."""
    if p.base not in BASES:
        raise ConfigError(f"physics.base must be one of {list(BASES)}, not {p.base!r}")
    positive = {"timestep": p.timestep, "control_rate": p.control_rate,
                "foot_friction": p.foot_friction,
                "contact_time_constant": p.contact_time_constant,
                "contact_damping_ratio": p.contact_damping_ratio,
                "setpoint_hold": p.setpoint_hold, "hip_link_mass": p.hip_link_mass,
                "fall_height": p.fall_height,
                "fall_pitch": p.fall_pitch, "hip_offset_y": p.hip_offset_y}
    for name, value in positive.items():
        if not (math.isfinite(value) and value > 0):
            raise ConfigError(f"physics.{name} must be finite and > 0, not {value!r}")
    if not (math.isfinite(p.feedforward_gain) and 0.0 <= p.feedforward_gain <= 1.0):
        raise ConfigError(f"physics.feedforward_gain must lie in [0, 1] (the share of the "
                          f"feed-forward torque the servo loops add), not {p.feedforward_gain}")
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
    for name, value in p.balance.gains().items():
        if not (math.isfinite(value) and value >= 0):
            raise ConfigError(f"physics.balance.{name} must be finite and >= 0, not {value}")
    if p.balance.foot_placement not in FOOT_PLACEMENTS:
        raise ConfigError(f"physics.balance.foot_placement must be one of "
                          f"{list(FOOT_PLACEMENTS)}, not {p.balance.foot_placement!r}")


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
