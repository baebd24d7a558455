"""Load ``config/*.yaml`` (the ``ros2 param`` format) into the frozen model descriptions.

Nodes receive the same file as ROS parameters; both paths end in :func:`robot_from_params` and
:func:`gait_from_params` on the same flat, dotted parameter names, so live and offline tools
build the same model by construction.
"""
from __future__ import annotations

import math
import os
import pathlib
import stat
from typing import Any, Dict, Mapping, Optional, Sequence

import numpy as np
import yaml

from ...shipped import candidates, shipped
from ...yamlio import load_params_text
from ..errors import ConfigError, InvalidParameterError
from ..ranges import is_number
from ..equations.hydraulics import cylinder_lengths
from .supply import PER_JOINT_FIELDS as SUPPLY_PER_JOINT, SupplyParameters
from .params import (KNEES, PER_JOINT_FIELDS, ActuatorGeometry, FrictionParameters, Gait,
                     LegParameters, MotionLimits, RobotParameters, degrees_or_radians, trot_pairs,
                     validate_gait, validate_start_cycles, validate_support_model)

PACKAGE = "scalf_energy_ros"
DEFAULT_CONFIG_NAME = "scalf.yaml"
CONFIG_ENV = "SCALF_ENERGY_CONFIG"
MAX_CONFIG_BYTES = 4 << 20
MAX_FOOT_RADIUS = 0.1   # m: beyond it the foot's roll is no longer a small part of a step

_LEG_FIELDS = [f.name for f in LegParameters.__dataclass_fields__.values()]
_FRICTION_FIELDS = [f.name for f in FrictionParameters.__dataclass_fields__.values()]
_SUPPLY_SCALARS = tuple(f for f in SupplyParameters.__dataclass_fields__
                        if f not in SUPPLY_PER_JOINT and f != "supply_mode")


def default_config_path() -> pathlib.Path:
    """Where the default config lives: $SCALF_ENERGY_CONFIG, the install's share, or the repo."""
    env = os.environ.get(CONFIG_ENV)
    if env:
        return pathlib.Path(env)
    path = shipped("config", DEFAULT_CONFIG_NAME)
    if path is None:
        raise ConfigError(f"no {DEFAULT_CONFIG_NAME} found (looked in "
                          + ", ".join(map(str, candidates("config", DEFAULT_CONFIG_NAME)))
                          + f"); set {CONFIG_ENV}")
    return path


def flatten(tree: Mapping[str, Any], prefix: str = "") -> Dict[str, Any]:
    """Nested dicts to dotted names, as ROS 2 flattens a parameter file."""
    flat: Dict[str, Any] = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            flat.update(flatten(value, name + "."))
        else:
            flat[name] = value
    return flat


def load_params(path: str | os.PathLike | Sequence[str | os.PathLike] | None = None,
                node_name: str | None = None) -> Dict[str, Any]:
    """Read a ``ros2 param`` YAML file into flat parameter names.

    The ``/**`` section applies to every node; a section named after ``node_name`` (with or
    without a leading slash) overrides it, as ``--params-file`` does. A sequence of files is
    read in order, each one's values replacing the ones before, as repeated ``--params-file``
    options are: a complete config, then overlays (``config/twins/``). An empty sequence, like
    None, is the default config.

    Raises:
        ConfigError: a file is missing, not YAML, or not in the ``ros2 param`` layout.
    """
    if isinstance(path, (list, tuple)):
        if not path:
            return _load_one(None, node_name)
        flat: Dict[str, Any] = {}
        for one in path:
            flat.update(_load_one(one, node_name))
        return flat
    return _load_one(path, node_name)


def _load_one(path, node_name) -> Dict[str, Any]:
    """:func:`load_params` of one file (None: the default config)."""
    path = pathlib.Path(path) if path is not None else default_config_path()
    try:
        info = path.stat()
        if not stat.S_ISREG(info.st_mode):
            raise ConfigError(f"config {path} is not a regular file")
        if info.st_size > MAX_CONFIG_BYTES:
            raise ConfigError(f"config {path} is larger than {MAX_CONFIG_BYTES >> 20} MiB")
        doc = load_params_text(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ConfigError(f"cannot read config {path}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"config {path} is not a text (UTF-8) file") from None
    except yaml.YAMLError as exc:
        first = str(exc).splitlines()[0] if str(exc) else "syntax error"
        raise ConfigError(f"config {path} is not valid YAML: {first}") from None
    if not isinstance(doc, Mapping):
        raise ConfigError(f"config {path} must map node names to 'ros__parameters'")
    flat: Dict[str, Any] = {}
    sections = ["/**", "**"]
    if node_name:
        sections += [node_name.lstrip("/"), "/" + node_name.lstrip("/")]
    for section in sections:
        body = doc.get(section)
        if body is None:
            continue
        if not isinstance(body, Mapping) or "ros__parameters" not in body:
            raise ConfigError(f"config {path}: section {section!r} has no 'ros__parameters'")
        flat.update(flatten(body["ros__parameters"]))
    if not flat:
        raise ConfigError(f"config {path} has no '/**: ros__parameters:' section")
    return flat


def _get(params: Mapping[str, Any], name: str) -> Any:
    try:
        return params[name]
    except KeyError:
        raise ConfigError(f"parameter {name!r} is missing from the configuration") from None


def _floats(params: Mapping[str, Any], name: str, count: int, per: str = "") -> tuple:
    """``count`` numbers; ``per`` "joint": one per joint of robot.joint_names (the message
    says so: the description's joints and its lists do not agree)."""
    value = _get(params, name)
    try:
        values = tuple(number(v, name) for v in value)
    except (TypeError, ConfigError):
        raise ConfigError(f"parameter {name!r} must be a list of {count} numbers, not "
                          f"{value!r}"[:300]) from None
    if len(values) != count:
        why = (f", one per joint of robot.joint_names {list(params['robot.joint_names'])}"
               if per == "joint" else "")
        raise ConfigError(f"parameter {name!r} must have {count} values{why}, not "
                          f"{len(values)}")
    return values


def check_finite(params: Mapping[str, Any], prefix: str) -> None:
    """Every number under ``prefix`` (``robot.``, ``physics.``, ``optimize.``) is finite: the
    one rule that a description holds no NaN or infinity (YAML's ``.nan`` and ``.inf`` are
    floats, and a range check such as ``mass <= 0`` lets NaN through).

    Raises:
        ConfigError: naming the first parameter that is not.
    """
    for name, value in params.items():
        if not str(name).startswith(prefix) or isinstance(value, (str, bool)):
            continue
        values = value if isinstance(value, (list, tuple)) else [value]
        for v in values:
            if is_number(v) and not math.isfinite(v):
                raise ConfigError(f"parameter {name!r} must be finite, not {value!r}")


def robot_from_params(params: Mapping[str, Any]) -> RobotParameters:
    """Build the robot description from flat ``robot.*`` parameters (config file or node).

    Raises:
        ConfigError: a parameter is missing, of the wrong type, not finite or out of range.
    """
    check_finite(params, "robot.")
    try:
        return _robot_from_params(params)
    except (TypeError, ValueError, AttributeError) as exc:
        if isinstance(exc, (ConfigError, InvalidParameterError)):
            raise
        raise ConfigError(f"robot parameters are malformed: {exc}") from None


def _leg_of(params: Mapping[str, Any], prefix: str) -> LegParameters:
    """Table 1's link parameters under ``prefix`` (``robot.leg.``)."""
    return LegParameters(**{f: _float(params, prefix + f) for f in _LEG_FIELDS})


def n_joints_of(params: Mapping[str, Any]) -> int:
    """Joints per leg the description names (``robot.joint_names``): every per-joint list of
    the description has this many values."""
    return len(_get(params, "robot.joint_names"))


def _actuator_of(params: Mapping[str, Any], prefix: str) -> ActuatorGeometry:
    """The cylinder mounts and limits under ``prefix`` (``robot.actuator.``), one value per
    joint (Table 2 for the pitch joints; ``roll_mount_angle`` for a rolling hip)."""
    unit = str(_get(params, prefix + "angle_unit"))
    angles = degrees_or_radians(_floats(params, prefix + "angles", 4), unit)
    n = n_joints_of(params)
    per_joint = {f: _floats(params, prefix + f, n, "joint") for f in PER_JOINT_FIELDS}
    roll = None       # read only for a rolling hip (a node declares it for every robot)
    if n == 3:
        roll = degrees_or_radians([_float(params, prefix + "roll_mount_angle")], unit)[0]
    return ActuatorGeometry(angles=angles, roll_mount_angle=roll, **per_joint)


def number(value: Any, name: str) -> float:
    """The one rule of a number in a configuration: a float or an int, as ``ros2 param`` types
    it. Never a YAML ``true``/``false`` (``float(True)`` is 1.0: ``body_mass: true`` was a
    trunk of 1 kg), nor a quoted ``"0.25"``, which a node refuses as a string: a file that
    a node refuses is refused by the tools too.

    Raises:
        ConfigError: naming ``name``.
    """
    if not is_number(value):
        raise ConfigError(f"parameter {name!r} must be a number, not {value!r}"[:300])
    return float(value)


def whole_number(value: Any, name: str) -> int:
    """:func:`number`'s rule for a count: a whole number (``3``, ``3.0``), never ``2.7``
    (``int`` would make it 2) nor ``true``."""
    x = number(value, name)
    if not x.is_integer():
        raise ConfigError(f"parameter {name!r} must be a whole number, not {value!r}")
    return int(x)


def _float(params: Mapping[str, Any], name: str) -> float:
    return number(_get(params, name), name)


def _hind(params: Mapping[str, Any], part: str, build):
    """The hind legs' ``part`` (``leg`` or ``actuator``): the front's parameters with those
    ``robot.hind.<part>.*`` gives instead; None when it gives none (hind = front)."""
    given = {k: v for k, v in params.items() if k.startswith(f"robot.hind.{part}.")}
    if not given:
        return None
    unknown = sorted(k for k in given
                     if f"robot.{part}.{k[len(f'robot.hind.{part}.'):]}" not in params)
    if unknown:
        raise ConfigError(f"{unknown[0]}: no such parameter (robot.hind.{part}.* overrides "
                          f"robot.{part}.* for the hind legs)")
    merged = dict(params)
    merged.update({f"robot.{part}." + k[len(f"robot.hind.{part}."):]: v
                   for k, v in given.items()})
    return build(merged, f"robot.{part}.")


def refuse_moved(params: Mapping[str, Any]) -> None:
    """A config of before 2026-12-25 gave the foot's radius as the twin's
    ``physics.foot_radius``; the model's velocity law reads it now, as ``robot.foot_radius``.
    Such a config is told where it went, not read with one of the two values ignored (the
    robot's loader and the twin's both call this).

    Raises:
        ConfigError: ``physics.foot_radius`` is given.
    """
    if "physics.foot_radius" in params:
        raise ConfigError("parameter 'physics.foot_radius' is now 'robot.foot_radius': the "
                          "model's velocity law rolls the foot too (docs/model.md); move it "
                          "under robot:")


def _foot_radius(params: Mapping[str, Any]) -> float:
    """``robot.foot_radius``, m (:func:`refuse_moved` first)."""
    refuse_moved(params)
    return _float(params, "robot.foot_radius")


def _knees(params: Mapping[str, Any], n_legs: int) -> tuple:
    """``robot.knees``: per leg, "forward" (Eq. 2's branch) or "backward"; all forward when
    not given."""
    if "robot.knees" not in params:
        return ()
    knees = tuple(str(k) for k in _get(params, "robot.knees"))
    if len(knees) != n_legs or any(k not in KNEES for k in knees):
        raise ConfigError(f"robot.knees {list(knees)} must give one of {sorted(KNEES)} for "
                          f"each of the {n_legs} legs of robot.leg_names")
    return knees


def _robot_from_params(params: Mapping[str, Any]) -> RobotParameters:
    leg_names = tuple(str(n) for n in _get(params, "robot.leg_names"))
    _check_shape(leg_names, _get(params, "robot.joint_names"))
    leg = _leg_of(params, "robot.leg.")
    friction = FrictionParameters(
        **{f: _float(params, f"robot.friction.{f}") for f in _FRICTION_FIELDS})
    actuator = _actuator_of(params, "robot.actuator.")
    limits = MotionLimits(
        max_joint_speed=_float(params, "robot.limits.max_joint_speed"),
        min_swing_time=_float(params, "robot.limits.min_swing_time"),
        min_swing_setpoints=whole_number(_get(params, "robot.limits.min_swing_setpoints"),
                                         "robot.limits.min_swing_setpoints"))
    hydraulics = supply_from_params(params)
    robot = RobotParameters(
        leg=leg, actuator=actuator, friction=friction,
        gravity=_float(params, "robot.gravity"),
        body_mass=_float(params, "robot.body_mass"),
        hip_offset_x=_float(params, "robot.hip_offset_x"),
        hip_offset_z=_float(params, "robot.hip_offset_z"),
        body_acceleration=_float(params, "robot.body_acceleration"),
        foot_radius=_foot_radius(params),
        leg_names=leg_names,
        front_legs=tuple(str(n) for n in _get(params, "robot.front_legs")),
        phase_offsets=_floats(params, "robot.phase_offsets", len(leg_names)),
        reference_leg=str(_get(params, "robot.reference_leg")),
        joint_names=tuple(str(n) for n in _get(params, "robot.joint_names")),
        actuator_suffixes=tuple(str(n) for n in _get(params, "robot.actuator.names")),
        limits=limits, hydraulics=hydraulics,
        hind_leg=_hind(params, "leg", _leg_of), hind_actuator=_hind(params, "actuator", _actuator_of),
        knees=_knees(params, len(leg_names)))
    _check_robot(robot)
    return robot


def supply_from_params(params: Mapping[str, Any],
                       supply_mode: Optional[str] = None) -> SupplyParameters:
    """The hydraulic supply from the flat ``robot.hydraulics.*`` parameters (``supply_mode``
    overrides the configured mode: the studies' ``--supply-mode``).

    Raises:
        ConfigError: a parameter is missing or not a number; InvalidParameterError: a value
            breaks a rule of :func:`.supply_params.validate_supply`.
    """
    if "robot.actuator.max_force" in params:
        raise ConfigError("robot.actuator.max_force is no longer a parameter: the force limits "
                          "follow from robot.hydraulics (supply pressure and areas) and the "
                          "sensor's full scale is robot.actuator.force_sensor_range "
                          "(docs/hydraulics.md)")
    prefix = "robot.hydraulics."
    values = {name: _float(params, prefix + name) for name in _SUPPLY_SCALARS}
    n = n_joints_of(params)
    values.update({name: _floats(params, prefix + name, n, "joint")
                   for name in SUPPLY_PER_JOINT})
    mode = supply_mode if supply_mode is not None else str(_get(params, prefix + "supply_mode"))
    return SupplyParameters(supply_mode=mode, **values)


def _check_shape(leg_names, joint_names) -> None:
    """What the package covers: four legs of two sagittal joints each (the paper's leg), with a
    rolling hip before them or not (SCalf's); the rest is refused with one line, before any
    other parameter is read."""
    if len(leg_names) != 4:
        raise ConfigError(f"robot.leg_names names {len(leg_names)} legs: the model (the "
                          "paper's) is a quadruped trot, four legs in two diagonal pairs; other "
                          "leg counts (a hexapod, a biped) are not supported")
    if isinstance(joint_names, (str, bytes)) or not isinstance(joint_names, (list, tuple)):
        raise ConfigError("robot.joint_names must be a list of joint names")
    if len(joint_names) not in (2, 3) or len(set(map(str, joint_names))) != len(joint_names) \
            or not all(str(j) for j in joint_names):
        raise ConfigError(f"robot.joint_names {list(joint_names)} must name 2 or 3 distinct "
                          "joints per leg: [hip_roll,] hip_pitch, knee_pitch (a rolling hip "
                          "first, then the two pitch joints of the paper's planar leg), each "
                          "driven by one cylinder")


def _check_robot(robot: RobotParameters) -> None:
    if len(set(robot.leg_names)) != 4 or not all(robot.leg_names):
        raise ConfigError("robot.leg_names must name four distinct legs")
    trot_pairs(robot)                    # the legs in two diagonal pairs (raises if not)
    if robot.reference_leg not in robot.leg_names:
        raise ConfigError(f"robot.reference_leg {robot.reference_leg!r} is not one of "
                          f"robot.leg_names {list(robot.leg_names)}")
    if len(robot.actuator_suffixes) != robot.n_joints or len(set(robot.actuator_suffixes)) \
            != robot.n_joints:
        raise ConfigError(f"robot.actuator.names {list(robot.actuator_suffixes)} must name "
                          f"{robot.n_joints} distinct cylinders, one per joint of "
                          f"robot.joint_names {list(robot.joint_names)}")
    if not set(robot.front_legs) <= set(robot.leg_names) or len(robot.front_legs) != 2:
        raise ConfigError(f"robot.front_legs {list(robot.front_legs)} must name two of "
                          f"robot.leg_names {list(robot.leg_names)}")
    for act in {id(k.actuator): k.actuator for k in robot.leg_kinds}.values():
        for lo, hi, gmin, gmax in zip(act.stroke_min, act.stroke_max, act.geometric_min,
                                      act.geometric_max):
            if not gmin < lo < hi < gmax:
                raise ConfigError(f"cylinder stroke [{lo}, {hi}] m must lie inside the "
                                  f"geometric range ({gmin:.5f}, {gmax:.5f}) m of Eq. 42")
        if act.rolling_hip:
            _check_rolling_hip(act)
    if robot.body_mass <= 0 or robot.gravity <= 0:
        raise ConfigError("robot.body_mass and robot.gravity must be > 0")
    if not 0.0 <= robot.foot_radius <= MAX_FOOT_RADIUS:
        raise ConfigError(f"robot.foot_radius must lie in [0, {MAX_FOOT_RADIUS}] m (0: a point "
                          f"foot), not {robot.foot_radius}")
    hind = robot.hind_actuator or robot.actuator
    positive = {"robot.actuator.force_sensor_range": robot.actuator.force_sensor_range,
                "robot.actuator.max_velocity": robot.actuator.max_velocity,
                "robot.hind.actuator.force_sensor_range": hind.force_sensor_range,
                "robot.hind.actuator.max_velocity": hind.max_velocity,
                "robot.limits.max_joint_speed": (robot.limits.max_joint_speed,),
                "robot.limits.min_swing_time": (robot.limits.min_swing_time,),
                "robot.limits.min_swing_setpoints": (robot.limits.min_swing_setpoints,)}
    for name, values in positive.items():
        if not all(math.isfinite(v) and v > 0 for v in values):
            raise ConfigError(f"{name} must be finite and > 0, not {list(values)}")


def _check_rolling_hip(act: ActuatorGeometry) -> None:
    """The rolling hip's cylinder must hold the paper's position (theta0 = 0) inside its stroke,
    with its triangle open (0 < alpha0 < pi): the trajectory holds it there."""
    alpha0 = float(act.mount_angle_zero[0])
    if not 0.0 < alpha0 < math.pi:
        raise ConfigError(f"robot.actuator.roll_mount_angle {alpha0:.4f} rad must lie in "
                          "(0, pi): the angle between the rolling hip's mounts at theta0 = 0")
    c0 = float(cylinder_lengths(act, np.zeros(act.n_joints))[0])      # Eq. 36 at theta = 0
    if not act.stroke_min[0] < c0 < act.stroke_max[0]:
        raise ConfigError(f"the rolling hip's cylinder is {c0:.4f} m long at theta0 = 0 (its "
                          f"mounts and roll_mount_angle), outside its stroke "
                          f"[{act.stroke_min[0]}, {act.stroke_max[0]}] m")


def gait_from_params(params: Mapping[str, Any]) -> Gait:
    """The default gait (Table 4) from the flat top-level parameters."""
    gait = Gait(**{n: _float(params, n) for n in
                   ("step_length", "gait_cycle", "step_height", "standing_height",
                    "duty_cycle")})
    validate_gait(gait)
    return gait


def start_cycles_from_params(params: Mapping[str, Any]) -> float:
    """The cycles of a walk's start ramp (``start_cycles``; 0 where a config has none: the
    full stride from the first step), by the rule table."""
    return validate_start_cycles(params.get("start_cycles", 0.0))


def support_from_params(params: Mapping[str, Any]) -> str:
    """The configured support model name."""
    return validate_support_model(str(params.get("support_model", "paper")))


def load_config(path: str | os.PathLike | None = None):
    """Load robot, default gait and support model from a config file.

    Returns:
        ``(RobotParameters, Gait, support_model)``.
    """
    params = load_params(path)
    return robot_from_params(params), gait_from_params(params), support_from_params(params)
