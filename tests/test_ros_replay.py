"""A recorded bag replayed with its recorded QoS reaches a running monitor as it was recorded:
the transient-local gait reaches a monitor that starts after it was published (a reliable,
volatile replay - what `ros2 bag play` falls back to without offered_qos_profiles - never
delivers it), and the monitor's energy equals `analyze` of the same bag."""
import time

import pytest

pytest.importorskip("rclpy")

from rosbags.interfaces import QosDurability, QosReliability  # noqa: E402
from rosbags.rosbag2 import Reader  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from scalf_energy_msgs.msg import EnergyEstimate  # noqa: E402

import numpy as np  # noqa: E402

from bag_helpers import make_bag  # noqa: E402
from scalf_energy_ros.model.sensing.sensors import process_batch  # noqa: E402
from scalf_energy_ros.model.sensing.rules import SensorPathConfig  # noqa: E402
from ros_harness import NodeProcess  # noqa: E402
from scalf_energy_ros.analysis.analyze import analyze_bag  # noqa: E402
from scalf_energy_ros.nodes.msg_types import ros_type  # noqa: E402

pytestmark = pytest.mark.ros


def recorded_qos(connection) -> QoSProfile:
    """The rclpy QoS that offers what the bag says the publisher offered (rosbags parses it)."""
    q = connection.ext.offered_qos_profiles[0]
    return QoSProfile(
        depth=max(1, q.depth) if q.depth else 10,
        reliability=ReliabilityPolicy.BEST_EFFORT if q.reliability == QosReliability.BEST_EFFORT
        else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL
        if q.durability == QosDurability.TRANSIENT_LOCAL else DurabilityPolicy.VOLATILE)


def test_replay_with_recorded_qos_gives_the_analysed_energy(tmp_path, robot, gait, domain,
                                                            probe):
    bag = tmp_path / "walk"
    t, length, force = make_bag(bag, robot, gait, "mcap", seconds=3.0)
    offline = analyze_bag(bag, robot).summary
    energy = probe.collect(EnergyEstimate, "scalf/energy")
    with Reader(bag) as reader:
        pubs = {c.topic: probe.node.create_publisher(ros_type(c.msgtype), c.topic,
                                                     recorded_qos(c))
                for c in reader.connections}
        messages = [(c.topic, t, bytes(data)) for c, t, data in reader.messages()]
    gait_msgs = [m for m in messages if m[0] == "/scalf/gait_parameters"]
    for topic, _, data in gait_msgs:                 # published before the monitor exists
        pubs[topic].publish(data)
    with NodeProcess("energy_monitor", domain, {"publish_rate": 20.0}) as mon:
        cyl = pubs["/scalf/cylinder_states"]
        probe.wait_for(lambda: cyl.get_subscription_count() > 0 and energy, 60,
                       "the monitor", [mon])
        probe.wait_for(lambda: energy[-1][1].predicted_energy_cost > 0, 20,
                       "the latched gait to reach the late monitor", [mon])
        start, t0 = time.monotonic(), messages[0][1]
        for topic, stamp, data in messages:          # paced by the log times
            if topic == "/scalf/gait_parameters":
                continue
            pubs[topic].publish(data)
            probe.executor.spin_once(timeout_sec=0)
            delay = start + (stamp - t0) * 1e-9 - time.monotonic()
            if delay > 0:
                time.sleep(delay)
        n = offline["samples_used"]
        probe.wait_for(lambda: energy[-1][1].samples_used >= n, 30,
                       f"the monitor to take all {n} samples", [mon])
        probe.spin_for(0.3)
    live = energy[-1][1]
    assert live.samples_used == n and live.samples_rejected == 0
    # the live estimate holds up to its last integrated sample (its header stamp): the
    # offline energy at that sample, by the same sensor path
    batch = process_batch(robot, t, length, force)
    cum = np.cumsum(batch.energy_steps.sum((1, 2)))
    stamp = live.header.stamp.sec + 1e-9 * live.header.stamp.nanosec
    i = int(np.searchsorted(batch.estimate.t, stamp + 1e-5)) - 1   # float64 at 1.7e9 s: 2.4e-7
    assert batch.energy == pytest.approx(offline["energy_j"], rel=1e-12)
    # the live path emits a row once the k samples after it arrived (the derivative's window)
    assert i >= n - 2 - SensorPathConfig().derivative_half_window
    assert live.energy == pytest.approx(cum[i], rel=1e-9)
    assert live.cycles_completed == offline["whole_cycles"]
    assert live.distance_source == "odometry"


def test_a_volatile_replay_of_the_gait_never_reaches_a_late_monitor(tmp_path, robot, gait,
                                                                    domain, probe):
    """What `ros2 bag play` does without offered_qos_profiles (reliable, volatile): the gait
    published before the monitor started is lost to it."""
    bag = tmp_path / "walk"
    make_bag(bag, robot, gait, "mcap", seconds=0.5)
    energy = probe.collect(EnergyEstimate, "scalf/energy")
    with Reader(bag) as reader:
        conn = next(c for c in reader.connections if c.topic == "/scalf/gait_parameters")
        data = next(bytes(d) for c, _, d in reader.messages(connections=[conn]))
    volatile = QoSProfile(depth=10)                   # reliable, volatile
    pub = probe.node.create_publisher(ros_type(conn.msgtype), conn.topic, volatile)
    pub.publish(data)
    with NodeProcess("energy_monitor", domain, {"publish_rate": 20.0}) as mon:
        probe.wait_for(lambda: len(energy) > 20, 60, "the monitor", [mon])
        probe.spin_for(1.0)
    assert all(m.predicted_energy_cost == 0.0 for _, m in energy)
