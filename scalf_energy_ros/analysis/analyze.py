"""Offline analysis of a recorded bag with exactly the live monitor's model code.

Cylinder samples stream through :class:`model.sensors.BlockSensorPath` (the batch form of the
live sensor path, equal to it row for row) into :class:`monitor.monitor.EnergyAccumulator` (the
live monitor's bookkeeping, fed in blocks); gait and odometry messages from the bag feed the
same accumulator. Every topic is consumed in log-time order (:mod:`.merge`), so the result is
the same whatever the chunk size, storage or compression. Memory stays bounded: the bag is read
chunk by chunk and only decimated series are kept for the plots.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional

import numpy as np

from .. import topics
from ..errors import ScalfError
from ..monitor.monitor import EnergyAccumulator, EnergyMonitorCore, MonitorConfig, account_block
from ..monitor import wire
from ..monitor.intake import CylinderIntake
from ..monitor.schedule import segment_from_message
from ..model.description.params import RobotParameters
from ..model.sensing.sensors import BlockSensorPath
from ..model.sensing.supply_path import SupplyIntegrator
from . import results
from .supply_report import fill_supply
from ..bag import cdr, reader
from .bounded import Decimator, EnergyAtStamp
from .gaits import by_gait
from ..bag.merge import LogTimeMerge, join
from ..bag.prefetch import prefetch
from ..bag.errors import BagProblem
from ..bag.typestore import CYLINDER_STATE, ENERGY_ESTIMATE, GAIT_PARAMETERS, JOINT_STATE, ODOMETRY
from ..topics import in_namespace, namespace_of

BLOCK_SAMPLES = 4_096    # cylinder samples handed to the sensor path at once (cache-sized)
ANCILLARY = {GAIT_PARAMETERS: topics.GAIT_PARAMETERS, ODOMETRY: topics.ODOM,
             ENERGY_ESTIMATE: topics.ENERGY}     # type: its name relative to the robot
BASE_AFTER = 0.5         # s into the bag: the monitor's estimate compared with the offline one
MAX_HELD = 20_000        # ancillary messages held back until the cylinder topic is known


@dataclass
class BagResult:
    """Everything the report needs about one bag."""

    path: str
    storage: str
    topic: Optional[str]
    problems: List[BagProblem] = field(default_factory=list)
    summary: dict = field(default_factory=dict)
    legs: dict = field(default_factory=dict)
    joints: dict = field(default_factory=dict)
    phases: dict = field(default_factory=dict)
    cycles: List[dict] = field(default_factory=list)
    gaits: List[dict] = field(default_factory=list)   # per gait segment (analysis/gaits.py)
    hydraulics: dict = field(default_factory=dict)    # the supply used (analysis/supply_report.py)
    prediction: dict = field(default_factory=dict)
    monitor: dict = field(default_factory=dict)
    gait: dict = field(default_factory=dict)
    series: Dict[str, np.ndarray] = field(default_factory=dict)
    acc: Optional[EnergyAccumulator] = None

    @property
    def ok(self) -> bool:
        """No problem found (not even a note)."""
        return not self.problems

    @property
    def complete(self) -> bool:
        """Everything requested was read (notes aside): ``analyze`` exits 0."""
        return not any(p.fatal for p in self.problems)

    @property
    def analysed(self) -> bool:
        """Some samples were analysed (else there is no report to give)."""
        return bool(self.summary.get("samples_used"))


def analyze_bag(path, robot: RobotParameters, *, topic: Optional[str] = None,
                start: Optional[float] = None, end: Optional[float] = None,
                config: MonitorConfig = MonitorConfig(keep_cycles=1_000_000),
                progress=None, observers=()) -> BagResult:
    """Analyse one bag; problems are collected, partial results always returned.

    Args:
        topic: The CylinderState topic (default: the first topic of that type), or a
            sensor_msgs/JointState topic (velocity and effort: power |effort * velocity|, as
            the live monitor's JointState path). Without ``topic``, a bag whose metadata lists
            no CylinderState topic is analysed on its measured JointState topic
            (``joint_states`` first; never the package's setpoints).
        start, end: Window in seconds from the first cylinder sample.
        progress: ``callable(bytes_done, bytes_total)`` for a progress bar.
        observers: each is told every block of the sensor path's estimates, in time order,
            with the gait schedule (``observer.add(estimate, schedule)``): what ``calibrate``
            reads the foot forces by (calibration/carried.py).

    Raises:
        BagError: the path is not a bag at all.
    """
    with reader.BagReader(path) as bag:
        return BagAnalysis(bag, robot, topic, start, end, config,
                           observers).run(path, progress)


class BagAnalysis:
    """One pass over a bag's messages in log-time order (:func:`analyze_bag`): a method per kind
    of message (:meth:`cylinders`, :meth:`joint_states`, :meth:`gait_message`, :meth:`estimate`,
    :meth:`ancillary`), and :meth:`result`, the :class:`BagResult`."""

    def __init__(self, bag, robot: RobotParameters, topic, start, end,
                 config: MonitorConfig, observers=()) -> None:
        self.bag, self.robot, self.topic, self.start, self.end = bag, robot, topic, start, end
        self.observers = tuple(observers)
        self.where = bag.files[0] if len(bag.files) == 1 else bag.path   # named in problems
        self.acc = EnergyAccumulator(robot, config)
        self.sensor = BlockSensorPath(robot, config.sensor)
        self.supply = SupplyIntegrator(robot)
        self.intake = CylinderIntake(robot)    # names matched; rejections by name counted
        self.decim = Decimator()
        self.at_monitor = EnergyAtStamp()   # offline energy at the monitor's last estimate
        # ... and at its first estimate inside the bag's samples: a recorder that subscribed
        # after the monitor lacks the samples before, so the two compare over [base, last]
        self.at_base = EnergyAtStamp()
        self.joint_mech = np.zeros(robot.actuator_shape)
        self.joint_fric = np.zeros(robot.actuator_shape)
        self.monitor: Dict[str, object] = {"count": 0}   # the latest scalf/energy, how many
        self.chosen: Optional[str] = topic
        self.t0: Optional[float] = None     # the first sample's stamp, in receive order
        self.t0_log = 0                      # ... and its log time, ns
        self.early: List[tuple] = []        # estimates logged before t0 was known (see estimate)
        self.layouts = wire.LayoutCache()
        self.odometry_layouts = cdr.OdometryLayouts()
        self.t_last = -math.inf              # the latest sample stamp seen (window or not)
        self.undecodable = 0
        self.gait: dict = {}
        self.problems: List[BagProblem] = []
        self.joints = _joint_state_topic(bag, topic)
        self.jcore = EnergyMonitorCore(robot, config)   # the live JointState path ...
        self.jcore.acc = self.acc                       # ... on this accountant
        self.pending: List[tuple] = []      # decoded samples not yet handed to the sensor path
        self.pending_n = 0
        # the sensor topic's runs wait here, undecoded, until BLOCK_SAMPLES of them or the next
        # gait message (the schedule must hold every sample logged before it); odometry and
        # estimates do not wait for them (a cycle's distance waits for odometry instead, and
        # EnergyAtStamp answers a stamp asked before or after its samples), except until the
        # first sample's stamp is known (the estimates' base is counted from it)
        self.raw: List[reader.RawBatch] = []
        self.raw_n = 0
        # gait, odometry and monitor messages count only from the sensor topic's namespace (a
        # bag may hold several robots); until that topic is known they wait (a bounded number)
        self.known = topic is not None
        self.ns = namespace_of(topic) if topic else None
        self.held: List[reader.RawBatch] = []
        self.held_n = 0

    # -- the pass ------------------------------------------------------------------------------
    def run(self, path, progress) -> BagResult:
        bag = self.bag
        # a gait message orders the samples around it; odometry and estimates need no order
        # with the samples (see take_ancillary), so they come in runs by topic, a span of log
        # time at a time, ahead of the samples of the same span (a cycle waits for odometry)
        merge = LogTimeMerge(barrier=lambda b: b.msgtype == GAIT_PARAMETERS,
                             leading=lambda b: b.msgtype in ANCILLARY)
        tell = (lambda n: progress(n, bag.size)) if progress else None
        for batch in merge.merge(prefetch(bag.batches(self.wanted, tell))):
            if batch.msgtype in ANCILLARY:
                self.take_ancillary(batch)
                continue
            if self.chosen is None:
                self.chosen = batch.topic
                if not self.known:
                    self.decide(batch.topic)
            elif batch.topic != self.chosen:
                continue
            self.raw.append(batch)
            self.raw_n += len(batch)
            if self.raw_n >= BLOCK_SAMPLES:
                self.drain()
        if not self.known:
            self.decide(None)
        self.drain()
        self.push_pending()
        self.account(self.sensor.finish())
        self.jcore.flush()
        self.at_monitor.finish()
        self.at_base.finish()
        self.acc.discard_open_cycle()
        if merge.late:
            top = ", ".join(f"{t}: {n}" for t, n in merge.late_topics.most_common(3))
            self.problems.append(BagProblem(
                f"{merge.late} message(s) stored more than {merge.window_ns * 1e-9:g} s of log "
                f"time out of place ({top}): consumed after later ones", self.where,
                fatal=False))
        return self.result(path)

    def wanted(self, name: str, msgtype: str) -> bool:
        if msgtype == CYLINDER_STATE:
            return self.topic is None or name == self.topic
        if msgtype == JOINT_STATE:
            return name == self.joints or name == self.topic
        return msgtype in (GAIT_PARAMETERS, ODOMETRY, ENERGY_ESTIMATE)

    # -- gait, odometry and the monitor's estimates -----------------------------------------------
    def take_ancillary(self, batch) -> None:
        if not self.known:
            self.held.append(batch)
            self.held_n += len(batch)
            if self.held_n > MAX_HELD:          # no sensor topic so far: take them all
                self.decide(None)
        elif self.ours(batch):
            if batch.msgtype == GAIT_PARAMETERS:
                self.drain()
            self.ancillary(batch)

    def ours(self, batch) -> bool:
        return self.ns is None or batch.topic == in_namespace(ANCILLARY[batch.msgtype], self.ns)

    def decide(self, sensor_topic: Optional[str]) -> None:
        """The sensor topic is known: its namespace's held messages are taken."""
        self.known = True
        self.ns = namespace_of(sensor_topic) if sensor_topic else None
        held, self.held, self.held_n = self.held, [], 0
        for b in held:
            if self.ours(b):
                self.ancillary(b)

    def ancillary(self, batch) -> None:
        if batch.msgtype == ODOMETRY:
            stamp, x, bad = cdr.decode_odometry(batch, self.odometry_layouts)
            self.undecodable += bad
            self.acc.add_odometry_block(stamp, x)
            return
        decoded, bad = cdr.decode_all(batch)
        self.undecodable += bad
        for i, msg in decoded:
            if batch.msgtype == GAIT_PARAMETERS:
                self.gait_message(batch.topic, msg)
            else:
                self.estimate(msg, int(batch.log_time[i]))

    def gait_message(self, topic: str, msg) -> None:
        try:
            self.acc.set_gait(segment_from_message(msg, self.robot, supply=True))
        except ScalfError as exc:
            self.problems.append(BagProblem(f"invalid gait in {topic}: {exc}",
                                            self.bag.path, fatal=False))
            return
        self.gait = {"step_length": msg.step_length, "gait_cycle": msg.gait_cycle,
                     "step_height": msg.step_height, "standing_height": msg.standing_height,
                     "duty_cycle": msg.duty_cycle, "support_model": msg.support_model}

    def estimate(self, msg, log_time: int) -> None:
        """A live monitor's EnergyEstimate: the latest, and the base to compare from."""
        stamp, monitor = _stamp(msg), self.monitor
        monitor["count"] += 1
        if stamp >= monitor.get("stamp", -np.inf):
            monitor.update(stamp=stamp, energy=msg.energy, energy_cost=msg.energy_cost,
                           cycles_completed=msg.cycles_completed, cycle_end=msg.cycle_end,
                           samples_used=msg.samples_used, gaps=msg.gaps)
            self.at_monitor.ask(stamp)
        # the base: the first estimate BASE_AFTER s into the bag that integrated a sample (one
        # with none is stamped with the monitor's clock, not a sample's; the monitor and the
        # recorder start their subscriptions at different moments, and a loaded machine
        # delivers the first samples in bursts); only an estimate logged after the first
        # sample counts (estimates reach here before the samples around them are decoded, so
        # the first sample may not be known yet: such estimates wait in self.early)
        if "base" in monitor or msg.samples_used <= 0:
            return
        if self.t0 is None:
            if len(self.early) < MAX_HELD:
                self.early.append((log_time, stamp, msg.energy))
            return
        self.base_candidate(log_time, stamp, msg.energy)

    def base_candidate(self, log_time: int, stamp: float, energy: float) -> None:
        if (log_time >= self.t0_log and stamp > self.t0 + BASE_AFTER
                and "base" not in self.monitor):
            self.monitor["base"] = {"stamp": stamp, "energy": energy}
            self.at_base.ask(stamp)

    def first_sample(self, stamp: float, log_time: int) -> None:
        """The first sample in receive order is known: the estimates that waited for it."""
        self.t0, self.t0_log = stamp, log_time
        early, self.early = self.early, []
        for e in early:
            self.base_candidate(*e)

    # -- the sensor topic ------------------------------------------------------------------------
    def drain(self) -> None:
        """Decode the sensor runs that wait."""
        if not self.raw:
            return
        pieces, self.raw, self.raw_n = self.raw, [], 0
        if pieces[0].msgtype == JOINT_STATE:
            self.joint_states(join(pieces))
        else:
            self.cylinders(pieces)

    def cylinders(self, pieces) -> None:
        groups = []
        for piece in _coalesce(pieces):   # in bulk, large pieces without copying their bytes
            g, bad = wire.decode_cylinder_states(piece, self.layouts,
                                                 cdr.deserialize_cylinder_state)
            groups += g
            self.undecodable += bad
        block = self.intake.order(groups)               # bag (receive) order, as live
        if block is None:
            return
        stamps, length, force, log = block
        if self.t0 is None:
            self.first_sample(float(stamps[0]), int(log[0]))
        self.pending.append(block)
        self.pending_n += stamps.size
        if self.pending_n >= BLOCK_SAMPLES:
            self.push_pending()

    def joint_states(self, batch) -> None:
        """A batch of JointState messages through the live JointState path."""
        decoded, bad = cdr.decode_all(batch)
        self.undecodable += bad
        received = receive_times(batch.log_time)          # once for the batch
        for i, msg in decoded:
            stamp = _stamp(msg)
            if self.t0 is None:
                self.first_sample(stamp, int(batch.log_time[i]))
            if not self.in_window(np.array([stamp]))[0]:
                continue
            receive = float(received[i])
            self.jcore.add_joint_state(stamp, list(msg.name), msg.velocity.tolist(),
                                       msg.effort.tolist(),
                                       None if math.isnan(receive) else receive)

    def in_window(self, stamp: np.ndarray) -> np.ndarray:
        """Which stamps lie in the requested window [t0 + start, t0 + end]."""
        keep = np.ones(stamp.size, dtype=bool)
        if self.start is not None:
            keep &= stamp >= self.t0 + self.start
        if self.end is not None:
            keep &= stamp <= self.t0 + self.end
        return keep

    def push_pending(self) -> None:
        """Hand the buffered samples to the sensor path as one block."""
        if not self.pending:
            return
        parts, self.pending, self.pending_n = self.pending, [], 0
        stamp, length, force, log = (np.concatenate([p[k] for p in parts]) for k in range(4))
        finite = stamp[np.isfinite(stamp)]
        if finite.size:
            self.t_last = max(self.t_last, float(finite.max()))
        keep = self.in_window(stamp)
        receive = receive_times(log[keep])
        self.account(self.sensor.push(stamp[keep], length[keep], force[keep], receive))

    def account(self, block) -> None:
        est = block.estimate
        if est.t.size == 0:
            return
        account_block(self.acc, self.supply, block)      # as the live monitor accounts it
        steps = block.energy_steps.sum((1, 2))
        self.at_monitor.add(est.t, steps)
        self.at_base.add(est.t, steps)
        self.joint_mech += block.mechanical_steps.sum(0)
        self.joint_fric += block.friction_steps.sum(0)
        n = len(est.t)
        self.decim.add(t=est.t, theta=est.theta.reshape(n, -1), torque=est.torque.reshape(n, -1),
                       power=(est.mechanical_power + est.friction_power).reshape(n, -1))
        for observer in self.observers:
            observer.add(est, self.acc.schedule)

    # -- the result ------------------------------------------------------------------------------
    def result(self, path) -> BagResult:
        bag, acc, where, sensor, jcore = self.bag, self.acc, self.where, self.sensor, self.jcore
        result = BagResult(path=str(path), storage=bag.storage, topic=self.chosen, acc=acc,
                           gait=self.gait)
        problems = list(bag.problems) + self.problems
        if self.undecodable:
            problems.append(BagProblem(f"{self.undecodable} message(s) could not be decoded "
                                       "(corrupted bytes)", where))
        if bag.undecompressed:
            problems.append(BagProblem(f"{bag.undecompressed} compressed message(s) could not "
                                       "be decompressed", where))
        unknown_types = [f"{t} ({info.msgtype or 'no schema'})" for t, info in bag.topics.items()
                         if not _known(info)]
        if unknown_types:
            problems.append(BagProblem("unknown message type(s), skipped: "
                                       + ", ".join(sorted(unknown_types)), where, fatal=False))
        if self.topic is not None and self.topic not in bag.topics:
            problems.append(BagProblem(f"the requested topic {self.topic} is not in the bag "
                                       f"(topics: {_topic_list(bag)})", where))
        elif self.chosen is None:
            problems.append(BagProblem(
                "nothing to analyse: no CylinderState topic (scalf_energy_msgs/msg/CylinderState)"
                f" and no measured sensor_msgs/JointState topic in the bag (it has: "
                f"{_topic_list(bag, types=True)})", where))
        rejections = dict(self.intake.rejections)
        for counts in (sensor.rejections, jcore.rejections):
            for why, n in counts.items():
                rejections[why] = rejections.get(why, 0) + n
        if rejections.get("time stamp not increasing"):
            problems.append(BagProblem(
                f"{rejections['time stamp not increasing']} sensor message(s) out of time "
                "order (not integrated)", where, fatal=False))
        if acc.cycles_without_odometry and acc.odometry_seen:    # else: no odometry at all
            problems.append(BagProblem(
                f"{acc.cycles_without_odometry} of {acc.cycles_completed} whole cycle(s) had no "
                "odometry over their span: their distance is the gait's velocity", where,
                fatal=False))
        result.problems = problems
        if jcore.samples_used:
            self.joint_mech[...] = acc.energy_actuator     # JointState power is all mechanical
        counts = {"samples_used": sensor.samples_used + jcore.samples_used,
                  "gaps": sensor.gaps + jcore.path.gaps,
                  "clock_jumps": sensor.clock.jumps + jcore.joint_clock.jumps}
        robot = self.robot
        result.summary = results.summary(robot, acc, counts, rejections,
                                         self.intake.unknown_names, self.intake.silent_names)
        result.phases = {"stance": {"energy_j": acc.stance_energy},
                         "swing": {"energy_j": acc.swing_energy}}
        result.legs, result.joints = results.legs_and_joints(robot, acc, self.joint_mech,
                                                             self.joint_fric)
        result.cycles = results.cycles(robot, acc)
        result.gaits = by_gait(robot, acc)
        result.prediction, supply_prediction = results.prediction(
            robot, acc, result.summary["energy_cost_j_per_m"])
        fill_supply(result, robot, acc, supply_prediction)
        if self.monitor["count"]:
            # what the analysis integrated up to the monitor's stamp (None if not found)
            result.monitor = dict(self.monitor, offline_energy=self.at_monitor.value)
        result.series = self.decim.series()
        if self.intake.name_problem is not None:
            result.summary["actuator_name_problem"] = self.intake.name_problem
        if self.t0 is not None and math.isfinite(self.t_last):
            result.summary["sample_span_s"] = self.t_last - self.t0   # the bag's, window aside
        if "base" in result.monitor:
            result.monitor["base"]["offline_energy"] = self.at_base.value
        return result


SMALL_PIECE = 64         # messages: runs of pieces smaller than this are decoded as one


def _coalesce(pieces):
    """The pieces, with each run of small ones (tiny chunks) joined into one batch."""
    small: list = []
    for p in pieces:
        if len(p) < SMALL_PIECE:
            small.append(p)
            continue
        if small:
            yield join(small)
            small = []
        yield p
    if small:
        yield join(small)


def receive_times(log_ns) -> np.ndarray:
    """The receive times of messages for the future-stamp rule: their log times, s. A log time
    of 0 is unknown (NaN: no future check): a recorder on simulation time writes 0 until the
    first /clock."""
    log = np.asarray(log_ns)
    return np.where(log > 0, log * 1e-9, np.nan)


def _stamp(msg) -> float:
    """A message's header stamp, s."""
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def _topic_list(bag, types: bool = False) -> str:
    names = sorted(bag.topics)
    if not names:
        return "no topic"
    shown = [f"{n} ({bag.topics[n].msgtype or 'no type'})" if types else n for n in names[:10]]
    return ", ".join(shown) + (f" and {len(names) - 10} more" if len(names) > 10 else "")


def _joint_state_topic(bag, topic: Optional[str]) -> Optional[str]:
    """The measured JointState topic to analyse when the bag has no CylinderState topic."""
    listed = bag.listed
    if topic is not None or not listed or CYLINDER_STATE in listed.values():
        return None
    measured = [n for n, t in listed.items() if t == JOINT_STATE
                and namespace_of(n, topics.JOINT_SETPOINTS) is None]
    measured.sort(key=lambda n: (not n.endswith("joint_states"), n))
    return measured[0] if measured else None


def _known(info) -> bool:
    from ..bag.typestore import is_known
    return bool(info.msgtype) and is_known(info.msgtype)
