"""The sensor path: cylinder length and force samples -> theta, theta_dot, tau, power, energy.

Shared by the live energy monitor and the bag analyser: both feed :class:`BlockSensorPath` in
blocks (the monitor every timer tick or 256 samples, the analyser 4,096), which gives exactly
:func:`process_batch`'s rows whatever the blocks, so their numbers agree by construction.

* theta from lengths (Eq. 42), tau from forces (corrected Eq. 44);
* local linear least-squares fits on the real (irregular) time stamps (first-order
  Savitzky-Golay filters): the slope over +-k samples is theta_dot and the piston velocity x_p'
  (Eq. 43), the value over +-k_torque samples the torque the power uses; each keeps to the
  samples within its half width of the centre (``fit_half_width``, ``torque_half_width``; the
  derivative always has its nearest neighbours: k = 1 is the central difference), and never
  crosses a gap. Power rectifies noise
  (|tau theta_dot| of a noisy tau or theta_dot reads high); the fits' averaging keeps that bias
  small (docs/sensing.md);
* mechanical power |tau theta_dot| and friction power f_f(x_p') x_p' (Eq. 34, 35) per actuator;
* energy by the trapezoidal rule on the real time stamps, never across a gap.

Samples are validated first (:func:`validate_samples`) by the one rule set of
:mod:`.rules`: values (finite, lengths inside the stroke, forces within the cylinder's limit)
and time (increasing, not from the future, gaps and clock jumps).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..equations import hydraulics, legs
from .integration import trapezoid
from ..description.params import RobotParameters
from .rules import (REJECT_NONFINITE, REJECT_RANGE, REJECT_TIME,  # noqa: F401 (re-exported)
                    SampleRules, SensorClock, SensorPathConfig, count_reasons)


@dataclass(frozen=True)
class SampleCheck:
    """Result of :func:`validate_samples`: which samples are usable and why not."""

    valid: np.ndarray       # (N,) bool
    reason: np.ndarray      # (N,) object: "" or the reason of rejection
    new_segment: np.ndarray  # (N,) bool: an accepted sample that begins a segment


def validate_samples(rules: SampleRules, clock: SensorClock, t, length, force,
                     receive=None) -> SampleCheck:
    """Decide which samples the sensor path can use: the value rules, then the time rule
    over the samples whose values are usable (:mod:`.rules`).

    Args:
        t: Time stamps (N,), s. receive: (N,) receive times, s, or None (no future check).
        length, force: (N, n_legs, n_joints) lengths (m) and forces (N).
    """
    reason = rules.cylinder_reasons(t, length, force)
    ok = reason == ""
    new = np.zeros(reason.shape, dtype=bool)
    idx = np.flatnonzero(ok)
    if idx.size:
        t_ok = np.asarray(t, dtype=float)[idx]
        r_ok = None if receive is None else np.asarray(receive, dtype=float)[idx]
        why, seg = clock.accept_block(t_ok, r_ok)
        reason[idx] = why
        new[idx] = seg
    valid = reason == ""
    return SampleCheck(valid=valid, reason=reason, new_segment=new & valid)


def segment_ids(new_segment, first: int = 0) -> np.ndarray:
    """Segment number of each accepted sample: ``first``, and one more at every sample that
    begins a segment (the time rule's verdict: a gap or a clock jump)."""
    return first + np.cumsum(np.asarray(new_segment, dtype=np.int64))


def fit_coefficients(dt, inside):
    """The weights of the window's least-squares line: ``(slope, value)``, each (W, N), with
    dy/dt = sum_w slope_w y_w (Eq. 43's derivative) and y(centre) = sum_w value_w y_w.

    ``value_w = 1 / count - mean_t slope_w`` (the line through the window's mean, at its centre
    sample: on a whole uniform window, the plain mean). Where fewer than two samples are inside
    the slope is NaN and the value the centre sample's own. The sums run over w in window
    order.

    Args:
        dt: (W, N) time of each window sample relative to the window's centre sample, s
            (window-major: each of the W rows is one long contiguous column of samples).
        inside: (W, N) which window samples the fit uses (same segment, inside the record,
            within the half width).
    """
    inside = np.asarray(inside, dtype=bool)
    dt = np.where(inside, dt, 0.0)
    w = inside.astype(float)
    count = w[0].copy()
    mean_t = w[0] * dt[0]
    for j in range(1, w.shape[0]):
        count += w[j]
        mean_t += w[j] * dt[j]
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_t /= count
        dtc = np.where(inside, dt - mean_t, 0.0)
        sxx = dtc[0] ** 2
        for j in range(1, w.shape[0]):
            sxx += dtc[j] ** 2
        coef = dtc / sxx
        value = w / count - mean_t * coef
    enough = count >= 2
    return np.where(enough, coef, np.nan), np.where(enough, value, w)


def local_slope(t, y, seg, k: int, half_width: float = math.inf) -> np.ndarray:
    """Derivative dy/dt at every sample by a least-squares line over +-k samples (Eq. 43).

    The window is cut at the ends of each segment (never crosses a gap) and to the samples
    within ``half_width`` s of the centre, beyond the two nearest neighbours (which the
    central difference always has). A segment of one sample has no derivative (NaN).

    Args:
        t: (N,) time stamps, s; y: (N, ...) values; seg: (N,) segment ids.
    """
    return _local_fit(t, y, seg, k, half_width, 1, 0)


def local_value(t, y, seg, k: int, half_width: float = math.inf) -> np.ndarray:
    """The least-squares line's value at every sample, over the +-k samples of its segment
    within ``half_width`` s (the sample itself always): a smoothing of ``y`` (N, ...) that
    follows its slope, as :func:`local_slope`'s."""
    return _local_fit(t, y, seg, k, half_width, 0, 1)


def window_inside(dt, same_segment, k: int, half_width: float, nearest: int) -> np.ndarray:
    """Which samples of each window the fit uses: (W, N) bool, from ``dt`` (W, N) (time from
    the centre, s) and ``same_segment``: in the centre's segment, and offset at most
    ``nearest`` samples or within ``half_width`` s (the one rule of every block)."""
    inside = np.asarray(same_segment, dtype=bool).copy()
    if half_width != math.inf:
        for j in range(2 * k + 1):
            if abs(j - k) > nearest:
                inside[j] &= np.abs(dt[j]) <= half_width
    return inside


def _local_fit(t, y, seg, k: int, half_width: float, nearest: int, part: int) -> np.ndarray:
    """Slope (``part`` 0) or centre value (1) of the windows' least-squares lines."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    n = t.shape[0]
    if n == 0:
        return np.empty(y.shape)
    flat = y.reshape(n, -1)
    width = 2 * k + 1
    # window sample j of row i is row i + j - k: a shifted slice of the padded arrays
    pad_t = np.concatenate([np.zeros(k), t, np.zeros(k)])
    pad_seg = np.concatenate([np.full(k, -1), seg, np.full(k, -1)])   # segment ids are >= 0
    same = np.stack([pad_seg[j:j + n] == seg for j in range(width)])     # (W, N)
    dt = np.stack([pad_t[j:j + n] for j in range(width)]) - t
    coef = fit_coefficients(dt, window_inside(dt, same, k, half_width, nearest))[part]
    pad = np.zeros((k, flat.shape[1]))
    pad_y = np.concatenate([pad, flat, pad])
    # a slope sums the weights times the values less the centre's (the weights sum to 0): a
    # constant is exactly 0 whatever the blocks, where a sign decides (a rolling hip at rest on
    # the rig: which cylinders move). Two buffers for all the taps: a block's (N, 12) arrays
    # are hundreds of kB, and a fresh one a tap cost a quarter of the fit's time.
    acc, term = np.empty_like(flat), np.empty_like(flat)
    for j in range(width):
        out = acc if j == 0 else term
        if part == 0:
            np.subtract(pad_y[j:j + n], flat, out=out)
            out *= coef[j, :, None]
        else:
            np.multiply(pad_y[j:j + n], coef[j, :, None], out=out)
        if j:
            acc += term
    return acc.reshape(y.shape)


def sample_powers(robot: RobotParameters, torque, theta_dot, cylinder_velocity):
    """Mechanical |tau theta_dot| and friction f_f(x_p') x_p' power (Eq. 34, 35); 0 where the
    derivative is unknown (NaN). Returns ``(mechanical, friction, friction_force)``: the
    friction force f_f at the same velocities (0 where unknown), which the supply side uses
    too (:class:`.supply_path.SupplyIntegrator`), so Eq. 35 is evaluated once a sample."""
    has = np.isfinite(theta_dot)
    known = np.isfinite(cylinder_velocity)
    if has.all() and known.all():
        force = hydraulics.friction_force(robot.friction, cylinder_velocity)
        return np.abs(torque * theta_dot), force * cylinder_velocity, force
    velocity = np.where(known, cylinder_velocity, 0.0)
    force = hydraulics.friction_force(robot.friction, velocity)       # f_f(0) = 0
    mech = np.where(has, np.abs(torque * np.where(has, theta_dot, 0.0)), 0.0)
    fric = np.where(has, force * velocity, 0.0)
    return mech, fric, force


@dataclass(frozen=True)
class SensorEstimate:
    """Per-sample estimates of the sensor path for the accepted samples."""

    t: np.ndarray                   # (N,) s
    segment: np.ndarray             # (N,) segment id
    theta: np.ndarray               # (N, n_legs, n_joints) rad
    theta_dot: np.ndarray           # rad/s (NaN where no derivative)
    torque: np.ndarray              # N m
    cylinder_velocity: np.ndarray   # m/s
    force: np.ndarray               # N, as measured (tension positive)
    mechanical_power: np.ndarray    # W (0 where no derivative)
    friction_power: np.ndarray      # W
    friction_force: np.ndarray      # N, f_f at cylinder_velocity (0 where NaN): Eq. 35 once

    @property
    def power(self) -> np.ndarray:
        """Total power per actuator, (N, n_legs, n_joints), W."""
        return self.mechanical_power + self.friction_power

    def interval_energy(self) -> np.ndarray:
        """Trapezoid energy of each step i-1 -> i per actuator, (N, n_legs, n_joints), J (0 across gaps)."""
        return interval_energy(self.t, self.segment, self.power)


def estimate(robot: RobotParameters, t, length, force, seg, k: int, k_torque: int = 0,
             half_width: float = math.inf, torque_width: float = math.inf) -> SensorEstimate:
    """theta, theta_dot, tau, x_p', powers for valid samples (Eq. 42-44, 34, 35): the
    derivatives over +-k samples within ``half_width`` s of the centre, the torque over
    +-``k_torque`` (0: each sample's own) within ``torque_width`` s (:func:`local_slope`,
    :func:`local_value`)."""
    length = np.asarray(length, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):       # validated samples only
        theta = legs.joint_angles(robot, length, in_range=True)
        torque = np.asarray(force, dtype=float) * legs.signed_moment_arm(robot, length)
    slopes = local_slope(t, np.stack([theta, length], axis=1), seg, k, half_width)
    if k_torque:
        torque = local_value(t, torque, seg, k_torque, torque_width)
    theta_dot, cyl_vel = slopes[:, 0], slopes[:, 1]
    mech, fric, friction = sample_powers(robot, torque, theta_dot, cyl_vel)
    return SensorEstimate(t=np.asarray(t, float), segment=seg, theta=theta, theta_dot=theta_dot,
                          torque=torque, cylinder_velocity=cyl_vel,
                          force=np.asarray(force, dtype=float), mechanical_power=mech,
                          friction_power=fric, friction_force=friction)


def interval_energy(t, seg, power) -> np.ndarray:
    """Trapezoidal energy of each step (i-1, i], zero for the first sample and across gaps
    (:func:`.integration.trapezoid`)."""
    return trapezoid(t, seg, power)[0]


@dataclass(frozen=True)
class BatchResult:
    """The sensor path over a whole recording."""

    check: SampleCheck
    estimate: SensorEstimate
    energy_steps: np.ndarray   # (N_valid, n_legs, n_joints) J per step
    gaps: int

    @property
    def energy(self) -> float:
        """Total energy, J."""
        return float(self.energy_steps.sum())


def process_batch(robot: RobotParameters, t, length, force,
                  config: SensorPathConfig = SensorPathConfig(), receive=None) -> BatchResult:
    """Run the sensor path over a whole recording (the bag analyser's form).

    ``receive`` (N,) are the receive times (a bag's log times), s, for the future-stamp rule.
    """
    t = np.asarray(t, dtype=float)
    length = np.asarray(length, dtype=float)
    force = np.asarray(force, dtype=float)
    rules = SampleRules(robot, config)
    check = validate_samples(rules, rules.clock(), t, length, force, receive)
    v = check.valid
    tv = t[v]
    seg = segment_ids(check.new_segment[v])
    est = estimate(robot, tv, length[v], force[v], seg, int(config.derivative_half_window),
                   int(config.torque_half_window), float(config.fit_half_width),
                   float(config.torque_half_width))
    gaps = int(seg[-1]) if seg.size else 0
    return BatchResult(check=check, estimate=est, energy_steps=est.interval_energy(), gaps=gaps)


def simulate_sensors(robot: RobotParameters, gait, t, support_model: str = "paper", *,
                     noise_length: float = 0.0, noise_force: float = 0.0,
                     rng: Optional[np.random.Generator] = None):
    """Simulated cylinder lengths and forces along a gait (the reverse path).

    Lengths by Eq. 36 from the IK angles, forces = model torque / moment arm (Eq. 44).

    Args:
        t: (N,) time stamps, s, with t = 0 at the RF touchdown.
        noise_length, noise_force: standard deviations of added Gaussian noise (m, N).

    Returns:
        ``(length, force, state)`` with arrays of shape (N, n_legs, n_joints).
    """
    from ..prediction.robot_model import robot_state  # local: keep the sensor path import-light
    t = np.asarray(t, dtype=float)
    state = robot_state(robot, gait, t / float(gait.gait_cycle), support_model)
    length = state.cylinder_length.copy()
    force = state.cylinder_force.copy()
    if noise_length or noise_force:
        rng = rng if rng is not None else np.random.default_rng()
        length, force = add_sensor_noise(rng, length, force, noise_length, noise_force)
    return length, force, state


def add_sensor_noise(rng: np.random.Generator, length, force, length_noise: float,
                     force_noise: float):
    """Lengths and forces with Gaussian noise of these standard deviations (m, N) added
    (lengths drawn first; a zero deviation draws nothing)."""
    if length_noise > 0:
        length = length + rng.normal(0.0, length_noise, np.shape(length))
    if force_noise > 0:
        force = force + rng.normal(0.0, force_noise, np.shape(force))
    return length, force


@dataclass(frozen=True)
class Block:
    """Final rows of :class:`BlockSensorPath` (accepted samples only)."""

    estimate: SensorEstimate
    energy_steps: np.ndarray      # (n, n_legs, n_joints) J, trapezoid of the total power
    mechanical_steps: np.ndarray  # (n, n_legs, n_joints) J, the same steps of |tau theta_dot|
    friction_steps: np.ndarray    # (n, n_legs, n_joints) J, the same steps of f_f x_p'


class SensorPathBase:
    """What every form of the sensor path is made of: the robot, the options, the one rule set
    (:class:`.rules.SampleRules`) with its clock, and the derivative's half window k."""

    def __init__(self, robot: RobotParameters, config: SensorPathConfig = SensorPathConfig()):
        self.robot = robot
        self.config = config
        self.rules = SampleRules(robot, config)
        self.clock = self.rules.clock()
        self.k = int(config.derivative_half_window)
        self.k_torque = int(config.torque_half_window)
        self.half_width = float(config.fit_half_width)
        self.torque_width = float(config.torque_half_width)


class BlockSensorPath(SensorPathBase):
    """The batch sensor path over a recording fed in blocks, with bounded memory.

    Feeding a recording block by block and calling :meth:`finish` gives exactly the rows of
    :func:`process_batch` on the whole recording: each block is estimated together with the k
    samples before it and waits for the k samples after it, segments and the trapezoid carry
    across blocks.
    """

    def __init__(self, robot: RobotParameters, config: SensorPathConfig = SensorPathConfig()):
        super().__init__(robot, config)
        self._t = np.empty(0)
        self._length = np.empty((0,) + robot.actuator_shape)
        self._force = np.empty((0,) + robot.actuator_shape)
        self._seg = np.empty(0, dtype=np.int64)
        self._n_context = 0          # leading rows of the buffers that were emitted already
        self._last_seg = 0
        self._last_power = None
        self.last_time: Optional[float] = None   # the last accepted sample's stamp
        self.samples_used = 0
        self.samples_rejected = 0
        self.rejections: dict = {}
        self.gaps = 0

    @property
    def buffered(self) -> int:
        """Samples held: the k of context and those waiting for their window."""
        return int(self._t.size)

    def push(self, t, length, force, receive=None) -> Block:
        """Add samples (validated here by the rules; ``receive`` are their receive times, s,
        or None); return the rows that became final."""
        t = np.asarray(t, dtype=float)
        length = np.asarray(length, dtype=float)
        force = np.asarray(force, dtype=float)
        check = validate_samples(self.rules, self.clock, t, length, force, receive)
        bad = ~check.valid
        self.samples_rejected += int(bad.sum())
        count_reasons(self.rejections, check.reason[bad])
        v = check.valid
        tv = t[v]
        if tv.size:
            breaks = check.new_segment[v]
            seg = segment_ids(breaks, self._last_seg)
            self.gaps += int(breaks.sum())
            self._last_seg = int(seg[-1])
            self.samples_used += int(tv.size)
            self.last_time = float(tv[-1])
            self._t = np.concatenate([self._t, tv])
            self._length = np.concatenate([self._length, length[v]])
            self._force = np.concatenate([self._force, force[v]])
            self._seg = np.concatenate([self._seg, seg])
        return self._emit(final=False)

    def finish(self) -> Block:
        """End of data: the remaining rows (their windows end with the recording)."""
        return self._emit(final=True)

    def _emit(self, final: bool) -> Block:
        n = self._t.size
        stop = n if final else max(self._n_context, n - self.k)
        est = estimate(self.robot, self._t, self._length, self._force, self._seg, self.k,
                       self.k_torque, self.half_width, self.torque_width)
        first = self._n_context
        sel = slice(first, stop)
        powers = {"total": est.power, "mech": est.mechanical_power, "fric": est.friction_power}
        shape = (stop - first,) + est.power.shape[1:]
        steps = {k: np.zeros(shape) for k in powers}
        if stop > first:
            t, seg = self._t, self._seg
            for key, power in powers.items():
                # the row before is the last one emitted (its power as emitted); none before
                # the recording's first row
                previous = (t[first - 1], seg[first - 1], self._last_power[key]) if first else None
                steps[key] = trapezoid(t[sel], seg[sel], power[sel], previous)[0]
            self._last_power = {key: power[stop - 1] for key, power in powers.items()}
        block = Block(estimate=SensorEstimate(
            t=est.t[sel], segment=est.segment[sel], theta=est.theta[sel],
            theta_dot=est.theta_dot[sel], torque=est.torque[sel],
            cylinder_velocity=est.cylinder_velocity[sel], force=est.force[sel],
            mechanical_power=est.mechanical_power[sel], friction_power=est.friction_power[sel],
            friction_force=est.friction_force[sel]),
            energy_steps=steps["total"], mechanical_steps=steps["mech"],
            friction_steps=steps["fric"])
        # keep the k emitted rows before the first pending one as context
        keep_from = max(0, stop - self.k)
        self._t, self._length = self._t[keep_from:], self._length[keep_from:]
        self._force, self._seg = self._force[keep_from:], self._seg[keep_from:]
        self._n_context = stop - keep_from
        return block
