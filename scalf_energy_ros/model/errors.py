"""Exceptions of the model core: every invalid input names the parameter and its limit."""
from __future__ import annotations

from ..errors import ScalfError


class ModelError(ScalfError):
    """Base class of the model core's errors (a :class:`ScalfError`, deliberately not also a
    ``ValueError``: an ``except ValueError`` meant for ``float("x")`` must not swallow them)."""


class InvalidParameterError(ModelError):
    """A gait or robot parameter is outside its valid range.

    Attributes:
        parameter: The parameter's name, as the CLI and the ROS parameters spell it.
        limit: A human-readable statement of the valid range.
    """

    def __init__(self, parameter: str, value: object, limit: str) -> None:
        self.parameter = parameter
        self.value = value
        self.limit = limit
        super().__init__(f"{parameter}={value!r} is invalid: {limit}")

    @classmethod
    def plain(cls, parameter: str, value: object, message: str) -> "InvalidParameterError":
        """The same error with a message of its own (a command-line option's words, where
        ``name=value is invalid`` would speak the code's language)."""
        err = cls(parameter, value, message)
        err.args = (message,)
        return err


class UnreachableError(ModelError):
    """A foot position is outside the leg's workspace (Eq. 2-3 have no real solution)."""

    def __init__(self, message: str, parameter: str = "foot position") -> None:
        self.parameter = parameter
        super().__init__(message)


class StrokeLimitError(ModelError):
    """A cylinder length leaves the stroke limits or the geometric range of Eq. 42."""

    def __init__(self, message: str, parameter: str = "cylinder length") -> None:
        self.parameter = parameter
        super().__init__(message)


class GaitLimitError(ModelError):
    """A gait asks more of the robot than its limits allow (swing time, joint speed, piston
    speed, cylinder force: config ``robot.limits`` and ``robot.actuator``)."""

    def __init__(self, message: str, parameter: str = "gait") -> None:
        self.parameter = parameter
        super().__init__(message)


class ConfigError(ModelError):
    """The configuration file is missing, malformed or lacks a parameter."""
