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
    """rosbags message objects of the package's types (all fields given, as rosbags wants)."""

    def __init__(self, start: float, base_frame: str = "base_link", odom_frame: str = "odom"):
        self.T = typestore().types
        self.start = start
        self.base, self.odom_frame = base_frame, odom_frame

    def stamp(self, t: float):
        ns = int(round((self.start + t) * 1e9))
        return self.time(ns // 1_000_000_000, ns % 1_000_000_000)

    def time(self, sec: int, nanosec: int):
        return self.T["builtin_interfaces/msg/Time"](sec=int(sec), nanosec=int(nanosec))

    def header(self, t: float, frame: str):
        return self.T["std_msgs/msg/Header"](stamp=self.stamp(t), frame_id=frame)

    def vector(self, v):
        return self.T["geometry_msgs/msg/Vector3"](x=float(v[0]), y=float(v[1]), z=float(v[2]))

    def cylinders(self, t, names, length, force):
        return self.T[CYLINDER_STATE](header=self.header(t, self.base), name=names,
                                      length=np.ascontiguousarray(length, float).ravel(),
                                      force=np.ascontiguousarray(force, float).ravel())

    def joints(self, t, names, position, velocity, effort):
        return self.T[JOINT_STATE](header=self.header(t, ""), name=names,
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

    def odometry(self, t, position, quaternion, velocity, rate):
        T = self.T
        w, x, y, z = (float(v) for v in quaternion)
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
        return T[ODOMETRY](header=self.header(t, self.odom_frame), child_frame_id=self.base,
                           pose=pose, twist=twist)

    def hydraulics(self, t, names, pressure_a, pressure_b, supply_pressure, supply_flow):
        return self.T[HYDRAULIC_STATE](
            header=self.header(t, self.base), name=names,
            pressure_a=np.ascontiguousarray(pressure_a, float).ravel(),
            pressure_b=np.ascontiguousarray(pressure_b, float).ravel(),
            supply_pressure=float(supply_pressure), supply_flow=float(supply_flow))

    def contacts(self, t, legs, forces):
        return self.T[FOOT_CONTACTS](
            header=self.header(t, self.odom_frame), leg_name=legs,
            force=[self.vector(f) for f in forces],
            contact=in_contact(forces))


def run_messages(robot: RobotParameters, run: TwinRun, start: float, namespace: str = "/"
                 ) -> Iterator[Tuple[str, str, int, object]]:
    """``(topic, type, log time ns, message)`` of a run, in time order."""
    merged = heapq.merge(*_streams(robot, run, start, namespace, True),
                         key=lambda e: (e[0], e[1]))
    for t, _, (topic, msgtype, msg) in merged:
        yield topic, msgtype, _ns(start, t), msg


def run_records(robot: RobotParameters, run: TwinRun, start: float, namespace: str = "/"
                ) -> Iterator[Tuple[str, str, int, bytes]]:
    """``(topic, type, log time ns, CDR bytes)`` of a run: the messages of
    :func:`run_messages` in the same order, byte for byte; the three high-rate streams (cylinder
    states, hydraulic states, setpoints) encoded in bulk by template (bag/cdr_encode.py), the
    rest one by one."""
    store = typestore()
    b = _Builder(start)
    actuators, joints = list(robot.actuator_names), list(robot.joint_names_full)
    n = len(actuators)
    header = b.T["std_msgs/msg/Header"]
    cyl = TemplateEncoder(store, CYLINDER_STATE, lambda sec, nsec, length, force: b.T[
        CYLINDER_STATE](header=header(stamp=b.time(sec, nsec), frame_id=b.base),
                        name=actuators, length=length, force=force),
        {"length": n, "force": n})
    jst = TemplateEncoder(store, JOINT_STATE, lambda sec, nsec, position, velocity, effort: b.T[
        JOINT_STATE](header=header(stamp=b.time(sec, nsec), frame_id=""), name=joints,
                     position=position, velocity=velocity, effort=effort),
        {"position": n, "velocity": n, "effort": n})
    cyl_bytes = cyl.encode(_ns_of(start, run.t), length=run.length, force=run.force)
    hyd = TemplateEncoder(store, HYDRAULIC_STATE, lambda sec, nsec, pressure_a, pressure_b,
                          supply_pressure, supply_flow: b.T[HYDRAULIC_STATE](
        header=header(stamp=b.time(sec, nsec), frame_id=b.base), name=actuators,
        pressure_a=pressure_a, pressure_b=pressure_b, supply_pressure=float(supply_pressure[0]),
        supply_flow=float(supply_flow[0])),
        {"pressure_a": n, "pressure_b": n, "supply_pressure": 1, "supply_flow": 1})
    h = run.hydraulic
    hyd_t = run.t[h.t_index] if h is not None else np.empty(0)
    hyd_bytes = (hyd.encode(_ns_of(start, hyd_t), pressure_a=h.pressure_a,
                            pressure_b=h.pressure_b, supply_pressure=h.supply_pressure,
                            supply_flow=h.supply_flow) if h is not None else [])
    sp = run.setpoint
    sp_bytes = jst.encode(_ns_of(start, run.setpoint_t), position=sp["theta"],
                          velocity=sp["theta_dot"], effort=sp["torque"])

    def encoded(times, rank, topic, msgtype, data):
        for t, raw in zip(times, data):
            yield t, rank, (topic, msgtype, raw)

    merged = heapq.merge(*_streams(robot, run, start, namespace, False),
                         encoded(run.setpoint_t, 1, _topic(topics.JOINT_SETPOINTS, namespace),
                                 JOINT_STATE, sp_bytes),
                         encoded(run.t, 3, _topic(topics.CYLINDER_STATES, namespace),
                                 CYLINDER_STATE, cyl_bytes),
                         encoded(hyd_t, 6, _topic(topics.HYDRAULIC_STATE, namespace),
                                 HYDRAULIC_STATE, hyd_bytes),
                         key=lambda e: (e[0], e[1]))
    for t, _, (topic, msgtype, msg) in merged:
        yield topic, msgtype, _ns(start, t), (msg if isinstance(msg, bytes)
                                              else bytes(store.serialize_cdr(msg, msgtype)))


def _ns(start: float, t: float) -> int:
    """The stamp of simulation time ``t``, ns."""
    return int(round((start + t) * 1e9))


def _ns_of(start: float, t) -> np.ndarray:
    """:func:`_ns` of every time of an array: the same float sum and the same round half to
    even, in numpy."""
    return np.round((start + np.asarray(t, dtype=float)) * 1e9).astype(np.int64)


def _streams(robot: RobotParameters, run: TwinRun, start: float, namespace: str,
             high_rate: bool) -> list:
    """The run's streams of ``(simulation time, rank, (topic, type, message))``, each in time
    order (the rank orders one instant's messages); ``high_rate=False``: without the
    setpoints (rank 1), the cylinder states (rank 3) and the hydraulic states (rank 6)."""
    b = _Builder(start)
    actuators, joints = list(robot.actuator_names), list(robot.joint_names_full)
    legs = list(robot.leg_names)
    seg = GaitSegment(run.gait, run.support_model, 0.0, 0.0)

    def gait():
        yield 0.0, 0, (_topic(topics.GAIT_PARAMETERS, namespace), GAIT_PARAMETERS,
                       b.gait(seg, seg.velocity(robot)))

    def cylinders():
        topic = _topic(topics.CYLINDER_STATES, namespace)
        for k, t in enumerate(run.t):
            yield t, 3, (topic, CYLINDER_STATE, b.cylinders(t, actuators, run.length[k],
                                                          run.force[k]))

    def setpoints():
        topic = _topic(topics.JOINT_SETPOINTS, namespace)
        sp = run.setpoint
        for k, t in enumerate(run.setpoint_t):
            yield t, 1, (topic, JOINT_STATE, b.joints(t, joints, sp["theta"][k],
                                                      sp["theta_dot"][k], sp["torque"][k]))

    def states():
        odom = _topic(topics.ODOM, namespace)
        js = _topic(topics.JOINT_STATES, namespace)
        feet = _topic(topics.FOOT_CONTACTS, namespace)
        k_of = np.searchsorted(run.t, run.body_t)
        for i, t in enumerate(run.body_t):
            k = min(int(k_of[i]), run.t.size - 1)
            yield t, 2, (odom, ODOMETRY, b.odometry(t, run.body_position[i],
                                                    run.body_quaternion[i],
                                                    run.body_velocity[i], run.body_rate[i]))
            yield t, 4, (js, JOINT_STATE, b.joints(t, joints, run.theta[k], run.theta_dot[k],
                                                   run.effort[k]))
            yield t, 5, (feet, FOOT_CONTACTS, b.contacts(t, legs, run.foot_force[i]))

    def hydraulics():
        h = run.hydraulic
        topic = _topic(topics.HYDRAULIC_STATE, namespace)
        for i, k in enumerate(h.t_index if h is not None else ()):
            yield run.t[k], 6, (topic, HYDRAULIC_STATE, b.hydraulics(
                run.t[k], actuators, h.pressure_a[i], h.pressure_b[i], h.supply_pressure[i],
                h.supply_flow[i]))

    return [gait(), states()] + ([setpoints(), cylinders(), hydraulics()] if high_rate else [])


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
