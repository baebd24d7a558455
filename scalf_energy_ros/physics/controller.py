"""The twin's joint controller, as a real robot's would be: PD plus feed-forward per joint,
turned into a cylinder force through the actuator's moment arm and saturated.

tau = g tau_ff + kp (theta_d - theta) + kd (theta_dot_d - theta_dot), with g the share of the
bus's feed-forward that the servo loops add (``physics.feedforward_gain``; 1: all of it, 0:
position loops alone). The setpoint is extrapolated by its velocity for at most
``setpoint_hold`` after its stamp and held after that (position frozen, velocity zero,
feed-forward kept: a robot whose commands stop stands still); the cylinder force is
tau / (dc/dtheta) (MuJoCo's moment of the tendon about its joint), clipped to what the supply
gives (push ``p_s A_A - p_t A_B``, pull ``p_s A_B - p_t A_A``: robot.hydraulics). Pure numpy:
the moment arm comes in as an argument.
"""
from __future__ import annotations

import math
from collections import deque
from typing import Deque, NamedTuple, Optional

import numpy as np

from ..model.description.params import RobotParameters
from .params import PhysicsParameters


class JointCommand(NamedTuple):
    """One joint setpoint of all legs: time, theta_d, theta_dot_d, tau_ff, shape (n_legs, n_joints).
    (A named tuple: one is made every control tick, and it is the cheapest immutable record.)"""

    t: float
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


class JointController:
    """Joint PD + feed-forward to cylinder forces (MuJoCo's sign: positive lengthens)."""

    def __init__(self, robot: RobotParameters, physics: PhysicsParameters) -> None:
        self.kp = np.asarray(physics.kp, dtype=float)
        self.kd = np.asarray(physics.kd, dtype=float)
        self.feedforward_gain = float(physics.feedforward_gain)
        self.hold = float(physics.setpoint_hold)
        self.limit = np.asarray(robot.push_force_limit, dtype=float)   # lengthening: push
        self._low = -np.asarray(robot.pull_force_limit, dtype=float)   # shortening: pull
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
        g = self.feedforward_gain
        ff = cmd.effort if g == 1.0 else g * cmd.effort
        return ff + self.kp * (q_d - theta) + self.kd * (qd_d - theta_dot)

    def cylinder_force(self, tau, moment) -> np.ndarray:
        """Cylinder force for joint torque ``tau`` through ``moment`` = dc/dtheta, saturated."""
        # inside the strokes the moment arm never vanishes (Eq. 44: a sin psi > 0); a degenerate
        # one (a tendon through its joint) gives no force rather than an infinite one
        if np.abs(moment).min() <= 1e-9:
            return np.zeros_like(tau)
        force = tau / moment
        clipped = np.minimum(np.maximum(force, self._low), self.limit)   # np.clip, 2x faster
        if (clipped != force).any():
            self.saturated += 1
        return clipped


class SetpointBuffer:
    """The setpoints received, played back ``delay`` s late and interpolated between stamps.

    A real bus delivers setpoints with jitter and in bursts; a controller that took each one as
    it came would follow a staircase. Like a jitter buffer, this one answers "what was the
    setpoint at t - delay" from the stamps: linear between the two setpoints around that time,
    the newest one (extrapolated and held by :class:`JointController`) when none is later.
    """

    def __init__(self, delay: float, size: int = 1000) -> None:
        self.delay = float(delay)
        self._items: Deque[JointCommand] = deque(maxlen=int(size))

    def add(self, cmd: JointCommand) -> bool:
        """Keep a setpoint; False (not kept) when its stamp is not after the newest one."""
        if self._items and cmd.t <= self._items[-1].t:
            return False
        self._items.append(cmd)
        return True

    @property
    def newest(self) -> Optional[float]:
        """The stamp of the newest setpoint, s (None before the first one)."""
        return self._items[-1].t if self._items else None

    def covers(self, t: float) -> bool:
        """Whether a setpoint at or after ``t - delay`` has come (no extrapolation at t)."""
        return bool(self._items) and self._items[-1].t >= t - self.delay

    def at(self, t: float) -> Optional[JointCommand]:
        """The setpoint for control time ``t`` (None before the first one)."""
        items = self._items
        if not items:
            return None
        when = t - self.delay
        while len(items) > 2 and items[1].t <= when:       # drop what is behind for good
            items.popleft()
        a = items[0]
        if when <= a.t or len(items) == 1:
            return a
        b = items[1]
        if when >= b.t:
            return b
        w = (when - a.t) / (b.t - a.t)
        return JointCommand(when, a.position + w * (b.position - a.position),
                            a.velocity + w * (b.velocity - a.velocity),
                            a.effort + w * (b.effort - a.effort))


def finite_command(cmd: JointCommand) -> bool:
    """Whether every number of a command is finite (the twin's first check)."""
    return (math.isfinite(cmd.t) and bool(np.all(np.isfinite(cmd.position)))
            and bool(np.all(np.isfinite(cmd.velocity))) and bool(np.all(np.isfinite(cmd.effort))))
