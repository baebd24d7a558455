"""The twin's joint controller, as a real robot's would be: PD plus feed-forward per joint,
turned into a cylinder force through the actuator's moment arm and saturated.

tau = tau_ff + kp (theta_d - theta) + kd (theta_dot_d - theta_dot), with the setpoint extrapolated
by its velocity for at most ``setpoint_hold`` after its stamp and held after that; the cylinder
force is tau / (dc/dtheta) (MuJoCo's moment of the tendon about its joint), clipped to
``max_force``. Pure numpy: the moment arm comes in as an argument.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.params import RobotParameters
from .params import PhysicsParameters


@dataclass(frozen=True)
class JointCommand:
    """One joint setpoint of all legs: time, theta_d, theta_dot_d, tau_ff, shape (n_legs, 2)."""

    t: float
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


class JointController:
    """Joint PD + feed-forward to cylinder forces (MuJoCo's sign: positive lengthens)."""

    def __init__(self, robot: RobotParameters, physics: PhysicsParameters) -> None:
        self.kp = np.asarray(physics.kp, dtype=float)
        self.kd = np.asarray(physics.kd, dtype=float)
        self.hold = float(physics.setpoint_hold)
        self.limit = np.asarray(robot.actuator.max_force, dtype=float)
        self.saturated = 0          # control ticks in which some cylinder hit its force limit

    def target(self, cmd: JointCommand, t: float):
        """(theta_d, theta_dot_d) at time ``t``: extrapolated up to ``hold`` s, then held."""
        age = min(max(t - cmd.t, 0.0), self.hold)
        if age >= self.hold:
            return cmd.position + cmd.velocity * self.hold, np.zeros_like(cmd.velocity)
        return cmd.position + cmd.velocity * age, cmd.velocity

    def torque(self, cmd: JointCommand, t: float, theta, theta_dot) -> np.ndarray:
        """The commanded joint torque, N m."""
        q_d, qd_d = self.target(cmd, t)
        effort = cmd.effort if t - cmd.t < self.hold else np.zeros_like(cmd.effort)
        return effort + self.kp * (q_d - theta) + self.kd * (qd_d - theta_dot)

    def cylinder_force(self, tau, moment) -> np.ndarray:
        """Cylinder force for joint torque ``tau`` through ``moment`` = dc/dtheta, saturated."""
        with np.errstate(divide="ignore", invalid="ignore"):
            force = np.where(np.abs(moment) > 1e-9, tau / moment, 0.0)
        clipped = np.clip(force, -self.limit, self.limit)
        if not np.array_equal(clipped, force):
            self.saturated += 1
        return clipped


def finite_command(cmd: JointCommand) -> bool:
    """Whether every number of a command is finite (the twin's first check)."""
    return (math.isfinite(cmd.t) and bool(np.all(np.isfinite(cmd.position)))
            and bool(np.all(np.isfinite(cmd.velocity))) and bool(np.all(np.isfinite(cmd.effort))))
