"""The sensor path one sample at a time (the live monitor's form), in Python floats.

The same rules and formulas as :func:`sensors.process_batch`: validation by the same
:class:`rules.SampleRules` (its float form), theta / tau / friction by the element-wise formulas of
:mod:`.kernels` (the batch form evaluates the very same expressions on numpy columns), the
line fit (derivative and torque) by :func:`sensors.fit_coefficients_row` on the same window,
the trapezoid as
``(p_i + p_i-1) * (dt / 2)``. The emitted rows equal the batch form's to rounding (tested to
1e-12). One sample of eight actuators costs ~15 us: eight numbers are cheaper as floats than
as numpy arrays, whose per-call overhead (~1 us a call) would dominate.
"""
from __future__ import annotations

import math
from collections import deque
from typing import List, Optional, Sequence

import numpy as np

from .. import kernels
from ..errors import InvalidParameterError
from .integration import trapezoid_step
from ..description.params import RobotParameters
from .rules import SensorPathConfig
from .sensors import SensorPathBase, fit_coefficients_row

_M = kernels.MATH


def _signed(kernel, sign: float):
    """``kernel``, or its negative for a mirrored knee's angle and moment arm."""
    if sign == 1.0:
        return kernel
    return lambda c: -kernel(c)
_isfinite = math.isfinite


class EmittedSample:
    """One final row of the streaming sensor path.

    Values are kept as flat tuples in the robot's actuator order (``*_flat``); the array
    properties give them shaped (n_legs, n_joints).
    """

    __slots__ = ("t", "segment", "shape", "theta_flat", "theta_dot_flat", "torque_flat",
                 "cylinder_velocity_flat", "mechanical_power_flat", "friction_power_flat",
                 "energy_step_flat", "force_flat")

    def __init__(self, t: float, segment: int, shape, theta, theta_dot, torque,
                 cylinder_velocity, mechanical_power, friction_power, energy_step,
                 force=None) -> None:
        self.t, self.segment, self.shape = t, segment, tuple(shape)
        self.theta_flat, self.theta_dot_flat, self.torque_flat = theta, theta_dot, torque
        self.cylinder_velocity_flat = cylinder_velocity
        self.mechanical_power_flat, self.friction_power_flat = mechanical_power, friction_power
        self.energy_step_flat = energy_step
        self.force_flat = force          # the measured cylinder forces (None: no cylinders)

    def _array(self, values) -> np.ndarray:
        return np.array(values, dtype=float).reshape(self.shape)

    theta = property(lambda self: self._array(self.theta_flat), doc="rad")
    theta_dot = property(lambda self: self._array(self.theta_dot_flat), doc="rad/s")
    torque = property(lambda self: self._array(self.torque_flat), doc="N m")
    cylinder_velocity = property(lambda self: self._array(self.cylinder_velocity_flat),
                                 doc="m/s")
    mechanical_power = property(lambda self: self._array(self.mechanical_power_flat), doc="W")
    friction_power = property(lambda self: self._array(self.friction_power_flat), doc="W")
    energy_step = property(lambda self: self._array(self.energy_step_flat),
                           doc="J, trapezoid step from the previous row")

    @property
    def power(self) -> np.ndarray:
        """Total power per actuator, W."""
        return self.mechanical_power + self.friction_power


class StreamingSensorPath(SensorPathBase):
    """Sample-by-sample form of :func:`sensors.process_batch` with the same numbers.

    Feed samples with :meth:`push`; each accepted sample is emitted once its derivative window
    is complete (k samples later, at a gap, or at :meth:`flush`).
    """

    def __init__(self, robot: RobotParameters, config: SensorPathConfig = SensorPathConfig()):
        super().__init__(robot, config)
        self.shape = robot.actuator_shape
        per_leg = self.shape[1]
        n = self.shape[0] * per_leg
        self.size = n
        # the kernels bound to each actuator's constants (its leg's kind), on floats; a
        # mirrored knee reads its angle and moment arm with the opposite sign
        kinds = [robot.leg_kinds[i // per_leg] for i in range(n)]
        self._theta = [_signed(kernels.joint_angle_of(k.actuator.joint_constants[i % per_leg], _M),
                               float(k.mirror[i % per_leg])) for i, k in enumerate(kinds)]
        self._arm = [_signed(kernels.moment_arm_of(k.actuator.joint_constants[i % per_leg], _M),
                             float(k.mirror[i % per_leg])) for i, k in enumerate(kinds)]
        self._friction = kernels.friction_power_of(robot.friction.constants, _M)
        self._all_inside = [True] * (2 * self.k + 1)
        self._all_inside_t = [True] * (2 * self.k_torque + 1)
        # the same values in a numpy ring, each row twice (at seq % cap and cap further): a
        # whole window is one contiguous slice, and its weighted sum one dot product
        self._cap = 2 * self.k + 2
        self._ring = np.zeros((2 * self._cap, 3 * n))
        # recent accepted samples: (t, segment, seq, theta, theta + length, torque), floats
        self._buf: deque = deque()
        self._emitted_upto = -1
        self._seq = -1
        self._segment = 0
        self._last_power: Optional[List[float]] = None
        self._last_emit_t = None
        self._last_emit_seg = None
        self.samples_used = 0
        self.samples_rejected = 0
        self.rejections: dict = {}
        self.gaps = 0

    @property
    def buffered(self) -> int:
        """Samples held for derivative windows (at most 2k + 2: bounded memory)."""
        return len(self._buf)

    def _flat(self, values) -> Sequence[float]:
        if not isinstance(values, (list, tuple)):
            values = np.asarray(values, dtype=float).ravel().tolist()
        if len(values) != self.size:
            raise InvalidParameterError.plain(
                "sample", len(values), f"expected {self.size} values per sample (one per "
                f"cylinder), got {len(values)}")
        return values

    def push(self, t: float, length, force, receive: Optional[float] = None):
        """Offer one sample (flat sequences of floats in actuator order, or (n_legs, n_joints)
        received at ``receive`` (s; None: unknown).

        Returns ``(rejection_reason_or_None, emitted_rows)``.
        """
        length, force = self._flat(length), self._flat(force)
        t = float(t)
        why = self.rules.cylinder_reason(t, length, force)
        new_segment = False
        if why is None:
            why, new_segment = self.clock.accept(t, receive)
        if why is not None:
            self.samples_rejected += 1
            self.rejections[why] = self.rejections.get(why, 0) + 1
            return why, []
        out = []
        if new_segment:
            if self._buf:
                out += self._emit_through(self._seq)     # the window may not cross the gap
            self._segment += 1
            self.gaps += 1
        self._seq += 1
        self.samples_used += 1
        theta = [angle(c) for angle, c in zip(self._theta, length)]
        torque = [f * arm(c) for arm, c, f in zip(self._arm, length, force)]
        # the values whose slopes are needed, theta then length, in one list
        values = theta + list(length)
        self._buf.append((t, self._segment, self._seq, theta, values, torque, force))
        row = self._seq % self._cap
        self._ring[row] = self._ring[row + self._cap] = values + torque
        out += self._emit_through(self._seq - self.k)
        return None, out

    def flush(self):
        """Emit every sample still waiting for future neighbours (end of data)."""
        return self._emit_through(self._seq)

    def _ring_sum(self, coef, first: int, lo: int, hi: int, slope: bool) -> List[float]:
        """sum_w c_w y_w over the whole window of samples ``first``.. (sequence numbers),
        columns lo:hi of the ring (theta and length 0:2n, torque 2n:3n); a ``slope`` sums
        c_w (y_w - y_centre), as the batch form."""
        start = first % self._cap
        rows = self._ring[start:start + len(coef), lo:hi]
        if slope:
            rows = rows - rows[len(coef) // 2]
        return np.dot(np.array(coef), rows).tolist()

    def _fit(self, window, dts, nearest: int, part: int, h: float):
        """The window without the samples the fit leaves out (None: another segment, beyond
        the record, or further than the half width from the centre beyond ``nearest``
        samples; :func:`.sensors.window_inside`'s rule) and its slope (``part`` 0) or value
        (1) weights."""
        mid = len(window) // 2
        kept = [w if w is not None and (abs(j - mid) <= nearest or abs(d) <= h) else None
                for j, (w, d) in enumerate(zip(window, dts))]
        coef = fit_coefficients_row([d if w is not None else 0.0 for w, d in zip(kept, dts)],
                                    [w is not None for w in kept])[part]
        return kept, coef

    def _emit_through(self, target: int):
        rows = []
        k, kt, h, ht = self.k, self.k_torque, self.half_width, self.torque_width
        n = self.size
        buf = self._buf
        friction = self._friction
        while buf and self._emitted_upto < target:
            seq = self._emitted_upto + 1
            centre = seq - buf[0][2]
            t_c, seg_c, _, theta, _, torque, force = buf[centre]
            lo, hi = centre - k, centre + k
            if lo >= 0 and hi < len(buf) and buf[lo][1] == seg_c == buf[hi][1]:
                window = [buf[j] for j in range(lo, hi + 1)]     # whole: segments only grow
                dts = [w[0] - t_c for w in window]
                if -dts[0] <= h and dts[-1] <= h:               # stamps increase: all within
                    coef = fit_coefficients_row(dts, self._all_inside)[0]
                    slope_window = None                          # the ring's rows
                else:
                    slope_window, coef = self._fit(window, dts, 1, 0, h)
            else:
                window = [buf[j] if 0 <= j < len(buf) and buf[j][1] == seg_c else None
                          for j in range(lo, hi + 1)]
                dts = [w[0] - t_c if w is not None else 0.0 for w in window]
                slope_window, coef = self._fit(window, dts, 1, 0, h)
            if kt:                              # the torque of the line fit over +-kt
                sub, sub_dts = window[k - kt:k + kt + 1], dts[k - kt:k + kt + 1]
                if None not in sub and -sub_dts[0] <= ht and sub_dts[-1] <= ht:
                    share = fit_coefficients_row(sub_dts, self._all_inside_t)[1]
                    torque = self._ring_sum(share, seq - kt, 2 * n, 3 * n, False)
                else:
                    sub, share = self._fit(sub, sub_dts, 0, 1, ht)
                    torque = _weighted_sum(share, sub, 5, None)
            if coef[0] != coef[0]:              # fewer than two samples: no derivative
                slope = [math.nan] * (2 * n)
            else:
                slope = (self._ring_sum(coef, seq - k, 0, 2 * n, True) if slope_window is None
                         else _weighted_sum(coef, slope_window, 4, buf[centre][4]))
            theta_dot, vel = slope[:n], slope[n:]
            if all(map(_isfinite, theta_dot)):
                mech = [abs(tau * w) for tau, w in zip(torque, theta_dot)]
                fric = [friction(v) for v in vel]
            else:                               # powers are 0 where the derivative is unknown
                mech = [abs(tau * w) if _isfinite(w) else 0.0
                        for tau, w in zip(torque, theta_dot)]
                fric = [friction(v) if _isfinite(w) else 0.0
                        for w, v in zip(theta_dot, vel)]
            p = [a + b for a, b in zip(mech, fric)]
            step = trapezoid_step(t_c, seg_c, p, None if self._last_power is None else
                                  (self._last_emit_t, self._last_emit_seg, self._last_power))
            rows.append(EmittedSample(t_c, seg_c, self.shape, theta, theta_dot, torque, vel,
                                      mech, fric, step, force))
            self._last_power, self._last_emit_t, self._last_emit_seg = p, t_c, seg_c
            self._emitted_upto = seq
            # drop what no future window can need: samples more than k before the next centre
            while buf and buf[0][2] < seq + 1 - k:
                buf.popleft()
        return rows


def _weighted_sum(coef, window, field: int, centre) -> List[float]:
    """sum_w c_w y_w over the window samples present, in window order (as the batch form's
    sum, where an absent sample adds an exact 0); y the buffered ``field`` of each sample
    (4: theta and length, 5: torque), less ``centre``'s values when given (a slope)."""
    if centre is not None:
        window = [None if w is None else (None,) * field + ([a - c for a, c in
                                                             zip(w[field], centre)],)
                  for w in window]
    present = [(c, w[field]) for c, w in zip(coef, window) if w is not None]
    (c0, y0), rest = present[0], present[1:]
    out = [c0 * a for a in y0]
    for c, y in rest:
        out = [s + c * a for s, a in zip(out, y)]
    return out
