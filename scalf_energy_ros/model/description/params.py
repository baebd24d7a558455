"""Frozen descriptions of the robot (Tables 1-2, Eq. 35, Sec. 5) and of a trot gait (Table 4).

The robot description is immutable and passed explicitly (like Pinocchio's ``Model``); nothing
of the robot lives in module globals. All quantities are SI.
"""
from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np

from .. import kernels
from ..errors import ConfigError, InvalidParameterError
from ..ranges import GAIT_RANGES, RANGES
from .supply import PER_JOINT_FIELDS as SUPPLY_PER_JOINT, SupplyParameters

SUPPORT_MODELS = ("paper", "physical", "trunk")
GAIT_PARAMETER_NAMES = ("step_length", "gait_cycle", "step_height", "standing_height",
                        "duty_cycle")


@dataclass(frozen=True)
class LegParameters:
    """Planar two-link leg of Fig. 2 and Table 1 (inertias about each link's COM)."""

    hip_length: float          # l0, m
    thigh_length: float        # l1, m
    shank_length: float        # l2, m
    thigh_mass: float          # m1, kg
    shank_mass: float          # m2, kg
    thigh_com_distance: float  # l_m1, m
    shank_com_distance: float  # l_m2, m
    thigh_com_angle: float     # epsilon1, rad
    shank_com_angle: float     # epsilon2, rad
    thigh_inertia: float       # I1 about the thigh COM, kg m^2
    shank_inertia: float       # I2 about the shank COM, kg m^2


# the fields of ActuatorGeometry with one value per joint (the config's per-joint lists)
PER_JOINT_FIELDS = ("mount_a", "mount_b", "stroke_min", "stroke_max", "force_sensor_range",
                    "max_velocity")


@dataclass(frozen=True)
class ActuatorGeometry:
    """The cylinder mounts of one kind of leg, one entry per joint in ``joint_names`` order:
    the rolling hip's first when the leg has one (SCalf's 3-DoF leg, docs/robots.md), then hip
    pitch and knee pitch (Fig. 5 and Table 2).

    Every cylinder is the triangle of Eq. 36/42: mounts a_i and b_i from the joint, the angle
    alpha_i between them, alpha_i = alpha0_i - theta_i. For the pitch joints alpha0 follows from
    Table 2's e-angles (:attr:`mount_angle_zero`); the rolling hip's is ``roll_mount_angle``.
    ``angles`` are e1..e4 in radians (converted from the config's unit at load time).
    """

    mount_a: Tuple[float, ...]        # a_i, m
    mount_b: Tuple[float, ...]        # b_i, m
    angles: Tuple[float, float, float, float]  # e1, e2, e3, e4, rad
    stroke_min: Tuple[float, ...]     # m
    stroke_max: Tuple[float, ...]     # m
    force_sensor_range: Tuple[float, ...]     # |f_i| the load cell reads, N
    max_velocity: Tuple[float, ...]           # |x_p'| its valve allows, m/s
    roll_mount_angle: Optional[float] = None  # the rolling hip's alpha at theta = 0, rad

    @property
    def n_joints(self) -> int:
        """Cylinders (= joints) per leg: 2 (the paper's leg) or 3 (with the rolling hip)."""
        return len(self.mount_a)

    @property
    def rolling_hip(self) -> bool:
        """Whether the leg has a rolling hip (its joint 0)."""
        return self.roll_mount_angle is not None

    @property
    def cylinder_labels(self) -> Tuple[str, ...]:
        """What messages call each cylinder: "rolling hip", "hip", "knee"."""
        return (("rolling hip",) if self.rolling_hip else ()) + ("hip", "knee")

    @functools.cached_property
    def a(self) -> np.ndarray:
        """Mount distances a_i as an array, m."""
        return np.asarray(self.mount_a, dtype=float)

    @functools.cached_property
    def b(self) -> np.ndarray:
        """Mount distances b_i as an array, m."""
        return np.asarray(self.mount_b, dtype=float)

    @functools.cached_property
    def angle_offsets(self) -> np.ndarray:
        """The constant angle offsets of the pitch joints in Eq. 36/42: [e1 + e2, e3 - e4], rad."""
        e1, e2, e3, e4 = self.angles
        return np.array([e1 + e2, e3 - e4])

    @functools.cached_property
    def mount_angle_zero(self) -> np.ndarray:
        """alpha0_i, the angle between the mounts at theta_i = 0, per joint, rad (Eq. 36:
        alpha_1 = pi/2 - theta1 - (e1 + e2), alpha_2 = pi - theta2 - (e3 - e4); the rolling
        hip's own ``roll_mount_angle`` first when there is one)."""
        pitch = np.array([np.pi / 2, np.pi]) - self.angle_offsets
        if self.rolling_hip:
            return np.concatenate([[float(self.roll_mount_angle)], pitch])
        return pitch

    def planar(self) -> "ActuatorGeometry":
        """The same cylinders without the rolling hip's (the paper's planar leg; itself when
        there is none)."""
        if not self.rolling_hip:
            return self
        return dataclasses.replace(self, roll_mount_angle=None,
                                   **{f: tuple(getattr(self, f)[1:]) for f in PER_JOINT_FIELDS})

    @functools.cached_property
    def geometric_min(self) -> np.ndarray:
        """Shortest length the triangle of Eq. 42 allows, |a - b|, m."""
        return np.abs(self.a - self.b)

    @functools.cached_property
    def geometric_max(self) -> np.ndarray:
        """Longest length the triangle of Eq. 42 allows, a + b, m."""
        return self.a + self.b

    @functools.cached_property
    def joint_constants(self) -> Tuple["kernels.JointConstants", ...]:
        """Per joint, the constants of :func:`kernels.joint_angle_of`/:func:`kernels.moment_arm_of`."""
        return tuple(kernels.JointConstants.of(a, b, c)
                     for a, b, c in zip(self.a, self.b, self.mount_angle_zero))

    @functools.cached_property
    def angle_kernels(self):
        """Per joint, c -> theta (Eq. 42) on numpy arrays."""
        return tuple(kernels.joint_angle_of(k) for k in self.joint_constants)

    @functools.cached_property
    def arm_kernels(self):
        """Per joint, c -> moment arm (corrected Eq. 44) on numpy arrays."""
        return tuple(kernels.moment_arm_of(k) for k in self.joint_constants)


@dataclass(frozen=True)
class FrictionParameters:
    """Asymmetric Coulomb-viscous-Stribeck friction of Eq. 35 (Nissing)."""

    viscous_extend: float            # B+, N s/m
    coulomb_extend: float            # Fc0+, N
    static_extend: float             # Fs0+, N
    stribeck_velocity_extend: float  # Cs+, m/s
    viscous_retract: float           # B-, N s/m
    coulomb_retract: float           # Fc0-, N
    static_retract: float            # Fs0-, N
    stribeck_velocity_retract: float  # Cs-, m/s

    @functools.cached_property
    def constants(self) -> "kernels.FrictionConstants":
        """The constants of :func:`kernels.friction_power_of`."""
        return kernels.FrictionConstants.of(self)

    @functools.cached_property
    def force_of_velocity(self):
        """f_f(x_p') (Eq. 35) as a function of the piston velocity."""
        return kernels.friction_force_of(self.constants)

    @functools.cached_property
    def power_of_velocity(self):
        """x_p' -> f_f(x_p') x_p' (Eq. 34/35) on numpy arrays."""
        return kernels.friction_power_of(self.constants)


KNEES = {"forward": 1.0, "backward": -1.0}   # where the knee points: Eq. 2's branch, its mirror


@dataclass(frozen=True)
class LegKind:
    """What one leg is made of: links and masses, cylinder mounts, and which way its knee
    bends (``knee`` +1: Eq. 2's branch theta2 in [0, pi], the knee pointing forward; -1: the
    leg is the mirror image of that one about its hip's vertical: theta2 in [-pi, 0], the knee
    pointing backward, and both cylinders mounted mirrored, so Eq. 36 and 42 hold for -theta).

    A rolling hip's angle is abduction-positive on every leg (the foot away from the trunk's
    midline); its cylinder lies inside the trunk and lengthens as the leg abducts, so its
    triangle angle is alpha0 + theta: mirror -1 on that joint, whichever way the knee bends."""

    leg: LegParameters
    actuator: ActuatorGeometry
    knee: float = 1.0

    @functools.cached_property
    def mirror(self) -> np.ndarray:
        """Per joint, the sign s_i with the triangle of Eq. 36/42 taking ``s_i * theta_i``
        (alpha_i = alpha0_i - s_i theta_i) and the signed moment arm ``s_i * arm_i``:
        [knee, knee] for the pitch joints, -1 for a rolling hip before them."""
        pitch = [self.knee, self.knee]
        return np.array(([-1.0] if self.actuator.rolling_hip else []) + pitch)

    def with_all_joints(self, sagittal) -> np.ndarray:
        """Per-joint values of the paper's two joints (..., 2) as values of every joint of this
        leg (..., n_joints): a rolling hip's 0 (precondition (a): its position is 0)."""
        sagittal = np.asarray(sagittal, dtype=float)
        if not self.actuator.rolling_hip:
            return sagittal
        out = np.zeros(sagittal.shape[:-1] + (self.actuator.n_joints,))
        out[..., 1:] = sagittal
        return out

    @functools.cached_property
    def mirrored(self) -> bool:
        """Whether any joint's sign is -1 (else ``mirror * x`` is ``x``)."""
        return bool(np.any(self.mirror != 1.0))


@dataclass(frozen=True)
class MotionLimits:
    """What a real trot may ask of the leg beyond the actuator's own limits (config
    ``robot.limits``; not in the paper, see docs/limits.md)."""

    max_joint_speed: float            # |theta_dot|, rad/s
    min_swing_time: float             # (1 - beta) T, s
    min_swing_setpoints: int          # setpoints a swing spans at the publisher's rate


@dataclass(frozen=True)
class RobotParameters:
    """The whole robot: legs, actuators, friction and body (Sec. 2, 3, 5). Built from the config
    by :func:`.config.robot_from_params`; its values live there only (no field that the config
    gives has a default here)."""

    leg: LegParameters               # the front legs' (and every leg's unless hind_leg)
    actuator: ActuatorGeometry       # the front legs' (and every leg's unless hind_actuator)
    friction: FrictionParameters
    gravity: float                   # m/s^2
    body_mass: float                 # M, kg
    hip_offset_x: float              # m
    hip_offset_z: float              # m
    body_acceleration: float         # a, m/s^2
    foot_radius: float               # r, m: the foot's sphere, which rolls in stance
    leg_names: Tuple[str, ...]
    front_legs: Tuple[str, ...]
    phase_offsets: Tuple[float, ...]
    reference_leg: str               # the leg the paper's tables report
    joint_names: Tuple[str, ...]     # per leg: [rolling hip,] hip pitch, knee pitch
    actuator_suffixes: Tuple[str, ...]
    limits: MotionLimits
    hydraulics: SupplyParameters
    # hind legs that differ from the front ones (config robot.hind.*; None: as the front's)
    hind_leg: Optional[LegParameters] = None
    hind_actuator: Optional[ActuatorGeometry] = None
    knees: Tuple[str, ...] = ()      # per leg, "forward" | "backward" (config robot.knees)

    @functools.cached_property
    def leg_kinds(self) -> Tuple[LegKind, ...]:
        """Each leg's :class:`LegKind`, in ``leg_names`` order (legs of one kind share the
        object: the model evaluates each kind once per call)."""
        made: dict = {}
        out = []
        for i, name in enumerate(self.leg_names):
            front = name in self.front_legs
            leg = self.leg if front or self.hind_leg is None else self.hind_leg
            act = self.actuator if front or self.hind_actuator is None else self.hind_actuator
            knee = KNEES[self.knees[i]] if self.knees else 1.0
            key = (front or (self.hind_leg is None and self.hind_actuator is None), knee)
            out.append(made.setdefault(key, LegKind(leg, act, knee)))
        return tuple(out)

    @functools.cached_property
    def uniform(self) -> bool:
        """Whether every leg is of one kind (SCalf): the model then takes its one-kind path."""
        return len(set(map(id, self.leg_kinds))) == 1

    def kind_groups(self, legs=None):
        """``[(kind, positions)]``: the legs ``legs`` (indices, default all) grouped by kind,
        ``positions`` indexing into ``legs``."""
        legs = list(range(len(self.leg_names))) if legs is None else list(legs)
        groups: dict = {}
        for pos, i in enumerate(legs):
            groups.setdefault(id(self.leg_kinds[i]), (self.leg_kinds[i], []))[1].append(pos)
        return [(kind, np.array(pos)) for kind, pos in groups.values()]

    @functools.cached_property
    def push_force_limit(self) -> np.ndarray:
        """The largest compression (push) each cylinder kind can exert, p_s A_A - p_t A_B, N > 0
        (a force of -push_force_limit in the package's tension-positive convention)."""
        return self.hydraulics.force_limits()[0]

    @functools.cached_property
    def pull_force_limit(self) -> np.ndarray:
        """The largest tension (pull) each cylinder kind can exert, p_s A_B - p_t A_A, N > 0."""
        return self.hydraulics.force_limits()[1]

    @functools.cached_property
    def hip_x(self) -> np.ndarray:
        """x of each leg's hip in the body frame {O_b}, m, in ``leg_names`` order."""
        return np.array([self.hip_offset_x if n in self.front_legs else -self.hip_offset_x
                         for n in self.leg_names])

    @property
    def reference_index(self) -> int:
        """Index of :attr:`reference_leg` in ``leg_names``."""
        return self.leg_names.index(self.reference_leg)

    @property
    def joint_names_full(self) -> Tuple[str, ...]:
        """``<leg>_<joint>`` for every leg and joint, leg-major."""
        return tuple(f"{leg}_{j}" for leg in self.leg_names for j in self.joint_names)

    @property
    def actuator_names(self) -> Tuple[str, ...]:
        """``<leg>_<cylinder>`` for every leg and actuator, leg-major."""
        return tuple(f"{leg}_{a}" for leg in self.leg_names for a in self.actuator_suffixes)

    @property
    def actuator_shape(self) -> Tuple[int, int]:
        """(legs, actuators per leg): the shape of every per-actuator array of the measuring
        side (the sensor path, the monitor, the analysis), from the description."""
        return (len(self.leg_names), len(self.joint_names))

    @property
    def n_joints(self) -> int:
        """Joints (= cylinders) per leg: 2 (the paper's planar leg) or 3 (SCalf's, with the
        rolling hip first)."""
        return len(self.joint_names)

    @property
    def rolling_hip(self) -> bool:
        """Whether each leg has a rolling hip, joint 0 (the paper's model holds it at 0): as
        its cylinders say (:attr:`ActuatorGeometry.rolling_hip`)."""
        return self.actuator.rolling_hip

    @property
    def sagittal(self) -> slice:
        """The joints the paper's model covers (hip and knee pitch, Sec. 3): the last two."""
        return slice(self.n_joints - 2, self.n_joints)

    def planar(self) -> "RobotParameters":
        """This robot with the paper's planar leg: the rolling hips and their cylinders left
        out (precondition (a)); itself when it has none. Its joint energy is the 3-DoF robot's
        (the model holds the rolling hips at 0), its supply has four valves fewer."""
        if not self.rolling_hip:
            return self
        h = self.hydraulics
        supply = dataclasses.replace(h, **{f: tuple(getattr(h, f)[1:])
                                           for f in SUPPLY_PER_JOINT})
        hind = None if self.hind_actuator is None else self.hind_actuator.planar()
        return dataclasses.replace(self, actuator=self.actuator.planar(), hind_actuator=hind,
                                   joint_names=self.joint_names[1:],
                                   actuator_suffixes=self.actuator_suffixes[1:],
                                   hydraulics=supply)

    def with_all_joints(self, sagittal) -> np.ndarray:
        """:meth:`LegKind.with_all_joints` (every kind of a robot has the same joints)."""
        return self.leg_kinds[0].with_all_joints(sagittal)

    @property
    def weight(self) -> float:
        """M g, N."""
        return self.body_mass * self.gravity

    @property
    def legs_mass(self) -> float:
        """The four legs' links (Table 1), kg."""
        return float(sum(k.leg.thigh_mass + k.leg.shank_mass for k in self.leg_kinds))


@dataclass(frozen=True)
class Gait:
    """Trot gait parameters of Sec. 4 (Fig. 6): S, T, H, H0, beta.

    Each field may be a float or a numpy array; arrays broadcast against each other, so one
    ``Gait`` can stand for a whole sweep of gaits (shape ``Gait.shape``).
    """

    step_length: float | np.ndarray      # S, m
    gait_cycle: float | np.ndarray       # T, s
    step_height: float | np.ndarray      # H, m
    standing_height: float | np.ndarray  # H0, m
    duty_cycle: float | np.ndarray       # beta

    @property
    def shape(self) -> Tuple[int, ...]:
        """Broadcast shape of the parameters (``()`` for a single gait)."""
        return np.broadcast_shapes(*(np.shape(getattr(self, n)) for n in GAIT_PARAMETER_NAMES))

    def arrays(self) -> "Gait":
        """The same gait with every field a float array of the common broadcast shape."""
        shape = self.shape
        return Gait(*(np.broadcast_to(np.asarray(getattr(self, n), dtype=float), shape)
                      for n in GAIT_PARAMETER_NAMES))

    def replace(self, **changes: float) -> "Gait":
        """A copy with some parameters changed."""
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict:
        """The five parameters by name."""
        return {n: getattr(self, n) for n in GAIT_PARAMETER_NAMES}

    def paper_velocity(self) -> float | np.ndarray:
        """v_r = 2S/T (Eq. 38), m/s."""
        return 2.0 * np.asarray(self.step_length) / np.asarray(self.gait_cycle)

    def stance_velocity(self) -> float | np.ndarray:
        """Body speed implied by the stance motion of Eq. 39, S/(beta T), m/s."""
        return (np.asarray(self.step_length)
                / (np.asarray(self.duty_cycle) * np.asarray(self.gait_cycle)))


def validate_gait(gait: Gait) -> None:
    """Check the ranges every gait must satisfy before any kinematics is evaluated (the rule
    table, :data:`.ranges.GAIT_RANGES`: the same ranges as the ROS parameters and options).

    Raises:
        InvalidParameterError: naming the first offending parameter and its range.
    """
    for rule in GAIT_RANGES:
        value = np.asarray(getattr(gait, rule.name), dtype=float)
        bad = rule.bad(value)
        if np.any(bad):
            shown = float(value if value.ndim == 0 else value[bad].ravel()[0])
            raise InvalidParameterError.plain(rule.name, shown, rule.why_not(shown))


def validate_start_cycles(value) -> float:
    """Return ``start_cycles``, the cycles of a walk's start ramp from stepping in place
    (monitor/schedule.py), if the rule table takes it, else raise."""
    why = RANGES["start_cycles"].why_not(value)
    if why is not None:
        raise InvalidParameterError.plain("start_cycles", value, why)
    return float(value)


def validate_velocity(value, name: str = "velocity") -> float:
    """Return a commanded speed, m/s, if it is a finite number > 0, else raise (``name`` is how
    the caller's user spells it)."""
    if not (np.isfinite(value) and value > 0):
        raise InvalidParameterError(name, value, "must be a finite number > 0 m/s")
    return float(value)


def validate_support_model(name: str) -> str:
    """Return ``name`` if it is a known support model, else raise."""
    if name not in SUPPORT_MODELS:
        raise InvalidParameterError("support_model", name, f"must be one of {SUPPORT_MODELS}")
    return name


def degrees_or_radians(values, unit: str) -> Tuple[float, ...]:
    """Convert Table 2's angles to radians from the unit the config states."""
    if unit == "degrees":
        return tuple(math.radians(v) for v in values)
    if unit == "radians":
        return tuple(float(v) for v in values)
    raise InvalidParameterError("robot.actuator.angle_unit", unit,
                                'must be "degrees" or "radians"')


def trot_pairs(robot: RobotParameters):
    """Leg index pairs that share a phase offset (RF with LH, LF with RH)."""
    offsets = np.mod(np.asarray(robot.phase_offsets, dtype=float), 1.0)
    pairs = []
    for value in np.unique(np.round(offsets, 12)):
        members = np.flatnonzero(np.isclose(offsets, value))
        if members.size != 2:
            raise ConfigError(f"robot.phase_offsets: a trot needs the legs in pairs of equal "
                              f"phase offset; offset {value:g} has {members.size} leg(s)")
        pairs.append(tuple(int(m) for m in members))
    return pairs
