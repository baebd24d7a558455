"""The package's topics: one table of name, type and QoS that the nodes, the recorder, the bag
writer and the analyser all read (:data:`TABLE`).

Names are relative (REP-135 style: a namespace moves a whole robot): ``-r __ns:=/robot1`` (or a
launch namespace) turns ``scalf/energy`` into ``/robot1/scalf/energy``; ``/diagnostics`` stays
global, where the diagnostics aggregator and rqt_robot_monitor look (each status is named after
its node's fully qualified name instead).

QoS (REP-2003 conventions): sensor streams best effort with a deep queue; setpoints, estimates
and diagnostics reliable and volatile; configuration (the gait in force, the optimiser's state,
the robot description) reliable and transient local, so late joiners get it. Pure Python: the
nodes turn a :class:`Profile` into rclpy's ``QoSProfile`` (``nodes/qos.py``), the bag writer
into rosbag2's ``offered_qos_profiles`` (``bag/qos.py``).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Optional

CYLINDER_STATES = "scalf/cylinder_states"
HYDRAULIC_STATE = "scalf/hydraulic_state"
ODOM = "scalf/odom"
GAIT_PARAMETERS = "scalf/gait_parameters"
ENERGY = "scalf/energy"
OPTIMIZER_STATE = "scalf/optimizer_state"
FOOT_TRAJECTORY = "scalf/foot_trajectory"
JOINT_SETPOINTS = "scalf/joint_setpoints"
JOINT_COMMANDS = "scalf/joint_commands"
FOOT_CONTACTS = "scalf/foot_contacts"
JOINT_STATES = "joint_states"
CMD_VEL = "cmd_vel"
DIAGNOSTICS = "/diagnostics"
CLOCK = "/clock"                       # simulation time (rosgraph_msgs/Clock): one per graph
TF = "/tf"
ROBOT_DESCRIPTION = "robot_description"

RECORDED = (CYLINDER_STATES, HYDRAULIC_STATE, JOINT_SETPOINTS, FOOT_TRAJECTORY, JOINT_COMMANDS, GAIT_PARAMETERS,
            ODOM, ENERGY, DIAGNOSTICS, JOINT_STATES, FOOT_CONTACTS, CLOCK)


@dataclass(frozen=True)
class Profile:
    """The QoS of one topic's publishers, in rosbag2's lower-case words."""

    reliability: str = "reliable"        # reliable | best_effort
    durability: str = "volatile"         # volatile | transient_local
    history: str = "keep_last"           # keep_last | keep_all
    depth: int = 10
    liveliness: str = "automatic"


SENSOR = Profile(reliability="best_effort", depth=200)    # high-rate streams, bursts queued
COMMAND = Profile(depth=20)                               # setpoints, estimates, diagnostics
LATCHED = Profile(durability="transient_local", depth=1)  # configuration: late joiners get it
CLOCK_PROFILE = Profile(depth=1)                          # one /clock a tick, every tick


@dataclass(frozen=True)
class Topic:
    """One topic of the package: relative name, ROS 2 type and the QoS its publishers offer."""

    name: str
    type: str
    qos: Profile


TABLE: Dict[str, Topic] = {t.name: t for t in (
    Topic(CYLINDER_STATES, "scalf_energy_msgs/msg/CylinderState", SENSOR),
    Topic(HYDRAULIC_STATE, "scalf_energy_msgs/msg/HydraulicState", SENSOR),
    Topic(ODOM, "nav_msgs/msg/Odometry", SENSOR),
    Topic(JOINT_STATES, "sensor_msgs/msg/JointState", SENSOR),
    Topic(FOOT_CONTACTS, "scalf_energy_msgs/msg/FootContacts", SENSOR),
    Topic(JOINT_SETPOINTS, "sensor_msgs/msg/JointState", COMMAND),
    Topic(FOOT_TRAJECTORY, "scalf_energy_msgs/msg/FootTrajectory", COMMAND),
    Topic(JOINT_COMMANDS, "std_msgs/msg/Float64MultiArray", COMMAND),
    Topic(ENERGY, "scalf_energy_msgs/msg/EnergyEstimate", COMMAND),
    Topic(DIAGNOSTICS, "diagnostic_msgs/msg/DiagnosticArray", COMMAND),
    Topic(CMD_VEL, "geometry_msgs/msg/Twist", Profile(depth=10)),
    Topic(GAIT_PARAMETERS, "scalf_energy_msgs/msg/GaitParameters", LATCHED),
    Topic(OPTIMIZER_STATE, "scalf_energy_msgs/msg/OptimizerState", LATCHED),
    Topic(ROBOT_DESCRIPTION, "std_msgs/msg/String", LATCHED),
    Topic(CLOCK, "rosgraph_msgs/msg/Clock", CLOCK_PROFILE),
    Topic(TF, "tf2_msgs/msg/TFMessage", Profile(depth=100)),
)}
_BY_LAST_PART = {n.rsplit("/", 1)[-1]: t for n, t in TABLE.items()}


def topic_of(name: str) -> Optional[Topic]:
    """The table's entry for ``name``: relative, absolute or in any namespace (matched by its
    last part: ``/robot1/scalf/odom`` is ``scalf/odom``); None for a topic not the package's."""
    return TABLE.get(name) or _BY_LAST_PART.get(name.rstrip("/").rsplit("/", 1)[-1])


def qos_of(name: str) -> Profile:
    """The QoS the package's publishers offer on ``name`` (:data:`COMMAND` for other topics)."""
    entry = topic_of(name)
    return entry.qos if entry is not None else COMMAND


def in_namespace(name: str, namespace: str) -> str:
    """``name`` resolved in ``namespace`` (absolute names stay as they are)."""
    if name.startswith("/"):
        return name
    return "/" + "/".join(p for p in (namespace.strip("/"), name) if p)


def namespace_of(topic: str, relative: str = CYLINDER_STATES) -> Optional[str]:
    """The namespace in which ``relative`` resolves to ``topic`` ("/" for the root), or None
    when ``topic`` is not that name in any namespace."""
    suffix = "/" + relative
    if not topic.endswith(suffix):
        return None
    return topic[:-len(suffix)] or "/"


def diagnostic_in_namespace(status_name: str, namespace: str) -> bool:
    """Whether a /diagnostics status (named ``<node's full name>: ...`` by the package's nodes)
    comes from a node in ``namespace``: /diagnostics is shared by every robot on the bus."""
    node = status_name.split(":", 1)[0]
    return (node.rsplit("/", 1)[0] if "/" in node else "") == namespace.strip("/")
