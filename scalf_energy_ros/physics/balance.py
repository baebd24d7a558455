"""The twin's balance controller on the free base: the robot's own reactive layer, under the
bus's trot (pure numpy; the twin hands it the trunk's state and the feet's contacts).

The trajectory publisher sends the paper's trot, whose rolling hips stay at 0. Walking free,
nothing in that trot holds the trunk's roll: on a diagonal pair of point feet the trunk is an
inverted pendulum about the line between them (it falls sideways in about 1.1 s). Like the
reactive layers of legged robots' controllers (Raibert's hopping machines, HyQ's), this one
adds what the robot needs, on the rolling hips only; the pitch joints follow the bus:

* **stance legs** (foot in contact): the rolling hip is let free of its position loop (its
  joint damping only) and carries the trunk's roll moment M = k_roll phi + d_roll phi_dot,
  shared among the legs on the ground: a virtual roll spring-damper between trunk and ground,
  mapped to the joints through their axes (the transpose of the roll axis' Jacobian);
* **swing legs**: the rolling hip places the foot laterally in the trunk's heading frame, at
  the lateral capture point of the linear inverted pendulum, y = v_y sqrt(z_c / g) + k_v v_y
  (``foot_placement: capture_point``), or by the Raibert heuristic, y = v_y T_st / 2 + k_v v_y
  (``raibert``, the law until 2026-12-25); plus a yaw term (front feet one way, hind feet the
  other) that turns the robot back to its heading: the trot has no yaw joint; the foot is placed
  in the world (the leg's angle from the vertical), whatever the trunk's roll;
* **every leg's stride** (``stride_yaw_gain``, ``stride_yaw_rate_gain``): the other way to turn
  back, as a trotting animal or robot steers. The foot's fore-aft motion in the hip frame (the
  bus's Eq. 38-41, through Eq. 1) is stretched by 1 - side s on each side, with
  s = -(k_s yaw error + d_s yaw rate), at most ``STRIDE_LIMIT``: the legs on the outside of the
  turn step longer, the inner ones shorter, through the pitch joints (Eq. 2-3 back to angles;
  their velocities and feed-forward stay the bus's). Fore-aft forces turn the robot without the
  sideways force that front and hind feet placed apart leave where their loads differ: with
  the lateral yaw term alone (``yaw_gain`` 0.2) the long cycles crabbed sideways at a steady
  0.15 m/s (docs/model.md, "What holds the drift").

Why the capture point: over a stance of T_st the pendulum (omega = sqrt(g / z_c)) takes a
lateral velocity v at touchdown, with the feet placed a v to its side, to
v (cosh(omega T_st) - a omega sinh(omega T_st)) at lift-off. The placement damps the sway only
where that factor lies in (-1, 1). Raibert's a = T_st / 2 + k_v lies in it for short stances
and leaves it above T_st = 0.446 s (z_c 0.77 m, k_v 0.2 s): long stances swayed ever more, and
the robot crabbed or fell. The capture point, a = 1 / omega, makes the factor exp(-omega T_st),
in (0, 1) at every stance time (docs/physics.md).

z_c is the trunk centre's height above the feet: the legs' mean hip-to-foot height from their
own kinematics (Eq. 1), plus the hips' depth below the centre and the foot's radius. T_st is
the last stance's measured duration. The controller knows no gait, as a robot's would not.
"""
from __future__ import annotations

import math
import numpy as np

from ..model.equations.kinematics import (forward_kinematics, forward_kinematics_float,
                                          inverse_kinematics_float)
from .params import BalanceGains

STRIDE_LIMIT = 0.2      # the stride's stretch, at most 20 % of the bus's step either way


class TrunkState:
    """What the balance controller reads of the trunk: roll, the heading, and the velocities
    in the heading frame (x forward, y left, z up, the trunk's yaw taken out)."""

    __slots__ = ("roll", "yaw", "roll_rate", "yaw_rate", "lateral_velocity")

    def __init__(self, rotation, linear_velocity, angular_velocity) -> None:
        # plain floats: the twin makes one of these every control tick
        r = np.asarray(rotation, dtype=float).ravel().tolist()      # row-major 3 x 3
        self.yaw = math.atan2(r[3], r[0])
        self.roll = math.atan2(r[7], r[8])
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        w, v = angular_velocity, linear_velocity
        self.roll_rate = c * float(w[0]) + s * float(w[1])
        self.yaw_rate = float(w[2])
        self.lateral_velocity = -s * float(v[0]) + c * float(v[1])


class BalanceController:
    """Rolling-hip targets and torques for the free base (see the module's doc).

    Args:
        side: per leg +1 (left, +y) or -1 (right).
        front: per leg +1 (front) or -1 (hind).
        legs: per leg its :class:`.LegParameters` (for the leg height and the stride).
        knees: per leg its knee branch (``LegKind.knee``: +1 forward, -1 backward; Eq. 2-3).
        centre_height_offset: the trunk centre's height over the feet less the legs' own
            hip-to-foot height: the hips' depth below the centre plus the foot's radius, m.
        gravity: m/s^2 (the robot's).
    """

    def __init__(self, gains: BalanceGains, side, front, legs, *, centre_height_offset: float,
                 gravity: float, stance_time: float = 0.25, knees=None):
        self.gains = gains
        self.centre_height_offset = float(centre_height_offset)   # z_c less the legs' height, m
        self.gravity = float(gravity)
        self.side = np.asarray(side, dtype=float)
        self.front = np.asarray(front, dtype=float)
        # the per-tick work runs on plain Python floats and bools: four legs' worth of numpy
        # calls cost more than MuJoCo's step (the free twin ran at 0.3 of the rig's speed)
        self._side, self._front = self.side.tolist(), self.front.tolist()
        self.legs = list(legs)
        # the legs of each kind of link (one kind on SCalf): Eq. 1 once per kind, on arrays
        knees = [1.0] * len(self.legs) if knees is None else [float(k) for k in knees]
        groups: dict = {}
        for i, leg in enumerate(self.legs):
            groups.setdefault(id(leg), (leg, []))[1].append(i)
        self._kinds = [(leg, np.array(idx)) for leg, idx in groups.values()]
        self._strides = list(zip(self.legs, knees, self._side))
        self.stance_time = float(stance_time)     # the last stance's duration, s
        self._touchdown = [math.nan] * len(self.legs)
        self._was = [False] * len(self.legs)
        self.heading = None                       # the yaw held, rad (the first one seen)

    def _track_stance(self, t: float, contact) -> None:
        """The stance duration: touchdown to lift-off, the last one seen (``contact``: a list
        of bools, one a leg)."""
        touchdown, lasted = self._touchdown, None
        for i, (now, was) in enumerate(zip(contact, self._was)):
            if now and not was:
                touchdown[i] = t
            elif was and not now and math.isfinite(touchdown[i]):
                took = t - touchdown[i]
                lasted = took if lasted is None else max(lasted, took)
        if lasted is not None:
            self.stance_time = min(max(lasted, 0.05), 2.0)
        self._was = list(contact)

    def leg_heights(self, theta) -> np.ndarray:
        """Each leg's hip-to-foot height from its pitch joints (Eq. 1), m (> 0)."""
        theta = np.asarray(theta, dtype=float)
        height = np.empty(len(self.legs))
        for leg, idx in self._kinds:
            height[idx] = -forward_kinematics(leg, theta[idx, -2], theta[idx, -1])[1]
        return np.maximum(height, 0.1)

    def command(self, t: float, trunk: TrunkState, contact, theta, cmd):
        """The bus's command with the swing legs' rolling hips placing their feet (a new
        :class:`.JointCommand`; the stance legs' rolling hips are :meth:`stance_torque`'s)."""
        g = self.gains
        contact = [bool(c) for c in contact]
        self._track_stance(t, contact)
        if self.heading is None:
            self.heading = trunk.yaw
        yaw_error = math.remainder(trunk.yaw - self.heading, 2 * math.pi)
        turn = g.yaw_gain * yaw_error + g.yaw_rate_gain * trunk.yaw_rate
        stretch = max(-STRIDE_LIMIT, min(STRIDE_LIMIT, -(g.stride_yaw_gain * yaw_error
                                                          + g.stride_yaw_rate_gain
                                                          * trunk.yaw_rate)))
        swing = [i for i, down in enumerate(contact) if not down]
        if not swing and not stretch:
            return cmd
        position, velocity = cmd.position.copy(), cmd.velocity.copy()
        if stretch:
            self.stride(position, stretch)
        if swing:
            height = self.leg_heights(theta).tolist()
            lateral = self.placement(trunk.lateral_velocity, sum(height) / len(height))
            for i in swing:
                # the leg's angle from the vertical in the world, through the trunk's roll
                lean = math.asin(max(-0.5, min(0.5, (lateral + self._front[i] * turn)
                                               / height[i])))
                position[i, 0] = self._side[i] * (lean - trunk.roll)
                velocity[i, 0] = 0.0
        return type(cmd)(cmd.t, position, velocity, cmd.effort)

    def stride(self, position, stretch: float) -> None:
        """Stretch each leg's fore-aft foot position in its hip frame by 1 - side ``stretch``
        (``position``: the pitch joints' angles, in place; Eq. 1 to the foot, Eq. 2-3 back)."""
        for i, (leg, knee, side) in enumerate(self._strides):
            x, z = forward_kinematics_float(leg, float(position[i, -2]), float(position[i, -1]))
            theta1, theta2 = inverse_kinematics_float(leg, x * (1.0 - side * stretch), z, knee)
            if math.isfinite(theta1):          # a command the IK cannot stretch stays the bus's
                position[i, -2], position[i, -1] = theta1, theta2

    def placement(self, v_y: float, leg_height: float) -> float:
        """The swing feet's lateral offset in the heading frame for lateral velocity ``v_y``,
        m (the module's doc): the capture point or Raibert's, plus k_v v_y."""
        g = self.gains
        if g.foot_placement == "raibert":
            lead = self.stance_time / 2
        else:
            lead = math.sqrt((leg_height + self.centre_height_offset) / self.gravity)
        return v_y * (lead + g.lateral_velocity_gain)

    def stance_torque(self, trunk: TrunkState, contact, theta_dot, torque) -> None:
        """Replace the stance legs' rolling-hip torques (in ``torque``, in place) by their
        share of the trunk's roll moment and their joint damping (no position loop)."""
        g = self.gains
        stance = [i for i, down in enumerate(contact) if down]
        on = len(stance)
        if not on:
            return
        moment = g.roll_stiffness * trunk.roll + g.roll_damping * trunk.roll_rate
        for i in stance:
            torque[i, 0] = self._side[i] * moment / on - g.stance_damping * float(theta_dot[i, 0])
