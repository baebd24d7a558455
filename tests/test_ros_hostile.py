"""A hostile publisher against the real nodes over DDS (issue cases 1-5): a stamp from the
future, a sensor clock that jumps back, forces of 1e308, endless and unknown names, a huge
message, absurd gaits. Each waits for a condition with a timeout and tolerates lost samples
(sensor-data QoS is best effort)."""
import math
import time

import numpy as np
import pytest

pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from rcl_interfaces.msg import Parameter as ParameterMsg  # noqa: E402
from rcl_interfaces.msg import ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from scalf_energy_msgs.msg import CylinderState, EnergyEstimate, GaitParameters  # noqa: E402

from ros_harness import NodeProcess  # noqa: E402
from scalf_energy_ros.monitor.schedule import GaitSegment  # noqa: E402
from scalf_energy_ros.model.prediction.energy import predict_energy  # noqa: E402
from scalf_energy_ros.model.sensing.sensors import simulate_sensors  # noqa: E402
from scalf_energy_ros.nodes.qos import qos_for  # noqa: E402
from scalf_energy_ros.nodes.stamps import to_stamp  # noqa: E402
from scalf_energy_ros.nodes.gait_msgs import msg_to_segment, segment_to_msg  # noqa: E402

pytestmark = pytest.mark.ros


def _values(diags, name):
    """The latest key/values of the /diagnostics status ``name``."""
    for _, arr in reversed(diags):
        for s in arr.status:
            if s.name.endswith(name):
                return {kv.key: kv.value for kv in s.values}, s
    return {}, None


def _jump(message: str) -> float:
    """The jump of 'sensor clock jumped by -49.973 s; ...' (NaN for other messages)."""
    head = "sensor clock jumped by "
    return float(message[len(head):].split()[0]) if message.startswith(head) else math.nan


def test_hostile_sensor_stream(robot, gait, domain, probe):
    t = np.arange(0.0, 20.0, 0.002)
    length, force, _ = simulate_sensors(robot, gait, t)
    names = list(robot.actuator_names)
    energy = probe.collect(EnergyEstimate, "scalf/energy")
    diags = probe.collect(DiagnosticArray, "/diagnostics")
    pub = probe.node.create_publisher(CylinderState, "scalf/cylinder_states", qos_for("scalf/cylinder_states"))
    gait_pub = probe.node.create_publisher(GaitParameters, "scalf/gait_parameters", qos_for("scalf/gait_parameters"))
    start = time.time()
    gait_pub.publish(segment_to_msg(GaitSegment(gait, "paper", start, 0.0), start, robot=robot))
    i = [0]

    def send(n, shift=0.0, names_=None, fc=None, raw=None):
        for _ in range(n):
            k = i[0] % t.size
            i[0] += 1
            if raw is not None:
                pub.publish(raw)
                continue
            m = CylinderState()
            m.header.stamp = to_stamp(time.time() + shift)
            m.name = names_ or names
            m.length = length[k].ravel().tolist() + [0.3] * (len(m.name) - len(names))
            m.force = (fc or force[k].ravel().tolist()) + [0.0] * (len(m.name) - len(names))
            pub.publish(m)
            time.sleep(0.002)
            probe.executor.spin_once(timeout_sec=0)

    def used():
        return energy[-1][1].samples_used if energy else 0

    with NodeProcess("energy_monitor", domain, {"publish_rate": 20.0,
                                                "diagnostics_rate": 5.0}) as mon:
        probe.wait_for(lambda: pub.get_subscription_count() > 0 and energy, 60,
                       "the monitor", [mon])
        send(100)
        probe.wait_for(lambda: used() > 50, 20, "samples integrated", [mon])
        # 1. one sample stamped 2038-01-19 (a bit flip, a clock before time sync)
        m = CylinderState()
        m.header.stamp.sec = 2 ** 31 - 1
        m.name, m.length, m.force = names, length[0].ravel().tolist(), force[0].ravel().tolist()
        for _ in range(3):
            pub.publish(m)
        before = used()
        send(100)
        probe.wait_for(lambda: used() > before + 50, 20,
                       "samples integrated after the future stamp", [mon])
        probe.wait_for(lambda: "stamp in the future" in _values(diags, "rejected samples")[0],
                       20, "the future stamp counted", [mon])
        # 1b. the sensor clock steps back by 50 s and stays there
        before = used()
        send(150, shift=-50.0)
        probe.wait_for(lambda: used() > before + 100, 20, "integration on the new time base",
                       [mon])
        probe.wait_for(lambda: any(s.name.endswith("sensor clock") and
                                   s.level == DiagnosticStatus.WARN and
                                   abs(_jump(s.message) + 50.0) < 1.0
                                   for _, d in diags for s in d.status),
                       20, "a WARN about the clock jump of about -50 s", [mon])
        # 2. forces of 1e308 with in-range lengths
        e_before = energy[-1][1].energy
        send(20, shift=-50.0, fc=[1e308] * len(names))
        # 3./4. endless names, unknown names, a huge message
        send(40, shift=-50.0, names_=names + [f"junk{j}_{'x' * 30}" for j in range(5000)])  # 280 kB
        send(40, shift=-50.0, names_=names + [f"n{j}" for j in range(100)])       # 108 names
        for j in range(40):
            send(1, shift=-50.0, names_=names + [f"u{j}_{k}" for k in range(20)])
        send(3, raw=b"\x00\x01\x00\x00" + b"\x00" * 280_000)
        before = used()
        send(100, shift=-50.0)
        probe.wait_for(lambda: used() > before + 50, 30, "samples after the hostile ones", [mon])
        probe.wait_for(lambda: {"cylinder force out of range", "too many names",
                                "message too large"} <= set(_values(diags, "rejected samples")[0]),
                       20, "every rejection reason on /diagnostics", [mon])
        assert mon.proc.poll() is None
    last = energy[-1][1]
    assert math.isfinite(last.energy) and last.energy > e_before        # never reset to 0
    assert all(b[1].energy >= a[1].energy for a, b in zip(energy, energy[1:]))
    rej, _ = _values(diags, "rejected samples")
    unknown = rej.get("unknown actuator names (ignored)", "")
    assert 0 < len(unknown) < 4000 and "more not remembered" in unknown
    sizes = [sum(len(kv.value) for s in d.status for kv in s.values) for _, d in diags]
    assert max(sizes) < 8000                                # /diagnostics stays small


def test_infeasible_published_gait_refused(robot, gait, domain, probe):
    """A GaitParameters inside every range but infeasible (T = 0.1 s at beta = 0.99: a swing of
    1 ms) is refused with its reason by the monitor and the simulator; they keep the last
    feasible gait. (T = 1e-9 s, 4e21 J, is refused earlier: outside the rule table's range.)"""
    energy = probe.collect(EnergyEstimate, "scalf/energy")
    gait_pub = probe.node.create_publisher(GaitParameters, "scalf/gait_parameters", qos_for("scalf/gait_parameters"))
    now = time.time()
    gait_pub.publish(segment_to_msg(GaitSegment(gait, "paper", now, 0.0), now, robot=robot))
    with NodeProcess("scalf_sim", domain) as sim, \
            NodeProcess("energy_monitor", domain, {"publish_rate": 20.0}) as mon:
        probe.wait_for(lambda: energy and energy[-1][1].samples_used > 500
                       and energy[-1][1].predicted_energy_cost > 0, 60,
                       "the monitor to integrate the sim with the feasible gait", [sim, mon])
        bad = segment_to_msg(GaitSegment(gait, "paper", time.time() + 0.1, 0.0), time.time(),
                             robot=robot)
        bad.gait_cycle, bad.duty_cycle = 0.1, 0.99
        gait_pub.publish(bad)
        probe.wait_for(lambda: "ignoring invalid" in mon.output() and
                       "ignoring invalid" in sim.output(), 20, "both nodes to refuse it",
                       [sim, mon])
        n = energy[-1][1].samples_used
        probe.wait_for(lambda: energy[-1][1].samples_used > n + 500, 20, "more samples",
                       [sim, mon])
    expected = float(predict_energy(robot, gait).energy_cost)
    assert energy[-1][1].predicted_energy_cost == pytest.approx(expected)
    assert "swing" in mon.output() and "swing" in sim.output()


def _set(probe, node, name, value):
    cli = probe.node.create_client(SetParameters, f"/{node}/set_parameters")
    assert cli.wait_for_service(timeout_sec=30)
    req = SetParameters.Request()
    kind = ParameterType.PARAMETER_DOUBLE if isinstance(value, float) else \
        ParameterType.PARAMETER_BOOL
    pv = ParameterValue(type=kind)
    if isinstance(value, float):
        pv.double_value = value
    else:
        pv.bool_value = value
    req.parameters = [ParameterMsg(name=name, value=pv)]
    fut = cli.call_async(req)
    probe.wait_for(fut.done, 30, f"set {name}")
    return fut.result().results[0]


def test_publisher_limits(robot, domain, probe):
    from geometry_msgs.msg import Twist
    with NodeProcess("trajectory_publisher", domain,
                     {"publish_rate": 100.0, "enable_cmd_vel": True, "duty_cycle": 0.4,
                      "support_model": "physical"}) as pub:
        gaits = probe.collect(GaitParameters, "scalf/gait_parameters", qos_for("scalf/gait_parameters"))
        cmd = probe.node.create_publisher(Twist, "cmd_vel", 10)
        probe.wait_for(lambda: gaits and cmd.get_subscription_count() > 0, 60, "the publisher",
                       [pub])
        res = _set(probe, "trajectory_publisher", "gait_cycle", 0.1)
        assert not res.successful and "swing" in res.reason        # 0.06 s < 0.1 s
        res = _set(probe, "trajectory_publisher", "duty_cycle", 0.99)
        assert not res.successful and "swing" in res.reason
        msg = Twist()
        msg.linear.x = 1.0
        n = len(gaits)
        for _ in range(50):                 # a burst of commands: one gait change, O(1) each
            cmd.publish(msg)
        probe.wait_for(lambda: len(gaits) > n, 20, "the gait change from /cmd_vel", [pub])
        seg = msg_to_segment(gaits[-1][1])
        # physical support: v = S / (beta T), so 1 m/s at beta 0.4, T 0.5 is S = 0.2 m
        assert seg.gait.step_length == pytest.approx(0.2)
        assert seg.velocity(robot) == pytest.approx(1.0)
        probe.spin_for(0.5)
        assert len(gaits) == n + 1          # the repeated command changed nothing more
