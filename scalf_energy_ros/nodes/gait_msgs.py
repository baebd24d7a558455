"""GaitParameters <-> GaitSegment (shared by the publisher, the simulator and the monitor)."""
from __future__ import annotations

from scalf_energy_msgs.msg import GaitParameters

from ..monitor.schedule import GaitSegment, segment_from_message
from .stamps import to_stamp


def segment_to_msg(seg: GaitSegment, stamp_t: float, frame_id: str = "base_link", *,
                   robot) -> GaitParameters:
    """The message announcing a gait segment (cycle_start = its begin; ``velocity`` the
    support model's law for ``robot``)."""
    msg = GaitParameters()
    msg.header.stamp = to_stamp(stamp_t)
    msg.header.frame_id = frame_id
    g = seg.gait
    msg.step_length = float(g.step_length)
    msg.gait_cycle = float(g.gait_cycle)
    msg.step_height = float(g.step_height)
    msg.standing_height = float(g.standing_height)
    msg.duty_cycle = float(g.duty_cycle)
    msg.velocity = seg.velocity(robot)
    msg.support_model = seg.support_model
    msg.cycle_start = to_stamp(seg.begin)
    msg.blend_duration = float(seg.blend_duration)
    return msg


def msg_to_segment(msg: GaitParameters, robot=None, *, supply: bool = False) -> GaitSegment:
    """The gait segment a message announces; with ``robot`` it must be feasible for it
    (raises a ModelError, with the reason, on an invalid or infeasible gait; ``supply``: judged
    with the pump's side, as the monitor predicts it)."""
    return segment_from_message(msg, robot, supply=supply)
