"""scalf_physics_sim over real DDS: the twin walks on the publisher's setpoints, the monitor
measures it, and bad setpoints are rejected and counted while it keeps walking."""
import math

import pytest

pytest.importorskip("rclpy")
pytest.importorskip("mujoco")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from scalf_energy_msgs.msg import CylinderState, EnergyEstimate, FootContacts  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from ros_harness import NodeProcess  # noqa: E402
from scalf_energy_ros.nodes.qos import qos_for  # noqa: E402

pytestmark = pytest.mark.ros
SIM_TIME = {"use_sim_time": True}      # the twin is the clock (/clock)


def twin_status(diags):
    """The latest scalf_physics_sim status as a dict of its values (None before one came)."""
    for _, msg in reversed(diags):
        for s in msg.status:
            if s.name.endswith("scalf_physics_sim: setpoints"):
                return {"message": s.message, **{kv.key: kv.value for kv in s.values}}
    return None


def test_twin_walks_on_the_bus_and_the_monitor_measures_it(domain, probe):
    odom = probe.collect(Odometry, "/scalf/odom", qos_for("/scalf/odom"))
    cyl = probe.collect(CylinderState, "/scalf/cylinder_states", qos_for("/scalf/cylinder_states"))
    feet = probe.collect(FootContacts, "/scalf/foot_contacts", qos_for("/scalf/foot_contacts"))
    joints = probe.collect(JointState, "/joint_states", qos_for("/joint_states"))
    energy = probe.collect(EnergyEstimate, "/scalf/energy")
    diags = probe.collect(DiagnosticArray, "/diagnostics")
    from rosgraph_msgs.msg import Clock
    from rclpy.qos import QoSProfile
    clock = probe.collect(Clock, "/clock", QoSProfile(depth=100))
    with NodeProcess("energy_monitor", domain, SIM_TIME) as mon, \
            NodeProcess("scalf_physics_sim", domain) as sim, \
            NodeProcess("trajectory_publisher", domain, SIM_TIME) as pub:
        procs = [mon, sim, pub]
        probe.wait_for(lambda: odom and odom[-1][1].pose.pose.position.x > 2.0, 120,
                       "the twin to walk 2 m (scalf/odom)", procs)
        # the monitor's cost is over the last 4 whole cycles: past the start, walking
        probe.wait_for(lambda: energy and energy[-1][1].cycles_completed >= 8, 60,
                       "eight whole cycles in scalf/energy", procs)
    # stopped by SIGINT, the twin says how its run went (what benchmarks/physics.py reads)
    closing = [ln for ln in sim.output().splitlines() if ln.startswith("scalf_physics_sim: simulated")]
    assert closing, sim.output()[-2000:]
    simulated, wall = (float(w) for w in closing[-1].split()[2:6:3])
    assert 2.0 < simulated <= wall + 0.01 and "setpoints accepted" in closing[-1]
    last = odom[-1][1]
    # measured motion, not 2S/T: the trunk stands at about H0 + 0.15 m + the foot radius
    assert 0.65 < last.pose.pose.position.z < 0.85
    assert last.twist.twist.linear.x > 0.3
    stamps = [m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec for _, m in cyl]
    assert all(b > a for a, b in zip(stamps, stamps[1:]))            # the simulation clock
    steps = sorted(b - a for a, b in zip(stamps, stamps[1:]))
    assert abs(steps[len(steps) // 2] - 1_000_000) <= 1                # 1 kHz sensing, in ns
    # the twin is the clock: /clock at 100 Hz of its time, on the samples' own grid
    ticks = [m.clock.sec * 10 ** 9 + m.clock.nanosec for _, m in clock]
    assert len(ticks) > 100 and all(b > a for a, b in zip(ticks, ticks[1:]))
    assert sorted(b - a for a, b in zip(ticks, ticks[1:]))[len(ticks) // 2] == 10_000_000
    assert all((t - stamps[0]) % 1_000_000 == 0 for t in ticks)     # on the 1 ms sample grid
    assert list(cyl[-1][1].name) == [f"{leg}_{c}" for leg in ("rf", "lf", "rh", "lh")
                                     for c in ("roll_cylinder", "hip_cylinder", "knee_cylinder")]
    # the feet touch the ground in turns (a trot): some in contact, not all, in most samples
    touching = [sum(m.contact) for _, m in feet[len(feet) // 2:]]
    assert 1 <= sorted(touching)[len(touching) // 2] <= 3
    assert any(m.force[0].z > 100.0 for _, m in feet)
    j = joints[-1][1]
    assert len(j.position) == len(j.velocity) == len(j.effort) == 12      # three joints a leg
    m = energy[-1][1]
    assert m.distance_source == "odometry" and m.samples_used > 1000
    ratio = m.energy_cost / m.predicted_energy_cost
    print(f"twin on the bus: measured {m.energy_cost:.1f} J/m, predicted "
          f"{m.predicted_energy_cost:.1f} J/m, ratio {ratio:.3f}; {closing[-1]}; "
          f"last status {twin_status(diags)}; monitor gaps {m.gaps}")
    # a machine too busy to run the twin in real time makes it skip time (its trajectory jumps,
    # the energy is the machine's, not the model's): then the band is not the package's claim;
    # the twin must still say so, and have run in real time for most of the run
    lag = float(closing[-1].split("lag skipped ")[1].split()[0])
    assert lag < 0.25 * simulated, f"the twin could not run in real time: {closing[-1]}"
    if lag == 0.0:
        assert math.isfinite(ratio) and 0.6 < ratio < 1.8
    else:
        print(f"the twin skipped {lag:.3f} s (a busy machine): the energy band is not checked")


def test_bad_setpoints_are_rejected_counted_and_the_twin_keeps_walking(domain, probe):
    odom = probe.collect(Odometry, "/scalf/odom", qos_for("/scalf/odom"))
    diags = probe.collect(DiagnosticArray, "/diagnostics")
    bad = probe.node.create_publisher(JointState, "/scalf/joint_setpoints", qos_for("/scalf/joint_setpoints"))
    names = [f"{leg}_{j}" for leg in ("rf", "lf", "rh", "lh")
             for j in ("hip_roll", "hip_pitch", "knee_pitch")]

    def setpoint(position, name=names):
        msg = JointState()
        msg.header.stamp = probe.node.get_clock().now().to_msg()
        msg.name = list(name)
        msg.position = [float(v) for v in position]
        msg.velocity = [0.0] * len(position)
        msg.effort = [0.0] * len(position)
        return msg

    good = [0.0, -0.8, 1.6] * 4
    hostile = [setpoint([math.nan] + good[1:]),                      # not finite
               setpoint(good, names[:-1] + ["rf_ankle"]),            # unknown name
               setpoint([0.0, -0.8, 3.1] * 4),                       # outside the stroke
               setpoint(good[:-1], names[:-1])]                      # a joint missing
    with NodeProcess("scalf_physics_sim", domain) as sim, \
            NodeProcess("trajectory_publisher", domain, SIM_TIME) as pub:
        procs = [sim, pub]
        probe.wait_for(lambda: bad.get_subscription_count() > 0 and odom
                       and odom[-1][1].pose.pose.position.x > 0.5, 120,
                       "the twin to subscribe and walk", procs)
        x0 = odom[-1][1].pose.pose.position.x
        for _ in range(25):
            for msg in hostile:
                bad.publish(msg)
            probe.spin_for(0.02)

        def counted():
            s = twin_status(diags)
            return s is not None and int(s["rejected"]) >= 100
        probe.wait_for(counted, 60, "100 rejected setpoints in /diagnostics", procs)
        probe.wait_for(lambda: odom[-1][1].pose.pose.position.x > x0 + 1.0, 60,
                       "the twin to walk on for 1 m", procs)
    status = twin_status(diags)
    assert int(status["non-finite setpoint"]) == 25
    assert int(status["unknown joint name"]) == 25
    assert int(status["setpoint outside the joint range of the strokes"]) == 25
    assert int(status["missing joints"]) == 25
    assert int(status["accepted"]) > 100
    assert 0.65 < odom[-1][1].pose.pose.position.z < 0.85              # still standing


def test_a_fall_on_the_bus_is_counted_said_and_the_twin_stands_again(domain, probe):
    """Setpoints that fold every leg (inside the strokes) drop the free trunk below fall_height:
    the twin counts the fall on /diagnostics (the energy_optimizer fails a trial on it), sets
    itself on its feet again where it lay, and goes on; good setpoints then walk it."""
    diags = probe.collect(DiagnosticArray, "/diagnostics")
    odom = probe.collect(Odometry, "/scalf/odom", qos_for("/scalf/odom"))
    pub = probe.node.create_publisher(JointState, "/scalf/joint_setpoints",
                                      qos_for("/scalf/joint_setpoints"))
    names = [f"{leg}_{j}" for leg in ("rf", "lf", "rh", "lh")
             for j in ("hip_roll", "hip_pitch", "knee_pitch")]

    def send(position):
        msg = JointState()
        msg.header.stamp = probe.node.get_clock().now().to_msg()
        msg.name = names
        msg.position = [float(v) for v in position]
        msg.velocity = [0.0] * len(names)
        msg.effort = [0.0] * len(names)
        pub.publish(msg)

    stand, fold = [0.0, -0.6, 1.2] * 4, [0.0, -1.3, 2.4] * 4
    with NodeProcess("scalf_physics_sim", domain, {"physics.base": "free"}) as sim:
        probe.wait_for(lambda: pub.get_subscription_count() > 0, 60, "the twin to subscribe",
                       [sim])
        probe.wait_for(lambda: int((twin_status(diags) or {}).get("falls", 0)) >= 1, 60,
                       "the folded twin to fall", [sim], tick=lambda: send(fold))
        status = twin_status(diags)
        assert status["message"].startswith("fell ") and "time(s), last: trunk" in status["message"]
        z = lambda: odom[-1][1].pose.pose.position.z  # noqa: E731
        probe.wait_for(lambda: odom and z() > 0.6, 30, "the twin on its feet again", [sim],
                       tick=lambda: send(stand))
        assert sim.proc.poll() is None
    assert "set on its feet again (fall 1)" in sim.output()


@pytest.mark.slow
def test_the_twin_with_seals_publishes_what_calibrate_fits(domain, probe, tmp_path, robot):
    """With ``seals`` the live twin publishes scalf/hydraulic_state at every cylinder sample's
    stamp; the recorder records it by default, and `calibrate` on that bag finds the config's
    own seals and leakage (the twin's cylinders have them)."""
    import json
    import signal
    import subprocess
    import sys
    from scalf_energy_msgs.msg import HydraulicState
    from ros_harness import ros_env
    from scalf_energy_ros.cli.main import main
    hyd = probe.collect(HydraulicState, "/scalf/hydraulic_state", qos_for("/scalf/hydraulic_state"))
    cyl = probe.collect(CylinderState, "/scalf/cylinder_states", qos_for("/scalf/cylinder_states"))
    odom = probe.collect(Odometry, "/scalf/odom", qos_for("/scalf/odom"))
    bag = tmp_path / "sealed"
    rec = subprocess.Popen([sys.executable, "-m", "scalf_energy_ros.cli", "record", "--out",
                            str(bag), "--duration", "300"], env=ros_env(domain),
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        with NodeProcess("scalf_physics_sim", domain, {"seals": True, "pressure_noise": 5e4}) \
                as sim, NodeProcess("trajectory_publisher", domain, SIM_TIME) as pub:
            procs = [sim, pub]
            # 10 m walked while the recorder listens: it discovers the twin's topics on a timer,
            # and a slow machine's recorder once subscribed 2.5 s late (4 whole cycles in the
            # bag); the probe's own subscription is the other one counted. With 5 m the fit's
            # own standard error of B was 10 N s/m, and a run beside two busy loops found
            # 211 for the true 180 (3.1 of them): the 15 % below needs about 10,000 readings
            # (2026-12-25)
            probe.wait_for(lambda: odom and probe.node.count_subscribers(
                "/scalf/hydraulic_state") >= 2 and probe.node.count_subscribers(
                "/scalf/cylinder_states") >= 2, 120, "the recorder's subscriptions", procs)
            start = odom[-1][1].pose.pose.position.x
            probe.wait_for(lambda: odom[-1][1].pose.pose.position.x > start + 10.0, 240,
                           "the twin to walk 10 m as it is recorded (scalf/odom)", procs)
        rec.send_signal(signal.SIGINT)                 # the recorder drains what DDS delivered
        out, _ = rec.communicate(timeout=120)
    finally:
        if rec.poll() is None:
            rec.kill()
            rec.communicate()
    assert rec.returncode == 0, out[-3000:]
    assert len(hyd) > 1000, out[-2000:]
    m = hyd[-1][1]
    assert list(m.name) == list(robot.actuator_names)
    assert len(m.pressure_a) == len(m.pressure_b) == len(robot.actuator_names)
    assert 0 < min(m.pressure_a) and max(m.pressure_a) <= 1.1 * robot.hydraulics.supply_pressure
    assert m.supply_pressure == robot.hydraulics.supply_pressure and m.supply_flow > 0
    ns = lambda s: s.sec * 10 ** 9 + s.nanosec  # noqa: E731
    cylinder_stamps = {ns(c.header.stamp) for _, c in cyl}
    stamps = [ns(h.header.stamp) for _, h in hyd]
    # best effort: both streams may lose a sample, but most readings have a cylinder sample
    assert sum(s in cylinder_stamps for s in stamps) > 0.9 * len(stamps)
    code = main(["calibrate", str(bag), "--out", str(tmp_path / "cal"), "--json"])
    assert code == 0
    d = json.loads((tmp_path / "cal" / "calibration.json").read_text())
    fr = d["hydraulic"]["friction"]
    assert fr["identified"], d["not_identified"]
    for side in ("extend", "retract"):
        assert fr[side]["viscous"] == pytest.approx(
            getattr(robot.friction, f"viscous_{side}"), rel=0.15)
        assert fr[side]["coulomb"] == pytest.approx(
            getattr(robot.friction, f"coulomb_{side}"), rel=0.10)
    # the cylinders' draw comes from the line-fit velocities, which smooth the twin's own: the
    # excess reads a few per cent of the (tenfold smaller) leakage high (+5.1 % in one run)
    assert d["hydraulic"]["leakage"]["factor"] == pytest.approx(1.0, abs=0.08)


def test_the_twin_lays_an_overlay_over_the_installed_config(domain, probe):
    """``--params-file config/twins/position_loops.yaml``, as ``ros2 run`` gives it: the node's servo
    loops are the overlay's, every other constant the installed config's."""
    from rcl_interfaces.msg import ParameterType
    from rcl_interfaces.srv import GetParameters
    from conftest import REPO
    names = ["physics.feedforward_gain", "physics.kp", "physics.kd", "physics.foot_friction"]
    with NodeProcess("scalf_physics_sim", domain,
                     params_file=REPO / "config" / "twins" / "position_loops.yaml") as sim:
        client = probe.node.create_client(GetParameters, "/scalf_physics_sim/get_parameters")
        probe.wait_for(client.service_is_ready, 60, "the twin's parameter service", [sim])
        future = client.call_async(GetParameters.Request(names=names))
        probe.wait_for(future.done, 30, "the twin's parameters", [sim])
    gain, kp, kd, friction = future.result().values
    assert gain.type == ParameterType.PARAMETER_DOUBLE and gain.double_value == 0.0
    assert list(kp.double_array_value) == [3000.0, 6000.0, 6000.0]
    assert list(kd.double_array_value) == [100.0, 200.0, 200.0]
    assert friction.double_value == 0.8                    # the installed config's


def test_the_free_base_overlay_stands_on_the_start_ramps_first_pose(domain, probe, robot):
    """``--params-file config/twins/free_base.yaml``: the twin is free and, before any setpoint,
    stands where the publisher's ramp begins (the gait stepping in place), not on the full
    stride's first pose."""
    import numpy as np
    from conftest import REPO
    from scalf_energy_ros.model.description.config import gait_from_params, load_params
    from scalf_energy_ros.monitor.schedule import GaitSchedule
    with NodeProcess("scalf_physics_sim", domain,
                     params_file=REPO / "config" / "twins" / "free_base.yaml") as sim:
        joints = probe.collect(JointState, "/joint_states")
        probe.wait_for(lambda: len(joints) >= 3, 60, "the twin's joint states", [sim])
    gait = gait_from_params(load_params(None))
    names = list(robot.joint_names_full)
    m = joints[2][1]
    theta = np.array([m.position[list(m.name).index(n)] for n in names])
    ramp = GaitSchedule(robot, gait, "trunk", 0.0, start_cycles=3.0).state_at([0.0]).theta[0]
    full = GaitSchedule(robot, gait, "trunk", 0.0).state_at([0.0]).theta[0]
    assert np.abs(theta - ramp.ravel()).max() < 0.03
    assert np.abs(theta - full.ravel()).max() > 0.1
