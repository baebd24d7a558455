"""Offline analysis of a recorded bag with exactly the live monitor's model code.

Cylinder samples stream through :class:`model.sensors.BlockSensorPath` (the batch form of the
live sensor path, equal to it row for row) into :class:`live.monitor.EnergyAccumulator` (the
live monitor's bookkeeping, fed in blocks); gait and odometry messages from the bag feed the
same accumulator. Memory stays bounded: the bag is read chunk by chunk and only decimated
series are kept for the plots.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional

import numpy as np

from .. import topics
from ..live.monitor import EnergyAccumulator, EnergyMonitorCore, MonitorConfig
from ..live.names import NameMap, NameTally, SampleError
from ..live.schedule import segment_from_message
from ..model.energy import predict_energy
from ..model.params import RobotParameters
from ..model.sensors import BlockSensorPath
from . import cdr, reader
from .bounded import Decimator, EnergyAtStamp
from .prefetch import prefetch
from .errors import BagProblem
from .typestore import CYLINDER_STATE, ENERGY_ESTIMATE, GAIT_PARAMETERS
from ..topics import in_namespace, namespace_of

ODOMETRY = "nav_msgs/msg/Odometry"
JOINT_STATE = "sensor_msgs/msg/JointState"
BLOCK_SAMPLES = 4_096    # cylinder samples handed to the sensor path at once (cache-sized)
ANCILLARY = {GAIT_PARAMETERS: topics.GAIT_PARAMETERS, ODOMETRY: topics.ODOM,
             ENERGY_ESTIMATE: topics.ENERGY}     # type: its name relative to the robot
BASE_AFTER = 0.5         # s into the bag: the monitor's estimate compared with the offline one
MAX_HELD = 64            # ancillary batches held back until the cylinder topic is known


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
                progress=None) -> BagResult:
    """Analyse one bag; problems are collected, partial results always returned.

    Args:
        topic: The CylinderState topic (default: the first topic of that type), or a
            sensor_msgs/JointState topic (velocity and effort: power |effort * velocity|, as
            the live monitor's JointState path). Without ``topic``, a bag whose metadata lists
            no CylinderState topic is analysed on its measured JointState topic
            (``joint_states`` first; never the package's setpoints).
        start, end: Window in seconds from the first cylinder sample.
        progress: ``callable(bytes_done, bytes_total)`` for a progress bar.

    Raises:
        BagError: the path is not a bag at all.
    """
    bag = reader.open_bag(path)
    from .typestore import base_types
    base_types()                   # fix the known types before any bag schema is registered
    result = BagResult(path=str(path), storage=bag.storage, topic=topic)
    where = bag.files[0] if len(bag.files) == 1 else bag.path   # name the file in problems
    acc = EnergyAccumulator(robot, config)
    sensor = BlockSensorPath(robot, config.sensor)
    names = NameMap(robot.actuator_names, len(robot.leg_names))
    rejections: Dict[str, int] = {}
    unknown_names = NameTally()
    decim = Decimator()
    at_monitor = EnergyAtStamp()     # offline energy at the monitor's last estimate
    # ... and at its first estimate inside the bag's samples: a recorder that subscribed after
    # the monitor lacks the samples before, so the two compare over [base, last]
    at_base = EnergyAtStamp()
    joint_mech = np.zeros((len(robot.leg_names), 2))
    joint_fric = np.zeros((len(robot.leg_names), 2))
    monitor: Dict[str, object] = {"count": 0}   # the latest scalf/energy and how many
    chosen: Dict[str, Optional[str]] = {"topic": topic}
    t_first: Dict[str, float] = {}
    undecodable = 0
    joints = _joint_state_topic(bag, topic)
    jcore = EnergyMonitorCore(robot, config)    # the live JointState path, on this accountant
    jcore.acc = acc

    def wanted(name: str, msgtype: str) -> bool:
        if msgtype == CYLINDER_STATE:
            return topic is None or name == topic
        if msgtype == JOINT_STATE:
            return name == joints or name == topic
        return msgtype in (GAIT_PARAMETERS, ODOMETRY, ENERGY_ESTIMATE)

    def account(block) -> None:
        est = block.estimate
        if est.t.size == 0:
            return
        acc.add_rows(est.t, est.segment, block.energy_steps)
        steps = block.energy_steps.sum((1, 2))
        at_monitor.add(est.t, steps)
        at_base.add(est.t, steps)
        joint_mech[...] += block.mechanical_steps.sum(0)
        joint_fric[...] += block.friction_steps.sum(0)
        decim.add(t=est.t, theta=est.theta.reshape(len(est.t), -1),
                  torque=est.torque.reshape(len(est.t), -1),
                  power=(est.mechanical_power + est.friction_power).reshape(len(est.t), -1))

    pending: List[tuple] = []
    pending_n = [0]

    def push_pending() -> None:
        """Hand the buffered samples to the sensor path as one block."""
        if not pending:
            return
        stamp = np.concatenate([p[0] for p in pending])
        length = np.concatenate([p[1] for p in pending])
        force = np.concatenate([p[2] for p in pending])
        receive = np.concatenate([p[3] for p in pending]) * 1e-9   # log time: when recorded
        pending.clear()
        pending_n[0] = 0
        if start is not None or end is not None:
            t0 = t_first["t0"]
            keep = np.ones(stamp.size, dtype=bool)
            if start is not None:
                keep &= stamp >= t0 + start
            if end is not None:
                keep &= stamp <= t0 + end
            stamp, length, force, receive = stamp[keep], length[keep], force[keep], receive[keep]
        account(sensor.push(stamp, length, force, receive))

    batches = prefetch(reader.batches(bag, wanted, (lambda n: progress(n, bag.size))
                                      if progress else None))
    # gait, odometry and monitor messages count only from the cylinder topic's namespace (a
    # bag may hold several robots); until that topic is known they wait (a bounded number)
    scope: Dict[str, object] = {"known": topic is not None,
                                "ns": namespace_of(topic) if topic else None}
    held: List[object] = []

    def ours(batch) -> bool:
        ns = scope["ns"]
        rel = ANCILLARY[batch.msgtype]
        return ns is None or batch.topic == in_namespace(rel, ns)

    def ancillary(batch) -> None:
        nonlocal undecodable
        decoded, bad = cdr.decode_all(batch)
        undecodable += bad
        for _, msg in decoded:
            if batch.msgtype == GAIT_PARAMETERS:
                try:
                    acc.set_gait(segment_from_message(msg, robot))
                    result.gait = {"step_length": msg.step_length,
                                   "gait_cycle": msg.gait_cycle,
                                   "step_height": msg.step_height,
                                   "standing_height": msg.standing_height,
                                   "duty_cycle": msg.duty_cycle,
                                   "support_model": msg.support_model}
                except ValueError as exc:
                    result.problems.append(BagProblem(f"invalid gait in {batch.topic}: "
                                                      f"{exc}", path, fatal=False))
            elif batch.msgtype == ODOMETRY:
                stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
                acc.add_odometry(stamp, msg.pose.pose.position.x)
            else:
                stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
                monitor["count"] += 1
                if stamp >= monitor.get("stamp", -np.inf):
                    monitor.update(stamp=stamp, energy=msg.energy,
                                   energy_cost=msg.energy_cost,
                                   cycles_completed=msg.cycles_completed,
                                   samples_used=msg.samples_used, gaps=msg.gaps)
                    at_monitor.ask(stamp)
                # the base: the first estimate BASE_AFTER s into the bag that integrated a
                # sample (one with none is stamped with the monitor's clock, not a sample's;
                # the monitor and the recorder start their subscriptions at different moments,
                # and a loaded machine delivers the first samples in bursts)
                if ("base" not in monitor and "t0" in t_first
                        and stamp > t_first["t0"] + BASE_AFTER and msg.samples_used > 0):
                    monitor["base"] = {"stamp": stamp, "energy": msg.energy}
                    at_base.ask(stamp)

    def decide(cylinder_topic: Optional[str]) -> None:
        scope["known"] = True
        scope["ns"] = namespace_of(cylinder_topic) if cylinder_topic else None
        for b in held:
            if ours(b):
                ancillary(b)
        held.clear()

    for batch in batches:
        if batch.msgtype in ANCILLARY:
            if not scope["known"]:
                held.append(batch)
                if len(held) > MAX_HELD:        # no cylinder topic so far: take them all
                    decide(None)
            elif ours(batch):
                ancillary(batch)
            continue
        if chosen["topic"] is None:
            chosen["topic"] = batch.topic
            if not scope["known"]:
                decide(batch.topic)
        elif batch.topic != chosen["topic"]:
            continue
        if batch.msgtype == JOINT_STATE:
            undecodable += _joint_states(jcore, batch, start, end, t_first)
            continue
        groups, bad = cdr.decode_cylinder_states(batch)
        undecodable += bad
        order = []
        for g in groups:
            if len(g.stamp) == 0:
                continue
            if g.reason:
                rejections[g.reason] = rejections.get(g.reason, 0) + len(g.stamp)
                continue
            try:
                idx, unknown = names.order(g.names)
            except SampleError as exc:
                rejections[exc.reason] = rejections.get(exc.reason, 0) + len(g.stamp)
                continue
            unknown_names.update(unknown)
            n_legs = len(robot.leg_names)
            order.append((g.log_time, g.stamp, g.length[:, idx].reshape(-1, n_legs, 2),
                          g.force[:, idx].reshape(-1, n_legs, 2)))
        if not order:
            continue
        log = np.concatenate([o[0] for o in order])
        srt = np.argsort(log, kind="stable")            # bag (receive) order, as live
        stamps = np.concatenate([o[1] for o in order])[srt]
        t_first.setdefault("t0", float(stamps[0]))     # the first sample, in receive order
        pending.append((stamps,
                        np.concatenate([o[2] for o in order])[srt],
                        np.concatenate([o[3] for o in order])[srt], log[srt]))
        pending_n[0] += srt.size
        if pending_n[0] >= BLOCK_SAMPLES:
            push_pending()
    if not scope["known"]:
        decide(None)
    push_pending()
    account(sensor.finish())
    jcore.flush()
    at_monitor.finish()
    at_base.finish()
    acc.discard_open_cycle()
    result.acc = acc
    result.topic = chosen["topic"]
    result.problems = list(bag.problems) + result.problems
    if undecodable:
        result.problems.append(BagProblem(f"{undecodable} message(s) could not be decoded "
                                          "(corrupted bytes)", where))
    if bag.undecompressed:
        result.problems.append(BagProblem(f"{bag.undecompressed} compressed message(s) could "
                                          "not be decompressed", where))
    unknown_types = [f"{t} ({info.msgtype or 'no schema'})" for t, info in bag.topics.items()
                     if not _known(info)]
    if unknown_types:
        result.problems.append(BagProblem("unknown message type(s), skipped: "
                                          + ", ".join(sorted(unknown_types)), where, fatal=False))
    if topic is not None and topic not in bag.topics:
        result.problems.append(BagProblem(f"the requested topic {topic} is not in the bag "
                                          f"(topics: {_topic_list(bag)})", where))
    elif result.topic is None:
        result.problems.append(BagProblem(
            "nothing to analyse: no CylinderState topic (scalf_energy_msgs/msg/CylinderState) "
            "and no measured sensor_msgs/JointState topic in the bag", where))
    for counts in (sensor.rejections, jcore.rejections):
        for why, n in counts.items():
            rejections[why] = rejections.get(why, 0) + n
    if rejections.get("time stamp not increasing"):
        result.problems.append(BagProblem(
            f"{rejections['time stamp not increasing']} sensor message(s) out of time order "
            "(not integrated)", where, fatal=False))
    if jcore.samples_used:
        joint_mech[...] = acc.energy_actuator     # JointState power is all mechanical
    counts = {"samples_used": sensor.samples_used + jcore.samples_used,
              "gaps": sensor.gaps + jcore.path.gaps,
              "clock_jumps": sensor.clock.jumps + jcore.joint_clock.jumps}
    _fill(result, robot, acc, counts, rejections, unknown_names, joint_mech, joint_fric,
          decim, monitor, at_monitor)
    if "base" in result.monitor:
        result.monitor["base"]["offline_energy"] = at_base.value
    return result


def _topic_list(bag) -> str:
    names = sorted(bag.topics)
    return ", ".join(names[:10]) + (f" and {len(names) - 10} more" if len(names) > 10 else "")


def _joint_state_topic(bag, topic: Optional[str]) -> Optional[str]:
    """The measured JointState topic to analyse when the bag has no CylinderState topic."""
    listed = bag.listed
    if topic is not None or not listed or CYLINDER_STATE in listed.values():
        return None
    measured = [n for n, t in listed.items() if t == JOINT_STATE
                and namespace_of(n, topics.JOINT_SETPOINTS) is None]
    measured.sort(key=lambda n: (not n.endswith("joint_states"), n))
    return measured[0] if measured else None


def _joint_states(core: EnergyMonitorCore, batch, start, end, t_first) -> int:
    """Feed a batch of JointState messages to the live JointState path; the undecodable count."""
    decoded, bad = cdr.decode_all(batch)
    for i, msg in decoded:
        stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        t0 = t_first.setdefault("t0", stamp)
        if (start is not None and stamp < t0 + start) or (end is not None and stamp > t0 + end):
            continue
        core.add_joint_state(stamp, list(msg.name), msg.velocity.tolist(),
                             msg.effort.tolist(), int(batch.log_time[i]) * 1e-9)
    return bad


def _known(info) -> bool:
    from .typestore import is_known
    return bool(info.msgtype) and is_known(info.msgtype)


def _fill(result: BagResult, robot, acc: EnergyAccumulator, counts, rejections, unknown_names,
          joint_mech, joint_fric, decim, monitor, at_monitor) -> None:
    duration = acc.integrated_time
    distance, source = acc.distance()
    energy = acc.energy
    cycles = list(acc.cycles)
    whole_e = sum(c.total_energy for c in cycles)
    whole_d = sum(c.distance for c in cycles)
    cost_all = whole_e / whole_d if cycles and whole_d > 0 else float("nan")
    cost_since = energy / distance if distance > 0 else float("nan")
    weight = robot.weight
    result.summary = {
        "samples_used": counts["samples_used"],
        "samples_rejected": int(sum(rejections.values())),
        "rejections": dict(sorted(rejections.items())),
        "unknown_actuator_names": unknown_names.sorted(),
        "unknown_actuator_names_not_remembered": unknown_names.not_remembered,
        "gaps": counts["gaps"],
        "clock_jumps": counts["clock_jumps"],
        "first_time": acc.first_time, "last_time": acc.last_time,
        "integrated_time_s": duration,
        "energy_j": energy,
        "distance_m": distance, "distance_source": source,
        "mean_power_w": energy / duration if duration > 0 else float("nan"),
        "whole_cycles": len(cycles),
        "energy_cost_j_per_m": cost_all,
        "energy_cost_last_cycles_j_per_m": acc.energy_cost_recent() or float("nan"),
        "energy_cost_since_start_j_per_m": cost_since,
        "cost_of_transport": cost_all / weight if math.isfinite(cost_all) else float("nan"),
        "stance_energy_j": acc.stance_energy, "swing_energy_j": acc.swing_energy,
        "unknown_phase_energy_j": acc.unknown_phase_energy,
    }
    result.phases = {"stance": {"energy_j": acc.stance_energy},
                     "swing": {"energy_j": acc.swing_energy}}
    leg_e = acc.energy_actuator.sum(-1)
    for i, leg in enumerate(robot.leg_names):
        st = sum(c.leg_energy[i] for c in cycles) if cycles else 0.0
        result.legs[leg] = {"energy_j": float(leg_e[i]),
                            "mean_power_w": float(leg_e[i] / duration) if duration > 0 else 0.0,
                            "whole_cycle_energy_j": float(st)}
        for j, joint in enumerate(robot.joint_names):
            e_m, e_f = float(joint_mech[i, j]), float(joint_fric[i, j])
            result.joints[f"{leg}_{joint}"] = {
                "mechanical_energy_j": e_m, "friction_energy_j": e_f,
                "energy_j": e_m + e_f,
                "mean_power_w": (e_m + e_f) / duration if duration > 0 else 0.0}
    for c in cycles:
        result.cycles.append({"start": c.start, "end": c.end,
                              "stance_energy_j": c.stance_energy,
                              "swing_energy_j": c.swing_energy,
                              "total_energy_j": c.total_energy, "distance_m": c.distance,
                              "energy_cost_j_per_m": c.total_energy / c.distance
                              if c.distance > 0 else float("nan"),
                              "cost_of_transport": c.total_energy / c.distance / weight
                              if c.distance > 0 else float("nan"),
                              "samples": c.samples,
                              "legs": {leg: float(c.leg_energy[i])
                                       for i, leg in enumerate(robot.leg_names)}})
    sched = acc.schedule
    if sched is not None and acc.last_time is not None:
        seg = sched.segment_at(acc.last_time)
        pred = predict_energy(robot, seg.gait, seg.support_model)
        d = pred.as_dict()
        per_cycle = float(pred.leg_energy.sum())
        result.prediction = {
            "support_model": seg.support_model,
            "energy_cost_j_per_m": d["energy_cost_j_per_m"],
            "robot_energy_per_cycle_j": d["total_energy_j"],
            "sum_of_legs_energy_per_cycle_j": per_cycle,
            "stance_energy_per_cycle_j": float(pred.leg_stance_energy.sum()),
            "swing_energy_per_cycle_j": float(pred.leg_swing_energy.sum()),
            "mean_power_w": d["mean_power_w"],
            "velocity_m_s": d["velocity_m_s"],
            "legs": {leg: float(pred.leg_energy[i]) for i, leg in enumerate(robot.leg_names)},
        }
        if math.isfinite(cost_all):
            result.prediction["measured_over_predicted"] = cost_all / d["energy_cost_j_per_m"]
    if monitor["count"]:
        result.monitor = dict(monitor)
        # what the analysis integrated up to the monitor's stamp (None if not found)
        result.monitor["offline_energy"] = at_monitor.value
    result.series = decim.series()
