"""The trunk's vertical motion over a trot: the ``trunk`` support model's bounce.

Below beta = 0.5 a trot has flight phases: for (0.5 - beta) T of every half cycle no foot
touches the ground, and the robot (trunk and legs, mass M) falls. The stance pair that lands
next must stop the fall and throw the robot up again, so the trunk moves up and down with the
half cycle. The paper's trajectory (Eq. 38-41) keeps the stance foot at -H0 in the hip frame,
which holds the trunk at one height: a robot walking it fights the bounce with its position
loops (docs/physics.md, "Why measured and predicted differ").

This module gives the bounce a robot can walk without that fight. Over one half cycle
(duration T/2, the stance of one diagonal pair then the flight before the other lands):

- stance, 0 <= tau <= beta T: the ground pushes with the impulse M g T / 2 that the whole half
  cycle's weight needs, as a blend of a constant force and a half sine,
  F(tau) = M g / (2 beta) [(1 - w) + w (pi / 2) sin(pi tau / (beta T))], w = 1 - 2 beta the
  flight's share of the half cycle. Since 1 - w = 2 beta, that is the weight M g all along
  plus a half sine that carries the flight's weight, of peak w pi M g / (4 beta). A long flight
  lands on the half sine, whose force rises from zero as a compliant leg's does; as the flight
  vanishes the force tends to the level stance's constant M g, so the model is continuous at
  beta = 0.5;
- flight, beta T < tau < T/2: z'' = -g.

The motion is periodic and symmetric: the trunk leaves the ground at +v0 and lands at -v0,
v0 = g (0.5 - beta) T / 2, at the same height. ``dz`` is measured from that height, so it is
zero at every touchdown and lift-off (the feet meet the ground where Eq. 39 puts them), below
zero in stance (the legs shorten) and above in flight. At beta >= 0.5 a foot is always down and
the trunk stays level (dz = 0, the ground carries M g at every instant).

All functions take the leg's own phase (t/T, any real): every leg sees the same bounce at its
own phase, because the bounce repeats every half cycle and the trot's pairs are half a cycle
apart.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

FLIGHT_DUTY_CYCLE = 0.5    # a trot with a duty cycle below this has flight phases


class VerticalMotion(NamedTuple):
    """The trunk's height above its touchdown height and the ground's vertical load."""

    dz: np.ndarray        # m
    dz_dot: np.ndarray    # m/s
    dz_ddot: np.ndarray   # m/s^2
    load: np.ndarray      # the feet's total vertical force / (M g): 1 + dz'' / g


def vertical_motion(duty_cycle, gait_cycle, phase, gravity: float) -> VerticalMotion:
    """The trunk's bounce at leg phase(s) ``phase``; arrays broadcast together.

    Args:
        duty_cycle: beta.
        gait_cycle: T, s.
        phase: The leg's phase t/T (any real; the bounce has period 1/2 in it).
        gravity: g, m/s^2.
    """
    beta = np.asarray(duty_cycle, dtype=float)
    period = np.asarray(gait_cycle, dtype=float)
    u = np.mod(np.asarray(phase, dtype=float), 0.5)
    shape = np.broadcast_shapes(beta.shape, period.shape, u.shape)
    edge = FLIGHT_DUTY_CYCLE
    flight_time = np.maximum(0.0, edge - beta) * period
    v0 = 0.5 * gravity * flight_time
    b = np.minimum(beta, edge)
    stance_time = b * period
    omega = np.pi / stance_time
    w = 1.0 - 2.0 * b                                   # the flight's share of a half cycle
    peak = w * gravity * np.pi / (4.0 * b)              # the half sine's F / M
    bouncing = beta < edge
    tau = u * period
    in_stance = tau <= stance_time
    # stance: z'' = peak sin(omega tau) (the constant part is the weight), from z = 0, z' = -v0
    s, c = np.sin(omega * tau), np.cos(omega * tau)
    a_st = peak * s
    v_st = -v0 + peak / omega * (1.0 - c)
    z_st = -v0 * tau + peak / omega * (tau - s / omega)
    # flight: z'' = -g from z = 0, z' = +v0 at lift-off
    tf = tau - stance_time
    a_fl = np.full(shape, -gravity)
    v_fl = v0 - gravity * tf
    z_fl = v0 * tf - 0.5 * gravity * tf ** 2
    zero = np.zeros(shape)
    dz = np.where(bouncing, np.where(in_stance, z_st, z_fl), zero)
    dz_dot = np.where(bouncing, np.where(in_stance, v_st, v_fl), zero)
    dz_ddot = np.where(bouncing, np.where(in_stance, a_st, a_fl), zero)
    return VerticalMotion(np.broadcast_to(dz, shape), np.broadcast_to(dz_dot, shape),
                          np.broadcast_to(dz_ddot, shape), 1.0 + dz_ddot / gravity)
