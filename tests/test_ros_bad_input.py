"""energy_monitor over real DDS fed bad CylinderState messages (and bytes that are none): it
rejects, counts, reports, never crashes and never publishes NaN."""
import math

import numpy as np
import pytest

pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from scalf_energy_msgs.msg import CylinderState, EnergyEstimate, GaitParameters  # noqa: E402

from ros_harness import NodeProcess  # noqa: E402
from scalf_energy_ros.monitor.schedule import GaitSegment  # noqa: E402
from scalf_energy_ros.model.sensing.sensors import simulate_sensors  # noqa: E402
from scalf_energy_ros.nodes.qos import qos_for  # noqa: E402
from scalf_energy_ros.nodes.stamps import to_stamp  # noqa: E402
from scalf_energy_ros.nodes.gait_msgs import segment_to_msg  # noqa: E402

pytestmark = pytest.mark.ros


def test_bad_inputs_over_dds(robot, gait, domain, probe):
    t = np.arange(0.0, 4.0, 0.002) + 1000.0
    length, force, _ = simulate_sensors(robot, gait, t - 1000.0)
    names = list(robot.actuator_names)
    msgs, expected_rejects = [], {}

    def add(i, n=None, ln=None, fc=None, stamp=None, reason=None):
        m = CylinderState()
        m.header.stamp = to_stamp(t[i] if stamp is None else stamp)
        m.name = list(n if n is not None else names)
        m.length = [float(v) for v in (ln if ln is not None else length[i].ravel())]
        m.force = [float(v) for v in (fc if fc is not None else force[i].ravel())]
        msgs.append(m)
        if reason:
            expected_rejects[reason] = expected_rejects.get(reason, 0) + 1

    gap = (t > 1002.0) & (t < 1002.5)
    for i in range(len(t)):
        if gap[i]:
            continue
        add(i)
        L, F = list(length[i].ravel()), list(force[i].ravel())
        if i == 300:
            add(i, ln=[math.nan] + L[1:], stamp=t[i] + 1e-4, reason="non-finite value")
            add(i, fc=[math.inf] + F[1:], stamp=t[i] + 2e-4, reason="non-finite value")
        if i == 320:
            add(i, ln=[0.9] + L[1:], stamp=t[i] + 1e-4, reason="cylinder length out of range")
            add(i, ln=L[:-1], stamp=t[i] + 2e-4, reason="arrays of different sizes")
        if i == 340:
            add(i, n=names[:-1], ln=L[:-1], fc=F[:-1], stamp=t[i] + 1e-4, reason="missing actuator")
            add(i, n=names[:-1] + names[:1], stamp=t[i] + 2e-4, reason="duplicate actuator name")
            perm = list(reversed(range(len(names))))     # reordered: accepted
            add(i, n=[names[j] for j in perm], ln=[L[j] for j in perm], fc=[F[j] for j in perm],
                stamp=t[i] + 3e-4)
        if i == 360:
            add(i, reason="time stamp not increasing")                 # duplicate stamp
            add(i, stamp=t[i] - 0.1, reason="time stamp not increasing")  # backwards
        if i == 380:    # bytes that are no CylinderState (published serialized, as they are)
            msgs.append(b"\x00\x01\x00\x00" + b"\xff" * 24)
            expected_rejects["undecodable message"] = 1
    energy = probe.collect(EnergyEstimate, "/scalf/energy")
    diags = probe.collect(DiagnosticArray, "/diagnostics")
    # the sensors' own QoS (best effort, as the monitor subscribes); the batches of 25 stay far
    # below the subscription's queue, and each batch is waited for before the next is sent
    pub = probe.node.create_publisher(CylinderState, "/scalf/cylinder_states", qos_for("/scalf/cylinder_states"))
    gait_pub = probe.node.create_publisher(GaitParameters, "/scalf/gait_parameters", qos_for("/scalf/gait_parameters"))
    gait_pub.publish(segment_to_msg(GaitSegment(gait, "paper", 1000.0, 0.0), 1000.0, robot=robot))
    with NodeProcess("energy_monitor", domain, {"publish_rate": 100.0, "max_gap": 0.1}) as mon:
        probe.wait_for(lambda: pub.get_subscription_count() > 0 and energy, 60,
                       "the monitor to subscribe", [mon])
        offset = _until_the_monitor_hears_us(probe, pub, energy, diags, names, expected_rejects,
                                             mon)
        counted = lambda: (energy[-1][1].samples_used  # noqa: E731
                           + energy[-1][1].samples_rejected - offset)
        for start in range(0, len(msgs), 25):
            for m in msgs[start:start + 25]:
                pub.publish(m)
            sent = min(start + 25, len(msgs))
            probe.wait_for(lambda: counted() >= sent, 30, f"the monitor to count {sent} samples",
                           [mon])
        probe.wait_for(lambda: any(s.name.endswith("rejected samples") and
                                   s.level == DiagnosticStatus.WARN
                                   for _, d in diags for s in d.status)
                       and _reasons(diags) == expected_rejects, 15,
                       "a rejected-samples diagnostic with every rejection", [mon])
        assert mon.proc.poll() is None, "the monitor crashed"
    last = energy[-1][1]
    assert last.samples_rejected == sum(expected_rejects.values())
    assert last.samples_used == len(msgs) + offset - sum(expected_rejects.values())
    assert last.gaps == 1
    for _, m in energy:
        for field in ("total_power", "energy", "energy_cost", "energy_cost_since_start",
                      "mean_power", "cost_of_transport", "distance"):
            assert math.isfinite(getattr(m, field)), field
        for field in ("leg_total_power", "joint_velocity", "actuator_power"):
            assert all(math.isfinite(v) for v in getattr(m, field)), field
    reasons = {kv.key: int(kv.value) for _, d in diags for s in d.status
               if s.name.endswith("rejected samples") for kv in s.values if kv.key != "total"
               and not kv.key.startswith("unknown")}
    assert reasons == expected_rejects
    # the gap was not integrated as one stretched step: energy matches the covered time
    power = last.energy / (4.0 - 0.5)
    assert last.mean_power == pytest.approx(power, rel=0.02)
    assert "rejected CylinderState" in mon.output()
    # the cylinder the message without it lacked is named, as a warning of its own
    silent = [s for _, d in diags for s in d.status if s.name.endswith("silent cylinders")]
    assert silent and silent[-1].level == DiagnosticStatus.WARN
    assert silent[-1].message.endswith(names[-1])
    assert {kv.key: kv.value for kv in silent[-1].values} == {"missing actuator samples": "1"}


def _reasons(diags) -> dict:
    """The monitor's latest rejection counts by reason (its rejected-samples diagnostic)."""
    for _, d in reversed(diags):
        for st in d.status:
            if st.name.endswith("rejected samples"):
                return {kv.key: int(kv.value) for kv in st.values if kv.key != "total"
                        and not kv.key.startswith("unknown")}
    return {}


def _until_the_monitor_hears_us(probe, pub, energy, diags, names, expected, mon) -> int:
    """Best effort from the first message: the monitor's reader may match this writer a moment
    after the writer sees the reader (discovery runs both ways), and what is sent in between is
    lost (one full run of five lost the first batch of 25 and timed out). Warm-up messages with
    a known defect (wrong array sizes) go until one is counted; then one sentinel with another
    (a length out of range): once the diagnostics count it, every warm-up that arrived was
    counted. Both go into ``expected``; returns how many messages were counted so."""
    def bad(length):
        m = CylinderState()
        m.header.stamp = to_stamp(999.0)
        m.name = list(names)
        m.length, m.force = length, [0.0] * len(names)
        return m
    warm = bad([0.3] * (len(names) - 1))
    probe.wait_for(lambda: pub.publish(warm) or (energy and energy[-1][1].samples_rejected > 0),
                   30, "a first message to reach the monitor", [mon])
    pub.publish(bad([0.9] + [0.3] * (len(names) - 1)))
    probe.wait_for(lambda: _reasons(diags).get("cylinder length out of range") == 1, 30,
                   "the sentinel to be counted", [mon])
    reasons = _reasons(diags)
    warmed = reasons.get("arrays of different sizes", 0)
    assert warmed >= 1 and sum(reasons.values()) == warmed + 1, reasons
    expected["arrays of different sizes"] = expected.get("arrays of different sizes", 0) + warmed
    expected["cylinder length out of range"] = expected.get("cylinder length out of range", 0) + 1
    return warmed + 1
