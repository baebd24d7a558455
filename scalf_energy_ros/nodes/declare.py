"""Node parameters from the schema (nodes/parameters.py) and from config/: descriptors with
ranges, declaration, validation of live changes, and the robot's read-only parameters."""
from __future__ import annotations

from typing import Dict, List, Optional, Sequence

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.node import Node
from rclpy.parameter import Parameter

from ..model.description.config import load_params, robot_from_params
from ..model.description.params import RobotParameters
from .parameters import Param, ParameterError, by_name


def float_range(lo: float, hi: float) -> List[FloatingPointRange]:
    """A continuous floating-point range for a descriptor."""
    return [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]


def describe(description: str, lo: Optional[float] = None, hi: Optional[float] = None,
             read_only: bool = False, dynamic: bool = False) -> ParameterDescriptor:
    """A ParameterDescriptor with an optional floating-point range."""
    d = ParameterDescriptor(description=description, read_only=read_only,
                            dynamic_typing=dynamic)
    if lo is not None and hi is not None:
        d.floating_point_range = float_range(lo, hi)
    return d


def descriptor(p: Param) -> ParameterDescriptor:
    """The ROS descriptor of a schema entry: description, range, choices, read-only."""
    d = ParameterDescriptor(description=p.description, read_only=not p.live)
    if p.type is float and p.lo is not None and p.hi is not None:
        d.floating_point_range = float_range(p.lo, p.hi)
    elif p.type is int and p.lo is not None and p.hi is not None:
        d.integer_range = [IntegerRange(from_value=int(p.lo), to_value=int(p.hi), step=1)]
    if p.choices:
        d.additional_constraints = "one of: " + ", ".join(p.choices)
    if not p.live:
        d.additional_constraints = (d.additional_constraints + "; " if p.choices else "") + \
            "read-only: restart the node to change it"
    return d


def declare_schema(node: Node, schema: Sequence[Param],
                   config: Optional[Dict[str, object]] = None,
                   overrides: Optional[Dict[str, object]] = None) -> Dict[str, object]:
    """Declare a node's parameters from its schema (``nodes.parameters``) and check the values
    it starts with (defaults, ``-p``, ``--params-file``) by the same table. ``overrides``
    replaces defaults (a node made in code, e.g. the recorder of ``scalf-energy record``).

    Returns:
        {name: value} as the node starts.

    Raises:
        ParameterError: a start-up value of the wrong type or out of range (one line).
    """
    from rclpy.exceptions import (InvalidParameterTypeException,
                                  InvalidParameterValueException,
                                  ParameterUninitializedException)
    config = config if config is not None else config_defaults()
    values = {}
    for p in schema:
        default = (overrides or {}).get(p.name)
        if default is None:
            default = p.default_from(config)
        if p.type is list and not default:
            default = Parameter.Type.STRING_ARRAY
        try:
            node.declare_parameter(p.name, default, descriptor(p))
        except (InvalidParameterValueException, InvalidParameterTypeException) as exc:
            # the schema's own words for the value given (rclpy's descriptor check speaks of
            # "Invalid parameter value (1.5) for parameter. Reason: ..."); rclpy's, if none
            given = getattr(getattr(node, "_parameter_overrides", {}).get(p.name), "value", None)
            why = p.check(given) if given is not None else None
            if why is None:
                text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
                why = f"parameter {p.name}: {text}"
            raise ParameterError(why) from None
        try:
            value = node.get_parameter(p.name).value
        except ParameterUninitializedException:      # an empty list declared by its type
            value = []
        why = p.check(value)
        if why is not None:
            raise ParameterError(why)
        values[p.name] = value
    return values


def schema_check(schema: Sequence[Param], params) -> Optional[str]:
    """Why a set of ``rclpy.Parameter`` changes breaks the schema (None if it does not)."""
    table = by_name(schema)
    for param in params:
        entry = table.get(param.name)
        if entry is not None:
            why = entry.check(param.value)
            if why is not None:
                return why
    return None


def config_defaults() -> Dict[str, object]:
    """The flat parameters of the installed config/scalf.yaml (the nodes' defaults)."""
    return load_params()


def declare_robot_parameters(node: Node, defaults: Dict[str, object]) -> RobotParameters:
    """Declare every ``robot.*`` parameter (read-only) and build the robot from them.

    The values come from ``--params-file config/scalf.yaml`` when given, else from the
    installed config; either way :func:`robot_from_params` builds the model, as the tools do.
    """
    return robot_from_params(declare_constants(node, defaults, "robot."))


def declare_constants(node: Node, defaults: Dict[str, object], prefix: str) -> Dict[str, object]:
    """Declare every config parameter under ``prefix`` read-only; their values as the node has
    them (``--params-file`` overrides the installed config, and may add what the installed one
    leaves out: a robot's ``robot.hind.*`` or ``robot.knees``)."""
    given = {name: p.value for name, p in getattr(node, "_parameter_overrides", {}).items()
             if name.startswith(prefix) and name not in defaults}
    values = {**defaults, **given}
    names = sorted(k for k in values if k.startswith(prefix))
    for name in names:
        node.declare_parameter(name, values[name],
                               describe(f"constant (config/scalf.yaml): {name}",
                                        read_only=True, dynamic=True))
    return {n: node.get_parameter(n).value for n in names}


def result(ok: bool, reason: str = "") -> SetParametersResult:
    """A SetParametersResult."""
    return SetParametersResult(successful=ok, reason=reason)
