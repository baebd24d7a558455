"""scalf_sim: a simulated SCalf whose sensors report what the model says (the demo's robot).

Follows the active gait on scalf/gait_parameters (the same schedule, blends included, as the
trajectory publisher) and publishes at ``rate`` what SCalf's cylinder sensors would read:
lengths by Eq. 36 from the joint angles and forces = model torque / moment arm (Eq. 44), with
optional Gaussian noise and dropped samples; and the body's forward travel on scalf/odom.
"""
from __future__ import annotations

import math

import numpy as np
from nav_msgs.msg import Odometry
from scalf_energy_msgs.msg import CylinderState, GaitParameters

from .. import topics
from ..errors import ScalfError
from ..monitor.schedule import GaitSchedule
from .parameters import SCALF_SIM
from ..model.sensing.sensors import add_sensor_noise
from .base import ScalfNode
from .process import spin_nodes
from .stamps import now_sec, to_stamp
from .gait_msgs import msg_to_segment

# when the timer runs late, the samples due are published at once, up to this much of the
# sensor's time (beyond it, the sim skips ahead: a gap). In seconds, not samples: 100 samples
# were 0.2 s at 500 Hz but 25 ms at 4 kHz, which a busy machine's stall exceeds
MAX_BURST_S = 0.2


class ScalfSim(ScalfNode):
    """Simulated cylinder sensors and odometry."""

    NODE_NAME = "scalf_sim"
    SCHEMA = SCALF_SIM

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        values = self.values
        seed = int(values["seed"])
        self.rng = np.random.default_rng(seed if seed else None)
        self.schedule: GaitSchedule | None = None
        self._base_frame, self._odom_frame = values["base_frame"], values["odom_frame"]
        self.pub_cyl = self.publisher(CylinderState, topics.CYLINDER_STATES)
        self.pub_odom = self.publisher(Odometry, topics.ODOM)
        self.subscribe(GaitParameters, topics.GAIT_PARAMETERS, self._on_gait)
        self._tick_timer = None
        self._odom_timer = None
        self._start_sensor(float(values["rate"]))
        self._start_odometry(float(values["odom_rate"]))
        self.names = list(self.robot.actuator_names)

    def _start_sensor(self, rate: float) -> None:
        """(Re)start the sensor timer at ``rate``; sample times restart on a new grid."""
        if self._tick_timer is not None:
            self.destroy_timer(self._tick_timer)
        self.rate = rate
        self._origin = now_sec(self)
        self._next_tick = None
        self._block = None
        self._tick_timer = self.create_timer(1.0 / rate, self._tick)

    def _start_odometry(self, rate: float) -> None:
        if self._odom_timer is not None:
            self.destroy_timer(self._odom_timer)
        self._odom_timer = self.create_timer(1.0 / rate, self._odom)

    def apply_parameters(self, params) -> None:
        for p in params:
            if p.name == "rate":
                self._start_sensor(float(p.value))
            elif p.name == "odom_rate":
                self._start_odometry(float(p.value))

    def _on_gait(self, msg: GaitParameters) -> None:
        try:
            seg = msg_to_segment(msg, self.robot)
        except ScalfError as exc:
            self.get_logger().error(f"ignoring invalid gait: {exc}")
            return
        if self.schedule is None:
            self.schedule = GaitSchedule.of_segment(self.robot, seg)   # its start ramp too
        else:
            self.schedule.add(seg)
        self._block = None

    def _tick(self) -> None:
        if self.schedule is None:
            return
        now = now_sec(self)
        k_now = int(math.floor((now - self._origin) * self.rate))
        if self._next_tick is None or k_now - self._next_tick > MAX_BURST_S * self.rate:
            if self._next_tick is not None:     # a stalled timer: never silently
                late = k_now - self._next_tick
                self.get_logger().warn(f"timer {late / self.rate:.3f} s late: skipped {late} "
                                       "sensor samples (a gap on scalf/cylinder_states)",
                                       throttle_duration_sec=2.0)
            self._next_tick = k_now
        while self._next_tick <= k_now:
            self._publish(self._next_tick)
            self._next_tick += 1

    def _publish(self, k: int) -> None:
        block = max(1, int(self.rate / 20))
        if self._block is None or not (self._block[0] <= k < self._block[0] + block):
            ticks = np.arange(k, k + block)
            state = self.schedule.state_at(self._origin + ticks / self.rate)
            self._block = (k, state.cylinder_length, state.cylinder_force)
        start, lengths, forces = self._block
        if self.get_parameter("drop_rate").value > 0 and \
                self.rng.random() < self.get_parameter("drop_rate").value:
            return
        length = lengths[k - start].ravel()
        force = forces[k - start].ravel()
        length, force = add_sensor_noise(self.rng, length, force,
                                         float(self.get_parameter("length_noise").value),
                                         float(self.get_parameter("force_noise").value))
        msg = CylinderState()
        msg.header.stamp = to_stamp(self._origin + k / self.rate)
        msg.header.frame_id = self._base_frame
        msg.name = self.names
        msg.length = length.tolist()
        msg.force = force.tolist()
        self.pub_cyl.publish(msg)

    def _odom(self) -> None:
        if self.schedule is None:
            return
        t = now_sec(self)
        msg = Odometry()
        msg.header.stamp = to_stamp(t)
        msg.header.frame_id = self._odom_frame
        msg.child_frame_id = self._base_frame
        msg.pose.pose.position.x = float(self.schedule.travel(t))
        msg.pose.pose.orientation.w = 1.0
        msg.twist.twist.linear.x = self.schedule.velocity(self.schedule.segment_at(t))
        self.pub_odom.publish(msg)


def main(args=None) -> int:
    """``ros2 run scalf_energy_ros scalf_sim``."""
    return spin_nodes([ScalfSim], args=args, events=True)


if __name__ == "__main__":
    raise SystemExit(main())
