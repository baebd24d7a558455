"""The package's topic names, relative (REP-135 style: a namespace moves a whole robot).

``-r __ns:=/robot1`` (or a launch namespace) turns ``scalf/energy`` into
``/robot1/scalf/energy``; ``/diagnostics`` stays global, where the diagnostics aggregator and
rqt_robot_monitor look (each status is named after its node's fully qualified name instead).
"""
from __future__ import annotations

from typing import Optional

CYLINDER_STATES = "scalf/cylinder_states"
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

RECORDED = (CYLINDER_STATES, JOINT_SETPOINTS, FOOT_TRAJECTORY, JOINT_COMMANDS, GAIT_PARAMETERS,
            ODOM, ENERGY, DIAGNOSTICS, JOINT_STATES, FOOT_CONTACTS, CLOCK)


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
