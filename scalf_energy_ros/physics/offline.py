"""Trajectory and twin in one process, as fast as the machine allows (no DDS graph).

The setpoints are what ``trajectory_publisher`` sends (the same ``GaitSchedule``, at its
``publish_rate``, stamped on its grid); the twin takes each one as it would off the bus and runs
its controller and sensors at ``control_rate``. The result holds every sensor sample, the body's
motion and the foot forces, ready to be written as a rosbag2 bag (``recording``).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from ..monitor.schedule import GaitSchedule, GaitSegment
from ..model.description.params import Gait, RobotParameters
from ..model.errors import InvalidParameterError
from .controller import JointCommand
from ..model.sensing.sensors import add_sensor_noise
from ..model.supply.chain import (chamber_pressures, meter_in_flow, supply_pressure_at,
                                  valve_leakage)
from .params import PhysicsParameters, ticks_per
from .twin import Twin

BLOCK_SECONDS = 1.0      # setpoints are computed a second at a time (one vectorised call)


@dataclass
class TwinRun:
    """What the twin's sensors read over a run (times from the simulation clock, s)."""

    gait: Gait
    support_model: str
    t: np.ndarray                 # (N,) sample times
    length: np.ndarray            # (N, n_legs, n_joints) m, as the sensors report them (noise added)
    force: np.ndarray             # (N, n_legs, n_joints) N, package sign, as reported
    theta: np.ndarray             # (N, n_legs, n_joints) rad, measured
    theta_dot: np.ndarray         # (N, n_legs, n_joints) rad/s
    effort: np.ndarray            # (N, n_legs, n_joints) N m, MuJoCo's joint torque of the cylinders
    setpoint_t: np.ndarray        # (P,) setpoint stamps
    setpoint: dict                # theta, theta_dot, torque: (P, n_legs, n_joints)
    body_t: np.ndarray            # (M,) body samples (every ``state_every`` control ticks)
    body_position: np.ndarray     # (M, 3) m
    body_quaternion: np.ndarray   # (M, 4) w x y z
    body_velocity: np.ndarray     # (M, 3) m/s
    body_rate: np.ndarray         # (M, 3) rad/s
    foot_force: np.ndarray        # (M, n_legs, 3) N
    hydraulic: Optional["HydraulicReadings"] = None   # the chambers and the supply
    fell: Optional[str] = None    # why the run ended early, if it did
    fall_time: Optional[float] = None
    saturated_ticks: int = 0
    wall_seconds: float = 0.0
    meta: dict = field(default_factory=dict)
    start_cycles: float = 0.0     # the walk's start ramp (monitor/schedule.py)

    def segment(self) -> GaitSegment:
        """The gait segment the walk followed from t = 0, its start ramp included: what its
        bag announces on gait_parameters."""
        return GaitSegment.starting(self.gait, self.support_model, 0.0, self.start_cycles)

    @property
    def duration(self) -> float:
        """Simulated seconds."""
        return float(self.t[-1] - self.t[0]) if self.t.size else 0.0


@dataclass
class HydraulicReadings:
    """What the twin's pressure transducers and the supply's flow meter read, at some of the
    control ticks (the cylinder samples of ``t_index``): the chambers' pressures of the
    hydraulic force F_h that the servo loop set, by the supply chain's valve law
    (docs/hydraulics.md, step 2), and the flow the cylinders drew with the valves' leakage."""

    t_index: np.ndarray           # (M,) which cylinder samples (indices into TwinRun.t)
    pressure_a: np.ndarray        # (M, n_legs, n_joints) piston side, Pa
    pressure_b: np.ndarray        # (M, n_legs, n_joints) rod side, Pa
    supply_pressure: np.ndarray   # (M,) Pa
    supply_flow: np.ndarray       # (M,) m^3/s into the pressure line


def hydraulic_readings(robot: RobotParameters, index, velocity, force, rng,
                       pressure_noise: float, block: int = 20_000) -> HydraulicReadings:
    """The readings at the samples ``index`` of the piston velocities and the rod's (load
    cell's, noise-free) forces: the seals' friction of the robot's config, the supply chain's
    pressures and flow (steps 1, 2 and 4 of docs/hydraulics.md, its own functions); Gaussian
    noise of ``pressure_noise`` Pa on each chamber's pressure. ``block`` samples at a time."""
    p = robot.hydraulics
    index = np.asarray(index)
    shape = (index.size,) + robot.actuator_shape
    pa, pb = np.empty(shape), np.empty(shape)
    ps, flow = np.empty(index.size), np.empty(index.size)
    for lo in range(0, index.size, block):
        at = index[lo:lo + block]
        v = velocity[at]
        hydraulic = -force[at] + robot.friction.force_of_velocity(v)      # F_h, pushing > 0
        supply = supply_pressure_at(p, v, hydraulic)        # (), or (n, 1, 1) load sensing
        pa[lo:lo + at.size], pb[lo:lo + at.size] = chamber_pressures(p, v, hydraulic, supply)
        ps[lo:lo + at.size] = supply.reshape(-1) if supply.ndim else supply
        flow[lo:lo + at.size] = (meter_in_flow(p, v)
                                 + valve_leakage(p, supply, v.shape)).sum(axis=(-2, -1))
    if pressure_noise > 0:
        pa += rng.normal(0.0, pressure_noise, shape)
        pb += rng.normal(0.0, pressure_noise, shape)
    return HydraulicReadings(index, pa, pb, ps, flow)


def run_twin(robot: RobotParameters, physics: PhysicsParameters, gait: Gait,
             support_model: str, duration: float, *, publish_rate: float = 500.0,
             state_rate: float = 100.0, length_noise: float = 0.0, force_noise: float = 0.0,
             seed: int = 1, stop_on_fall: bool = True, push_lateral: float = 0.0,
             pressure_noise: float = 0.0, seals: bool = False,
             twin_robot: Optional[RobotParameters] = None, start_cycles: float = 0.0,
             progress: Optional[Callable[[float], None]] = None) -> TwinRun:
    """Walk ``gait`` for ``duration`` s on the twin; see :class:`TwinRun`.

    ``seals``: the cylinders have the config's seals (Eq. 35; :class:`.twin.Twin`) and the
    twin's chamber and supply transducers are read (:class:`HydraulicReadings`, every control
    tick, with ``pressure_noise`` Pa on the chambers' pressures); without them (the default)
    the cylinders are frictionless and there are no hydraulic readings.

    ``twin_robot``: the robot MuJoCo builds and walks (its masses, seals, valves), where it is
    not the one the setpoints are computed for (``robot``, the operator's config): a robot the
    model is wrong about. Its joints and cylinders must be ``robot``'s.

    ``push_lateral`` (N s, +y: to the robot's left) pushes the trunk sideways at mid-run,
    spread over 0.1 s (``simulate --push-lateral``; the free base only).

    ``start_cycles``: the walk starts from stepping in place and reaches ``gait`` over that
    many cycles (the config's ``start_cycles``; :class:`..monitor.schedule.GaitSchedule`).

    Raises:
        InvalidParameterError: rates that do not divide the control rate (``ticks_per``).
    """
    rate = physics.control_rate
    every = ticks_per(rate, publish_rate, "publish_rate")
    state_every = ticks_per(rate, state_rate, "state_rate")
    n = int(round(duration * rate))
    n_legs = len(robot.leg_names)
    schedule = GaitSchedule(robot, gait, support_model, 0.0, start_cycles=start_cycles)
    walked = twin_robot if twin_robot is not None else robot
    if walked.actuator_names != robot.actuator_names:
        raise InvalidParameterError.plain(
            "twin robot", list(walked.actuator_names),
            f"the twin's cylinders must be the config's ({list(robot.actuator_names)})")
    twin = Twin(walked, physics, standing=gait.standing_height, seals=seals)
    twin.reset(schedule.state_at(np.array([0.0])).theta[0])
    rng = np.random.default_rng(seed)
    shape = (n,) + robot.actuator_shape
    kept = ("length", "force", "theta", "theta_dot", "effort") + (("velocity",) if seals else ())
    out = {k: np.empty(shape) for k in kept}
    n_sp = (n + every - 1) // every
    sp_t = np.arange(n_sp) * (every / rate)
    sp = {k: np.empty((n_sp,) + robot.actuator_shape) for k in ("theta", "theta_dot", "torque")}
    n_body = (n + state_every - 1) // state_every
    body = {"t": np.empty(n_body), "p": np.empty((n_body, 3)), "q": np.empty((n_body, 4)),
            "v": np.empty((n_body, 3)), "w": np.empty((n_body, 3)),
            "f": np.empty((n_body, n_legs, 3))}
    block = max(1, int(BLOCK_SECONDS * publish_rate))
    fell, fall_time, stop = None, None, n
    wall = time.perf_counter()
    push_at = n // 2 if push_lateral else -1
    for k in range(n):
        t = k / rate
        if k == push_at:
            twin.push(t, (0.0, push_lateral, 0.0))
        if k % every == 0:
            j = k // every
            if j % block == 0:
                state = schedule.state_at(sp_t[j:j + block])
                for key, arr in (("theta", state.theta), ("theta_dot", state.theta_dot),
                                 ("torque", state.torque)):
                    sp[key][j:j + arr.shape[0]] = arr
            cmd = JointCommand(float(sp_t[j]), sp["theta"][j], sp["theta_dot"][j],
                               sp["torque"][j])
            if j == 0:
                twin.command = cmd          # stands on the first setpoint until it plays
            twin.setpoints.add(cmd)         # received on the publisher's grid, no jitter
        sample = twin.tick(t)
        for key in out:
            out[key][k] = getattr(sample, key)
        if k % state_every == 0:
            i = k // state_every
            b = twin.body()
            body["t"][i] = t
            body["p"][i], body["q"][i] = b.position, b.quaternion
            body["v"][i], body["w"][i] = b.linear_velocity, b.angular_velocity
            body["f"][i] = twin.foot_forces()
            why = twin.fallen()
            if why and fell is None:
                fell, fall_time = why, t
                if stop_on_fall:
                    stop = k + 1
                    break
            if progress is not None and i % 100 == 0:
                progress(t)
    wall = time.perf_counter() - wall
    n_body_used = (stop + state_every - 1) // state_every
    length, force = add_sensor_noise(rng, out["length"][:stop], out["force"][:stop],
                                     length_noise, force_noise)
    hydraulic = (hydraulic_readings(walked, np.arange(stop), out["velocity"], out["force"], rng,
                                    pressure_noise) if seals else None)
    n_sp_used = (stop + every - 1) // every
    return TwinRun(
        gait=gait, support_model=support_model, t=np.arange(stop) / rate, length=length,
        force=force, theta=out["theta"][:stop], theta_dot=out["theta_dot"][:stop],
        effort=out["effort"][:stop], setpoint_t=sp_t[:n_sp_used],
        setpoint={k: v[:n_sp_used] for k, v in sp.items()},
        body_t=body["t"][:n_body_used], body_position=body["p"][:n_body_used],
        body_quaternion=body["q"][:n_body_used], body_velocity=body["v"][:n_body_used],
        body_rate=body["w"][:n_body_used], foot_force=body["f"][:n_body_used],
        hydraulic=hydraulic, fell=fell, fall_time=fall_time, saturated_ticks=twin.controller.saturated,
        wall_seconds=wall, start_cycles=float(start_cycles),
        meta={"control_rate": rate, "publish_rate": publish_rate, "state_rate": state_rate,
              "base": physics.base, "kp": list(physics.kp), "kd": list(physics.kd),
              "feedforward_gain": physics.feedforward_gain,
              "length_noise": length_noise, "force_noise": force_noise, "seed": seed,
              "pressure_noise": pressure_noise, "seals": seals,
              "start_cycles": float(start_cycles), "push_lateral_n_s": push_lateral, "push_time_s": push_at / rate if push_lateral
              else None})

