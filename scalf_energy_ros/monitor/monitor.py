"""The energy monitor's bookkeeping, free of ROS: samples in, an energy estimate out.

Cylinder samples wait in blocks and go through the model's block sensor path (Eq. 42-44, 34,
35), the bag analyser's, which gives each actuator's power and the trapezoid energy of each
step; the accountant adds them up per leg, splits
them by stance/swing (each step split at its touchdown or lift-off by the gait schedule) and by gait cycle
(steps ending inside a cycle), and divides by the distance (odometry, else the gait's velocity)
for the energy cost (Eq. 37). A gap longer than ``max_gap`` is never integrated; a cycle with a
gap is not whole and does not count in the energy cost over whole cycles.

A cycle's distance is odometry interpolated at the cycle's two boundaries, whatever the order in
which odometry and cylinder samples arrive: once odometry has been seen, a cycle that ends waits
until odometry reaches its end, or until the samples are ``odometry_wait`` seconds past it. Only
then does the cycle count (``cycles_completed``); one whose odometry never came takes the gait's velocity and is counted
in ``cycles_without_odometry``, never silently.
"""
from __future__ import annotations

import dataclasses
import math
from collections import deque
from dataclasses import dataclass
from typing import Deque, Dict, List, Optional, Tuple

import numpy as np

from ..model.prediction.feasibility import judged
from ..model.errors import ModelError
from .cycles import CycleRecord, CycleTracker
from .odometry import OdometryTrack
from ..model.sensing.integration import trapezoid_step
from ..model.sensing.rules import SensorPathConfig
from ..model.sensing.sensors import Block, BlockSensorPath
from ..model.sensing.supply_path import ACTUATOR_CHANNELS, PUMP_CHANNELS, SupplyIntegrator, SupplySteps
from ..model.description.params import RobotParameters
from .intake import CylinderIntake
from .names import NameMap, NameTally, SampleError, check_sizes
from .wire import Fallback, LayoutCache, Messages, decode_cylinder_states
from .schedule import GaitSchedule, GaitSegment

SOURCE_ODOMETRY = "odometry"
SOURCE_GAIT = "gait_velocity"
REJECT_UNDECODABLE = "undecodable message"


@dataclass(frozen=True)
class MonitorConfig:
    """Options of the monitor (ROS parameters of the energy_monitor node)."""

    sensor: SensorPathConfig = SensorPathConfig()
    cost_window_cycles: int = 4        # whole cycles in the energy cost
    keep_cycles: int = 64              # whole cycles kept for reports
    odometry_history: float = 30.0     # s of odometry kept for interpolation
    use_odometry: bool = True
    odometry_wait: float = 1.0         # s of samples past a cycle's end it waits for odometry


class EnergyAccumulator:
    """Adds up step energies: totals, per leg, per phase, per cycle, and distance."""

    def __init__(self, robot: RobotParameters, config: MonitorConfig = MonitorConfig()) -> None:
        self.robot = robot
        self.config = config
        self.schedule: Optional[GaitSchedule] = None
        self.energy_actuator = np.zeros(robot.actuator_shape)   # J since start
        self.stance_energy = 0.0
        self.swing_energy = 0.0
        self.unknown_phase_energy = 0.0
        self.integrated_time = 0.0                   # s over which energy was integrated
        self.cycles: Deque[CycleRecord] = deque(
            maxlen=max(config.keep_cycles, config.cost_window_cycles))
        self.cycles_completed = 0
        self.cycles_without_odometry = 0             # whole cycles whose odometry never came
        # closed cycles and gap-free runs whose distance waits for odometry: (t0, t1, cycle or
        # None for a run), in time order
        self._waiting: Deque[Tuple[float, float, Optional[CycleRecord]]] = deque()
        self.tracker = CycleTracker()               # the cycle under way
        self.odometry = OdometryTrack(config.odometry_history)
        self._run_start: Optional[float] = None      # gap-free run of integrated steps
        self._last_t: Optional[float] = None
        self._last_segment: Optional[int] = None
        self.distance_done = 0.0                     # m over closed runs
        self.first_time: Optional[float] = None
        self.last_row: Optional["LastRow"] = None
        # the supply side (model/sensing/supply_path.py) over the same steps, J since start
        self.supply = {ch: np.zeros(robot.actuator_shape) for ch in ACTUATOR_CHANNELS}
        self.pump = {ch: 0.0 for ch in PUMP_CHANNELS}
        self.supply_samples = 0                      # rows with a supply side
        self.beyond_supply_samples = 0               # ... of which some force beyond supply

    # -- inputs -------------------------------------------------------------------------------
    def set_gait(self, segment: GaitSegment) -> None:
        """A gait segment from /scalf/gait_parameters (or the bag)."""
        if self.schedule is None:
            self.schedule = GaitSchedule.of_segment(self.robot, segment, history=1024)
        else:
            self.schedule.add(segment)

    def add_odometry(self, t: float, x: float) -> None:
        """Body forward position at time t (m)."""
        self.add_odometry_block(np.array([t], dtype=float), np.array([x], dtype=float))

    def add_odometry_block(self, t: np.ndarray, x: np.ndarray) -> None:
        """Body forward positions x (m) at times t (s), in receive order: the same as one
        :meth:`add_odometry` each (:meth:`.odometry.OdometryTrack.add_block`)."""
        if self.odometry.add_block(t, x):
            self._settle()
            self.odometry.trim()

    @property
    def odometry_seen(self) -> bool:
        """Whether any odometry sample ever came."""
        return self.odometry.seen

    # -- distance ------------------------------------------------------------------------------
    def odometry_covers(self, t0: float, t1: float) -> bool:
        """Whether distances in [t0, t1] come from odometry (in use, and covering it)."""
        return self.config.use_odometry and self.odometry.covers(t0, t1)

    def travel(self, t0: float, t1: float) -> Tuple[float, str]:
        """Distance travelled in [t0, t1] and its source: odometry where it covers the
        interval, the gait's velocity before the odometry began."""
        track = self.odometry
        if self.odometry_covers(t0, t1):
            return track.position(t1) - track.position(t0), SOURCE_ODOMETRY
        first = track.first
        if t0 < first < t1 and self.odometry_covers(first, t1):
            return (self._gait_travel(t0, first) + track.position(t1)
                    - track.position(first)), SOURCE_ODOMETRY
        return self._gait_travel(t0, t1), SOURCE_GAIT

    def _gait_travel(self, t0: float, t1: float) -> float:
        if self.schedule is None:
            return 0.0
        return self.schedule.travel(t1) - self.schedule.travel(t0)

    def distance(self) -> Tuple[float, str]:
        """Distance over all integrated time since start, m, and the source of the last part
        (runs still waiting for their odometry count with what is known now)."""
        done = self.distance_done + sum(self.travel(t0, t1)[0]
                                        for t0, t1, c in self._waiting if c is None)
        if self._run_start is None or self._last_t is None:
            return done, self.distance_source()
        d, src = self.travel(self._run_start, self._last_t)
        return done + d, src

    def _settle(self, final: bool = False) -> None:
        """Give the waiting cycles and runs their distance, oldest first: once odometry
        reaches their end, once the samples are ``odometry_wait`` past it, or at the end of
        the data (``final``)."""
        odom_end = self.odometry.last
        now = self._last_t if self._last_t is not None else -math.inf
        while self._waiting:
            t0, t1, cycle = self._waiting[0]
            if not (final or not self.config.use_odometry or not self.odometry_seen
                    or odom_end >= t1 or now > t1 + self.config.odometry_wait):
                break
            self._waiting.popleft()
            d, src = self.travel(t0, t1)
            if cycle is None:
                self.distance_done += d
                continue
            cycle.distance, cycle.distance_source = d, src
            if self.config.use_odometry and src != SOURCE_ODOMETRY:
                self.cycles_without_odometry += 1
            self.cycles.append(cycle)
            self.cycles_completed += 1

    def distance_source(self) -> str:
        """Where distances currently come from."""
        if self._last_t is not None and self.odometry_covers(self._last_t, self._last_t):
            return SOURCE_ODOMETRY
        return SOURCE_GAIT

    # -- accounting ----------------------------------------------------------------------------
    def add_rows(self, t, seg, energy_step, supply: Optional[SupplySteps] = None) -> None:
        """Account a block of final samples: times (n,), segment ids (n,), step energies
        (n, n_legs, n_joints) J, and the supply side's steps of the same rows (None: a JointState
        robot, no cylinders). Blocks of any size give the same result as one row at a time."""
        t = np.asarray(t, dtype=float)
        n = t.size
        if n == 0:
            return
        seg = np.asarray(seg)
        step = np.asarray(energy_step, dtype=float)
        prev_t = np.concatenate([[self._last_t if self._last_t is not None else t[0]], t[:-1]])
        new_run = np.empty(n, dtype=bool)
        new_run[0] = self._last_segment is None or seg[0] != self._last_segment
        new_run[1:] = seg[1:] != seg[:-1]
        self.integrated_time += float((t - prev_t)[~new_run].sum())
        for i in np.flatnonzero(new_run):        # close the gap-free runs (one per gap)
            if self._run_start is not None:
                self._waiting.append((self._run_start, float(prev_t[i]), None))
            self._run_start = float(t[i])
        if self.first_time is None:
            self.first_time = float(t[0])
        self._last_t = float(t[-1])
        self._last_segment = seg[-1]
        self.energy_actuator += step.sum(0)
        leg_step = step.sum(-1)                                  # (n, n_legs)
        if supply is not None:
            self._add_supply(supply)
        if self.schedule is None:
            self.unknown_phase_energy += float(leg_step.sum())
            self._settle()
            return
        stance = self.schedule.stance_fractions(prev_t, t)     # a step split at a switch
        st_e = (leg_step * stance).sum(-1)
        sw_e = (leg_step * (1.0 - stance)).sum(-1)
        self.stance_energy += float(st_e.sum())
        self.swing_energy += float(sw_e.sum())
        closed = self.tracker.account(self.schedule, t, new_run, st_e, sw_e, leg_step, supply)
        self._waiting.extend((c.start, c.end, c) for c in closed)
        self._settle()

    def _add_supply(self, supply: SupplySteps) -> None:
        for ch, v in supply.actuator.items():
            self.supply[ch] += v.sum(0)
        for ch, v in supply.pump.items():
            self.pump[ch] += float(v.sum())
        self.supply_samples += len(supply)
        self.beyond_supply_samples += int(supply.beyond.sum())

    def discard_open_cycle(self) -> None:
        """End of data: the cycle under way is not whole (its end was never seen); the
        waiting ones get their distance from what odometry there is."""
        self.tracker.discard()
        self._settle(final=True)

    @property
    def last_time(self) -> Optional[float]:
        """Time of the last accounted sample (the estimate holds up to it)."""
        return self._last_t

    # -- results -------------------------------------------------------------------------------
    @property
    def energy(self) -> float:
        """Robot energy since start, J."""
        return float(self.energy_actuator.sum())

    def whole_cycles(self, n: Optional[int] = None) -> List[CycleRecord]:
        """The last n whole cycles."""
        n = n or self.config.cost_window_cycles
        return list(self.cycles)[-n:]

    def energy_cost_recent(self) -> float:
        """J/m over the last whole cycles (0 while none)."""
        cycles = self.whole_cycles()
        dist = sum(c.distance for c in cycles)
        return sum(c.total_energy for c in cycles) / dist if cycles and dist > 0 else 0.0

    def energy_cost_since_start(self) -> float:
        """J/m over all integrated time."""
        d, _ = self.distance()
        return self.energy / d if d > 0 else 0.0

    def mean_power(self) -> float:
        """W over all integrated time."""
        return self.energy / self.integrated_time if self.integrated_time > 0 else 0.0

    @property
    def supply_energy(self) -> float:
        """What the pump delivered since start (hydraulic), J."""
        return self.pump["pump"]

    def supply_energy_cost_recent(self) -> float:
        """The pump's J/m over the same last whole cycles as :meth:`energy_cost_recent`."""
        cycles = self.whole_cycles()
        dist = sum(c.distance for c in cycles)
        return sum(c.supply_energy for c in cycles) / dist if cycles and dist > 0 else 0.0

    def hydraulic_efficiency(self) -> float:
        """Joint energy / supply energy since start (0 while the supply has paid nothing)."""
        return self.energy / self.supply_energy if self.supply_energy > 0 else 0.0


RAW_BLOCK = 256          # samples held before they go through the sensor path as one block


@dataclass(frozen=True)
class LastRow:
    """The last accounted sample's values, each (n_legs, n_joints): what the estimate shows."""

    theta: np.ndarray
    theta_dot: np.ndarray
    torque: np.ndarray
    cylinder_velocity: np.ndarray
    mechanical_power: np.ndarray
    friction_power: np.ndarray

    @classmethod
    def of_block(cls, block: Block) -> "LastRow":
        est = block.estimate
        return cls(est.theta[-1], est.theta_dot[-1], est.torque[-1], est.cylinder_velocity[-1],
                   est.mechanical_power[-1], est.friction_power[-1])


def account_block(acc: EnergyAccumulator, supply: SupplyIntegrator, block: Block) -> None:
    """A block of the sensor path's final rows into the accountant, with its supply side
    (the live monitor and the bag analyser alike)."""
    est = block.estimate
    if est.t.size == 0:
        return
    acc.add_rows(est.t, est.segment, block.energy_steps,
                 supply.steps(est.t, est.segment, est.cylinder_velocity, est.force,
                              est.friction_force))
    acc.last_row = LastRow.of_block(block)


class EnergyMonitorCore:
    """Messages in (serialized, or as plain arrays), the fields of ``EnergyEstimate`` out.

    Cylinder samples wait in a block of at most :data:`RAW_BLOCK`, then go through the batch
    sensor path together (:class:`.sensors.BlockSensorPath`, the bag analyser's), decoded in
    bulk where they came serialized (:mod:`.wire`). Every output (:meth:`snapshot`,
    :meth:`flush`) first takes what waits (:meth:`process`), so an estimate holds every sample
    received before it, less the k whose derivative window is not complete.
    """

    def __init__(self, robot: RobotParameters, config: MonitorConfig = MonitorConfig(),
                 fallback: Optional[Fallback] = None) -> None:
        self.robot = robot
        self.config = config
        self.intake = CylinderIntake(robot)
        self.joint_names = NameMap(robot.joint_names_full, len(robot.leg_names))
        self.path = BlockSensorPath(robot, config.sensor)
        self.supply = SupplyIntegrator(robot)
        self.joint_clock = self.path.rules.clock()   # the JointState stream's time rule
        self.acc = EnergyAccumulator(robot, config)
        self._other_rejections: Dict[str, int] = {}   # JointState samples
        self._undecodable = 0                         # CylinderState bytes that did not parse
        self._predicted: Dict[Tuple, Tuple[float, float, Optional[str]]] = {}
        self.prediction_problem: Optional[str] = None   # why the model has no prediction
        self._layouts = LayoutCache()
        self._fallback = fallback     # deserializes what the layout reader cannot parse
        self._raw: List[bytes] = []   # serialized samples waiting, and their receive times
        self._raw_receive: List[float] = []
        self._samples: List[tuple] = []   # samples given as arrays, waiting: (t, L, F, receive)
        self._joint_prev = None   # (t, segment, power) of the JointState path
        self._joint_rows: List[tuple] = []   # JointState steps not yet accounted
        self._joint_last = None   # (velocity, effort, power) of the last JointState sample
        self._joint_segment = 0

    # -- counts ----------------------------------------------------------------------------------
    @property
    def rejections(self) -> Dict[str, int]:
        """Samples rejected, by reason: names, values, time, undecodable bytes."""
        out = dict(self.intake.rejections)
        if self._undecodable:
            out[REJECT_UNDECODABLE] = self._undecodable
        for counts in (self.path.rejections, self._other_rejections):
            for why, n in counts.items():
                out[why] = out.get(why, 0) + n
        return out

    @property
    def unknown_names(self) -> NameTally:
        """Actuator names the robot does not have (ignored)."""
        return self.intake.unknown_names

    @property
    def silent_names(self) -> NameTally:
        """The description's cylinders that samples lacked (those samples are rejected whole:
        a silent cylinder is never counted as 0 J)."""
        return self.intake.silent_names

    @property
    def last_sample_time(self) -> Optional[float]:
        """The stamp of the last sample accepted (of those processed)."""
        return self.path.last_time

    @property
    def buffered(self) -> int:
        """Samples held: waiting for a block, or for their derivative window (bounded)."""
        return len(self._raw) + len(self._samples) + self.path.buffered

    @property
    def cylinder_rejected(self) -> int:
        """CylinderState samples rejected: by name, undecodable, or by the sensor path."""
        return self.intake.rejected + self._undecodable + self.path.samples_rejected

    def reject(self, reason: str) -> str:
        """Count a sample that cannot be used (also one the caller could not decode at all)."""
        self._other_rejections[reason] = self._other_rejections.get(reason, 0) + 1
        return reason

    # -- inputs ----------------------------------------------------------------------------------
    def add_cylinder_message(self, data: bytes, receive: Optional[float] = None) -> None:
        """One serialized CylinderState (CDR, as a raw subscription gives it), received at
        ``receive`` (s, the node's clock; None: unknown). Decoded, validated and counted with
        the block it waits in."""
        if self._samples:
            self.process()
        self._raw.append(data)
        self._raw_receive.append(math.nan if receive is None else receive)
        if len(self._raw) >= RAW_BLOCK:
            self.process()

    def add_cylinder_state(self, t: float, names, length, force,
                           receive: Optional[float] = None) -> Optional[str]:
        """One CylinderState stamped ``t`` and received at ``receive`` (s, the node's clock;
        None: unknown). Returns the reason if its names do not fit the robot (rejected now);
        the value and time rules judge it with its block, counted in :attr:`rejections`."""
        try:
            check_sizes(names, (length, force))
        except SampleError as exc:
            self.intake.reject(exc.reason)
            return exc.reason
        idx, why = self.intake.match(names)
        if idx is None:
            return why
        shape = self.robot.actuator_shape
        length = np.asarray(length, dtype=float)[idx].reshape(shape)
        force = np.asarray(force, dtype=float)[idx].reshape(shape)
        if self._raw:
            self.process()
        self._samples.append((float(t), length, force,
                              math.nan if receive is None else float(receive)))
        if len(self._samples) >= RAW_BLOCK:
            self.process()
        return None

    def process(self) -> None:
        """Take the samples that wait through the sensor path and into the accounts."""
        if self._raw:
            raw, receive = self._raw, np.array(self._raw_receive)
            self._raw, self._raw_receive = [], []
            groups, bad = decode_cylinder_states(Messages.of(raw), self._layouts, self._fallback)
            self._undecodable += bad
            block = self.intake.order(groups)
            if block is not None:
                stamp, length, force, arrival = block
                self._push(stamp, length, force, receive[arrival])
        if self._samples:
            rows, self._samples = self._samples, []
            t, length, force, receive = zip(*rows)
            self._push(np.array(t), np.array(length), np.array(force), np.array(receive))
        self._account_joints()

    def _push(self, t, length, force, receive) -> None:
        account_block(self.acc, self.supply, self.path.push(t, length, force, receive))

    def _account_joints(self) -> None:
        """Hand the JointState rows to the accountant as one block (same result as one by one)."""
        rows = self._joint_rows
        if not rows:
            return
        self._joint_rows = []
        t, seg, step = zip(*rows)
        shape = (len(rows),) + self.robot.actuator_shape
        self.acc.add_rows(np.array(t), np.array(seg), np.reshape(step, shape))
        velocity, effort, power = self._joint_last
        nan, zero = np.full(shape[1:], math.nan), np.zeros(shape[1:])
        self.acc.last_row = LastRow(theta=nan, theta_dot=np.reshape(velocity, shape[1:]),
                                    torque=np.reshape(effort, shape[1:]), cylinder_velocity=nan,
                                    mechanical_power=np.reshape(power, shape[1:]),
                                    friction_power=zero)

    def add_joint_state(self, t: float, names, velocity, effort,
                        receive: Optional[float] = None) -> Optional[str]:
        """One JointState with velocity and effort (an electric robot): power |tau omega|,
        under the same value and time rules as the cylinder samples."""
        try:
            (velocity, effort), unknown = self.joint_names.pick_flat(names, velocity, effort)
        except SampleError as exc:
            return self.reject(exc.reason)
        t = float(t)
        why = self.path.rules.joint_reason(t, velocity, effort)
        new_segment = False
        if why is None:
            why, new_segment = self.joint_clock.accept(t, receive)
        if why is not None:
            return self.reject(why)
        power = [abs(w * e) for w, e in zip(velocity, effort)]
        prev = self._joint_prev
        if new_segment:
            self._joint_segment += 1
            self.path.gaps += 1
        step = trapezoid_step(t, self._joint_segment, power, prev)
        self._joint_prev = (t, self._joint_segment, power)
        self.path.samples_used += 1
        self.path.last_time = t
        self._joint_rows.append((t, self._joint_segment, step))
        self._joint_last = (velocity, effort, power)
        if len(self._joint_rows) >= RAW_BLOCK:
            self._account_joints()
        return None

    def set_use_odometry(self, use: bool) -> None:
        """Take distances from odometry (when it covers the interval) or from the gait."""
        self.config = dataclasses.replace(self.config, use_odometry=bool(use))
        self.acc.config = self.config

    def set_gait(self, segment: GaitSegment) -> None:
        """The active gait (from scalf/gait_parameters); the samples received before it are
        accounted first."""
        self.process()
        self.acc.set_gait(segment)

    def add_odometry(self, t: float, x: float) -> None:
        """Body forward position."""
        self.acc.add_odometry(t, x)

    def flush(self) -> None:
        """End of data: account the samples still waiting for their derivative window."""
        self.process()
        account_block(self.acc, self.supply, self.path.finish())
        self.acc.discard_open_cycle()

    def predicted_energy_cost(self, t: Optional[float] = None, supply: bool = False) -> float:
        """The model's E_cost for the gait in effect, at the joints or (``supply``) at the
        pump (0 when no gait is known, and when the model refuses the gait: its reason is then
        :attr:`prediction_problem`)."""
        self.process()
        sched = self.acc.schedule
        if sched is None:
            return 0.0
        seg = sched.segment_at(t if t is not None else (self.last_sample_time or 0.0))
        key = (tuple(seg.gait.as_dict().values()), seg.support_model)
        if key not in self._predicted:
            try:                         # the integration that judged the gait as it came
                pred = judged(self.robot, seg.gait, seg.support_model, supply=True)
                self._predicted[key] = (float(pred.energy_cost),
                                        float(pred.supply.energy_cost), None)
            except ModelError as exc:    # an infeasible gait has no prediction; a bug raises
                self._predicted[key] = (0.0, 0.0, str(exc))
        joint, pump, self.prediction_problem = self._predicted[key]
        return pump if supply else joint

    @property
    def samples_used(self) -> int:
        """Samples accepted by the sensor path."""
        return self.path.samples_used

    @property
    def total_rejected(self) -> int:
        """Samples rejected by name matching, decoding or the sensor path."""
        return sum(self.rejections.values())

    samples_rejected = total_rejected

    def snapshot(self) -> dict:
        """Every field of EnergyEstimate (plain Python values, never NaN)."""
        self.process()
        acc = self.acc
        row = acc.last_row
        zeros = np.zeros(self.robot.actuator_shape)
        mech = row.mechanical_power if row is not None else zeros
        fric = row.friction_power if row is not None else zeros
        distance, source = acc.distance()
        cycles = acc.whole_cycles(1)
        last = cycles[-1] if cycles else None
        cost = acc.energy_cost_recent()
        predicted = self.predicted_energy_cost()
        clean = _finite
        return {
            "leg_name": list(self.robot.leg_names),
            "leg_mechanical_power": _finite_list(mech.sum(-1)),
            "leg_friction_power": _finite_list(fric.sum(-1)),
            "leg_total_power": _finite_list((mech + fric).sum(-1)),
            "leg_energy": _finite_list(acc.energy_actuator.sum(-1)),
            "actuator_name": list(self.robot.actuator_names),
            "joint_angle": _finite_list(row.theta if row is not None else zeros),
            "joint_velocity": _finite_list(row.theta_dot if row is not None else zeros),
            "joint_torque": _finite_list(row.torque if row is not None else zeros),
            "cylinder_velocity": _finite_list(row.cylinder_velocity if row is not None else zeros),
            "actuator_power": _finite_list(mech + fric),
            "actuator_energy": _finite_list(acc.energy_actuator),
            "total_power": clean(float((mech + fric).sum())),
            "energy": clean(acc.energy),
            "distance": clean(distance),
            "distance_source": source,
            "energy_cost": clean(cost),
            "energy_cost_since_start": clean(acc.energy_cost_since_start()),
            "mean_power": clean(acc.mean_power()),
            "cost_of_transport": clean(cost / self.robot.weight),
            "cycles_completed": int(acc.cycles_completed),
            "cycles_without_odometry": int(acc.cycles_without_odometry),
            "cycle_stance_energy": clean(last.stance_energy if last else 0.0),
            "cycle_swing_energy": clean(last.swing_energy if last else 0.0),
            "cycle_total_energy": clean(last.total_energy if last else 0.0),
            "cycle_start": clean(last.start if last else 0.0),
            "cycle_end": clean(last.end if last else 0.0),
            "cycle_distance": clean(last.distance if last else 0.0),
            "cycle_samples": int(last.samples if last else 0),
            "predicted_energy_cost": clean(predicted),
            "energy_cost_ratio": clean(cost / predicted if predicted > 0 and cost > 0 else 0.0),
            "samples_used": int(self.samples_used),
            "samples_rejected": int(self.total_rejected),
            "gaps": int(self.path.gaps),
            **self._supply_fields(last),
        }

    def _supply_fields(self, last: Optional[CycleRecord]) -> dict:
        """The supply side of EnergyEstimate (docs/hydraulics.md)."""
        acc, clean = self.acc, _finite
        power = self.supply.last_power
        zeros = np.zeros(self.robot.actuator_shape)
        act = {ch: np.asarray(power.get(ch, zeros), dtype=float) for ch in ACTUATOR_CHANNELS}
        pump = {ch: float(power.get(ch, 0.0)) for ch in PUMP_CHANNELS}
        supply_cost = acc.supply_energy_cost_recent()
        predicted = self.predicted_energy_cost(supply=True)
        return {
            "supply_mode": self.robot.hydraulics.supply_mode,
            "leg_supply_power": _finite_list(act["supply"].sum(-1)),
            "leg_valve_loss_power": _finite_list(act["valve"].sum(-1)),
            "leg_supply_energy": _finite_list(acc.supply["supply"].sum(-1)),
            "actuator_supply_power": _finite_list(act["supply"]),
            "actuator_supply_energy": _finite_list(acc.supply["supply"]),
            "actuator_valve_loss_power": _finite_list(act["valve"]),
            "actuator_leakage_power": _finite_list(act["leakage"]),
            "actuator_supply_flow": _finite_list(act["supply"] / self.supply.last_pressure),
            "supply_power": clean(pump["pump"]),
            "shaft_power": clean(pump["shaft"]),
            "valve_loss_power": clean(act["valve"].sum()),
            "leakage_power": clean(act["leakage"].sum()),
            "supply_energy": clean(acc.supply_energy),
            "valve_loss_energy": clean(acc.supply["valve"].sum()),
            "leakage_energy": clean(acc.supply["leakage"].sum()),
            "relief_loss_energy": clean(acc.pump["relief"]),
            "shaft_energy": clean(acc.pump["shaft"]),
            "hydraulic_efficiency": clean(acc.hydraulic_efficiency()),
            "supply_energy_cost": clean(supply_cost),
            "cycle_supply_energy": clean(last.supply_energy if last else 0.0),
            "predicted_supply_energy_cost": clean(predicted),
            "supply_energy_cost_ratio": clean(supply_cost / predicted
                                              if predicted > 0 and supply_cost > 0 else 0.0),
            "samples_beyond_supply": int(acc.beyond_supply_samples),
        }


def _finite(value) -> float:
    value = float(value)
    return value if np.isfinite(value) else 0.0


def _finite_list(values) -> list:
    """:func:`_finite` of every element, flattened: one numpy pass, not a call per element."""
    a = np.asarray(values, dtype=float).ravel()
    return np.where(np.isfinite(a), a, 0.0).tolist()
