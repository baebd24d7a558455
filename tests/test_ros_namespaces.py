"""Namespaces move a whole robot: two SCalfs (publisher, simulator, monitor each) under
/robot1 and /robot2 on one domain; each monitor sees only its own robot's sensors and gait."""
import pytest

pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from scalf_energy_msgs.msg import EnergyEstimate  # noqa: E402

from ros_harness import NodeProcess  # noqa: E402
from scalf_energy_ros.model.prediction.energy import predict_energy  # noqa: E402

pytestmark = pytest.mark.ros


def test_two_namespaced_robots_do_not_mix(robot, gait, support, domain, probe):
    robots = {"/robot1": {"duty_cycle": 0.4, "rate": 500.0},
              "/robot2": {"duty_cycle": 0.6, "rate": 200.0}}
    energy = {ns: probe.collect(EnergyEstimate, f"{ns}/scalf/energy") for ns in robots}
    root = probe.collect(EnergyEstimate, "/scalf/energy")
    diags = probe.collect(DiagnosticArray, "/diagnostics")
    procs = []
    try:
        for ns, cfg in robots.items():
            procs.append(NodeProcess("trajectory_publisher", domain,
                                     {"duty_cycle": cfg["duty_cycle"]}, namespace=ns))
            procs.append(NodeProcess("scalf_sim", domain, {"rate": cfg["rate"]}, namespace=ns))
            procs.append(NodeProcess("energy_monitor", domain, {"publish_rate": 10.0},
                                     namespace=ns))
        probe.wait_for(lambda: all(e and e[-1][1].cycles_completed >= 2
                                   for e in energy.values()), 90,
                       "both monitors to see two whole cycles", procs)
        # the sample rates over 2 s of each robot's own time (the estimates' stamps: the time
        # of the last sample integrated), not of this process's receive times, which a busy
        # machine stretches or bunches
        first = {ns: (_stamp(e[-1][1]), e[-1][1].samples_used) for ns, e in energy.items()}
        probe.wait_for(lambda: all(_stamp(e[-1][1]) > first[ns][0] + 2.0
                                   for ns, e in energy.items()), 60,
                       "2 s more of both robots' samples", procs)
    finally:
        for p in procs:
            p.stop()
    for ns, cfg in robots.items():
        last = energy[ns][-1]
        rate = (last[1].samples_used - first[ns][1]) / (_stamp(last[1]) - first[ns][0])
        assert rate == pytest.approx(cfg["rate"], rel=0.3), (ns, rate)   # only its own sim
        expected = float(predict_energy(robot, gait.replace(duty_cycle=cfg["duty_cycle"]),
                                        support).energy_cost)
        assert last[1].predicted_energy_cost == pytest.approx(expected), ns   # its own gait
    assert not root                          # nothing on the root namespace's topic
    names = {s.name for _, d in diags for s in d.status}
    assert {"robot1/energy_monitor: cylinder sensors",
            "robot2/energy_monitor: cylinder sensors"} <= names


def _stamp(m) -> float:
    return m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
