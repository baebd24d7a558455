"""A twin run as a rosbag2 bag with the topics and types the live system records.

``scalf/cylinder_states`` (every sample), ``scalf/joint_setpoints`` (what the publisher sent),
``scalf/gait_parameters`` (latched, once), ``scalf/odom`` (the body's measured motion),
``joint_states`` (measured position, velocity, effort), ``scalf/foot_contacts`` and
``scalf/hydraulic_state`` (the chambers' pressures and the supply's flow, every control tick,
stamped as the cylinder sample of the same tick), all stamped
``start + simulation time``; log times equal the stamps (a bag recorded off a perfect bus). The
bag is written through :class:`~scalf_energy_ros.bag.writer.DurableBagWriter` (MCAP with CRCs),
so ``scalf-energy analyze`` reads it like any recording.
"""
from __future__ import annotations

import heapq
import pathlib
from typing import Iterator, Tuple

import numpy as np

from .. import topics
from ..bag.typestore import (CYLINDER_STATE, FOOT_CONTACTS, GAIT_PARAMETERS, HYDRAULIC_STATE,
                             JOINT_STATE, ODOMETRY, typestore)
from ..bag.cdr_encode import TemplateEncoder
from ..bag.writer import DurableBagWriter
from ..monitor.schedule import GaitSegment
from ..model.description.params import RobotParameters
from .offline import TwinRun
from .twin import in_contact


def _topic(name: str, namespace: str) -> str:
    return topics.in_namespace(name, namespace)


class _Builder:
    """rosbags message objects of the package's types (all fields given, as rosbags wants);
    every message takes its header, :meth:`header` of a simulation time or :meth:`header_at`
    of a stamp."""

    def __init__(self, start: float, base_frame: str = "base_link", odom_frame: str = "odom"):
        self.T = typestore().types
        self.start = start
        self.base, self.odom_frame = base_frame, odom_frame

    def stamp(self, t: float):
        ns = _ns(self.start, t)
        return self.time(ns // 1_000_000_000, ns % 1_000_000_000)

    def time(self, sec: int, nanosec: int):
        return self.T["builtin_interfaces/msg/Time"](sec=int(sec), nanosec=int(nanosec))

    def header(self, t: float, frame: str):
        return self.T["std_msgs/msg/Header"](stamp=self.stamp(t), frame_id=frame)

    def header_at(self, sec: int, nanosec: int, frame: str):
        return self.T["std_msgs/msg/Header"](stamp=self.time(sec, nanosec), frame_id=frame)

    def vector(self, v):
        return self.T["geometry_msgs/msg/Vector3"](x=float(v[0]), y=float(v[1]), z=float(v[2]))

    def cylinders(self, header, names, length, force):
        return self.T[CYLINDER_STATE](header=header, name=names,
                                      length=np.ascontiguousarray(length, float).ravel(),
                                      force=np.ascontiguousarray(force, float).ravel())

    def joints(self, header, names, position, velocity, effort):
        return self.T[JOINT_STATE](header=header, name=names,
                                   position=np.ascontiguousarray(position, float).ravel(),
                                   velocity=np.ascontiguousarray(velocity, float).ravel(),
                                   effort=np.ascontiguousarray(effort, float).ravel())

    def gait(self, seg: GaitSegment, velocity: float):
        g = seg.gait
        return self.T[GAIT_PARAMETERS](
            header=self.header(seg.begin, self.base), step_length=float(g.step_length),
            gait_cycle=float(g.gait_cycle), step_height=float(g.step_height),
            standing_height=float(g.standing_height), duty_cycle=float(g.duty_cycle),
            velocity=float(velocity), support_model=seg.support_model,
            cycle_start=self.stamp(seg.begin), blend_duration=float(seg.blend_duration))

    def odometry(self, header, position, orientation, velocity, rate):
        """``orientation``: the quaternion x, y, z, w (the message's order)."""
        T = self.T
        x, y, z, w = (float(v) for v in orientation)
        pose = T["geometry_msgs/msg/PoseWithCovariance"](
            pose=T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=float(position[0]), y=float(position[1]),
                                                      z=float(position[2])),
                orientation=T["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w)),
            covariance=np.zeros(36))
        twist = T["geometry_msgs/msg/TwistWithCovariance"](
            twist=T["geometry_msgs/msg/Twist"](linear=self.vector(velocity),
                                               angular=self.vector(rate)),
            covariance=np.zeros(36))
        return T[ODOMETRY](header=header, child_frame_id=self.base, pose=pose, twist=twist)

    def hydraulics(self, header, names, pressure_a, pressure_b, supply_pressure, supply_flow):
        return self.T[HYDRAULIC_STATE](
            header=header, name=names,
            pressure_a=np.ascontiguousarray(pressure_a, float).ravel(),
            pressure_b=np.ascontiguousarray(pressure_b, float).ravel(),
            supply_pressure=float(supply_pressure), supply_flow=float(supply_flow))

    def contacts(self, header, legs, forces, contact):
        forces = np.asarray(forces, dtype=float).reshape(len(legs), 3)
        return self.T[FOOT_CONTACTS](header=header, leg_name=legs,
                                     force=[self.vector(f) for f in forces],
                                     contact=np.asarray(contact, dtype=bool).ravel())


def run_messages(robot: RobotParameters, run: TwinRun, start: float, namespace: str = "/"
                 ) -> Iterator[Tuple[str, str, int, object]]:
    """``(topic, type, log time ns, message)`` of a run, in time order, built one by one: the
    reference that :func:`run_records` equals byte for byte (tests/test_cdr_encode.py)."""
    merged = heapq.merge(*_streams(robot, run, start, namespace), key=lambda e: (e[0], e[1]))
    for t, _, (topic, msgtype, msg) in merged:
        yield topic, msgtype, _ns(start, t), msg


def run_records(robot: RobotParameters, run: TwinRun, start: float, namespace: str = "/"
                ) -> Iterator[Tuple[str, str, int, bytes]]:
    """``(topic, type, log time ns, CDR bytes)`` of a run: the messages of
    :func:`run_messages` in the same order, byte for byte, every stream but the one gait
    message encoded in bulk by template (bag/cdr_encode.py) and the streams put in time order
    by one stable sort of (time, rank)."""
    streams = [(topic, msgtype, np.asarray(times, dtype=float), data)
               for topic, msgtype, times, data in _encoded_streams(robot, run, start, namespace)]
    times = np.concatenate([s[2] for s in streams])
    ranks = np.concatenate([np.full(s[2].size, k) for k, s in enumerate(streams)])
    data = [raw for s in streams for raw in s[3]]
    order = np.lexsort((ranks, times))            # stable: a stream's equal times keep order
    stamps = _ns_of(start, times).tolist()
    names = [(s[0], s[1]) for s in streams]
    for i, k in zip(order.tolist(), ranks[order].tolist()):
        topic, msgtype = names[k]
        yield topic, msgtype, stamps[i], data[i]


def _ns(start: float, t: float) -> int:
    """The stamp of simulation time ``t``, ns."""
    return int(round((start + t) * 1e9))


def _ns_of(start: float, t) -> np.ndarray:
    """:func:`_ns` of every time of an array: the same float sum and the same round half to
    even, in numpy."""
    return np.round((start + np.asarray(t, dtype=float)) * 1e9).astype(np.int64)


def _state_index(run: TwinRun) -> np.ndarray:
    """The control tick whose joint state each body sample publishes."""
    return np.minimum(np.searchsorted(run.t, run.body_t), run.t.size - 1)


def _orientation(run: TwinRun) -> np.ndarray:
    """The body's quaternions in the message's order x, y, z, w, (M, 4)."""
    return np.asarray(run.body_quaternion, dtype=float).reshape(-1, 4)[:, [1, 2, 3, 0]]


def _streams(robot: RobotParameters, run: TwinRun, start: float, namespace: str) -> list:
    """The run's streams of ``(simulation time, rank, (topic, type, message))``, each in time
    order; the rank orders one instant's messages: the gait (0), setpoints (1), odometry (2),
    cylinder states (3), joint states (4), foot contacts (5), hydraulic states (6)."""
    b = _Builder(start)
    actuators, joints = list(robot.actuator_names), list(robot.joint_names_full)
    legs = list(robot.leg_names)
    seg = run.segment()

    def gait():
        yield 0.0, 0, (_topic(topics.GAIT_PARAMETERS, namespace), GAIT_PARAMETERS,
                       b.gait(seg, seg.velocity(robot)))

    def cylinders():
        topic = _topic(topics.CYLINDER_STATES, namespace)
        for k, t in enumerate(run.t):
            yield t, 3, (topic, CYLINDER_STATE, b.cylinders(b.header(t, b.base), actuators,
                                                          run.length[k], run.force[k]))

    def setpoints():
        topic = _topic(topics.JOINT_SETPOINTS, namespace)
        sp = run.setpoint
        for k, t in enumerate(run.setpoint_t):
            yield t, 1, (topic, JOINT_STATE, b.joints(b.header(t, ""), joints, sp["theta"][k],
                                                      sp["theta_dot"][k], sp["torque"][k]))

    def states():
        odom = _topic(topics.ODOM, namespace)
        js = _topic(topics.JOINT_STATES, namespace)
        feet = _topic(topics.FOOT_CONTACTS, namespace)
        k_of, orientation = _state_index(run), _orientation(run)
        contact = in_contact(run.foot_force)
        for i, t in enumerate(run.body_t):
            k = int(k_of[i])
            yield t, 2, (odom, ODOMETRY, b.odometry(b.header(t, b.odom_frame),
                                                    run.body_position[i], orientation[i],
                                                    run.body_velocity[i], run.body_rate[i]))
            yield t, 4, (js, JOINT_STATE, b.joints(b.header(t, ""), joints, run.theta[k],
                                                   run.theta_dot[k], run.effort[k]))
            yield t, 5, (feet, FOOT_CONTACTS, b.contacts(b.header(t, b.odom_frame), legs,
                                                         run.foot_force[i], contact[i]))

    def hydraulics():
        h = run.hydraulic
        topic = _topic(topics.HYDRAULIC_STATE, namespace)
        for i, k in enumerate(h.t_index if h is not None else ()):
            yield run.t[k], 6, (topic, HYDRAULIC_STATE, b.hydraulics(
                b.header(run.t[k], b.base), actuators, h.pressure_a[i], h.pressure_b[i],
                h.supply_pressure[i], h.supply_flow[i]))

    return [gait(), states(), setpoints(), cylinders(), hydraulics()]


def _encoded_streams(robot: RobotParameters, run: TwinRun, start: float, namespace: str):
    """``(topic, type, simulation times, CDR bytes)`` of every stream, in rank order (see
    :func:`_streams`): each message of a stream encoded by one template."""
    store, b = typestore(), _Builder(start)
    actuators, joints = list(robot.actuator_names), list(robot.joint_names_full)
    legs = list(robot.leg_names)
    n, n_legs = len(actuators), len(legs)
    seg = run.segment()

    def encoder(msgtype, frame, make, sizes):
        return TemplateEncoder(store, msgtype, lambda sec, nsec, **f: make(
            b.header_at(sec, nsec, frame), **f), sizes)

    def stamps(times):
        return _ns_of(start, times)

    cyl = encoder(CYLINDER_STATE, b.base, lambda h, length, force: b.cylinders(
        h, actuators, length, force), {"length": n, "force": n})
    jst = encoder(JOINT_STATE, "", lambda h, position, velocity, effort: b.joints(
        h, joints, position, velocity, effort), {"position": n, "velocity": n, "effort": n})
    odom = encoder(ODOMETRY, b.odom_frame, b.odometry,
                   {"position": 3, "orientation": 4, "velocity": 3, "rate": 3})
    feet = encoder(FOOT_CONTACTS, b.odom_frame, lambda h, forces, contact: b.contacts(
        h, legs, forces, contact), {"forces": 3 * n_legs, "contact": (n_legs, bool)})
    sp, k, h = run.setpoint, _state_index(run), run.hydraulic
    gait = bytes(store.serialize_cdr(b.gait(seg, seg.velocity(robot)), GAIT_PARAMETERS))
    yield _topic(topics.GAIT_PARAMETERS, namespace), GAIT_PARAMETERS, [0.0], [gait]
    yield (_topic(topics.JOINT_SETPOINTS, namespace), JOINT_STATE, run.setpoint_t,
           jst.encode(stamps(run.setpoint_t), position=sp["theta"], velocity=sp["theta_dot"],
                      effort=sp["torque"]))
    body = stamps(run.body_t)
    yield (_topic(topics.ODOM, namespace), ODOMETRY, run.body_t,
           odom.encode(body, position=run.body_position, orientation=_orientation(run),
                       velocity=run.body_velocity, rate=run.body_rate))
    yield (_topic(topics.CYLINDER_STATES, namespace), CYLINDER_STATE, run.t,
           cyl.encode(stamps(run.t), length=run.length, force=run.force))
    yield (_topic(topics.JOINT_STATES, namespace), JOINT_STATE, run.body_t,
           jst.encode(body, position=run.theta[k], velocity=run.theta_dot[k],
                      effort=run.effort[k]))
    yield (_topic(topics.FOOT_CONTACTS, namespace), FOOT_CONTACTS, run.body_t,
           feet.encode(body, forces=run.foot_force, contact=in_contact(run.foot_force)))
    if h is not None:
        hyd = encoder(HYDRAULIC_STATE, b.base, lambda hd, pressure_a, pressure_b,
                      supply_pressure, supply_flow: b.hydraulics(
                          hd, actuators, pressure_a, pressure_b, supply_pressure[0],
                          supply_flow[0]),
                      {"pressure_a": n, "pressure_b": n, "supply_pressure": 1, "supply_flow": 1})
        hyd_t = run.t[h.t_index]
        yield (_topic(topics.HYDRAULIC_STATE, namespace), HYDRAULIC_STATE, hyd_t,
               hyd.encode(stamps(hyd_t), pressure_a=h.pressure_a, pressure_b=h.pressure_b,
                          supply_pressure=h.supply_pressure, supply_flow=h.supply_flow))


def write_run_bag(path, robot: RobotParameters, run: TwinRun, start: float, *,
                  storage: str = "mcap", namespace: str = "/") -> DurableBagWriter:
    """Write the run's bag to the new directory ``path``."""
    out = DurableBagWriter(pathlib.Path(path), storage, flush_interval=None)
    try:
        for topic, msgtype, stamp, data in run_records(robot, run, start, namespace):
            out.add_topic(topic, msgtype)
            out.write(topic, stamp, data)
    finally:
        out.close()
    return out
