"""trajectory_publisher over real DDS: its topics equal the model; live parameter changes."""
import math
import time

import numpy as np
import pytest

pytest.importorskip("rclpy")

from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import GetParameters, SetParameters, SetParametersAtomically  # noqa: E402
from scalf_energy_msgs.msg import FootTrajectory, GaitParameters  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from ros_harness import DrivenClock, NodeProcess  # noqa: E402
from scalf_energy_ros.model.equations.support import law_velocity, step_length_for  # noqa: E402
from scalf_energy_ros.monitor.schedule import GaitSchedule  # noqa: E402
from scalf_energy_ros.nodes.qos import qos_for  # noqa: E402
from scalf_energy_ros.nodes.stamps import to_sec  # noqa: E402
from scalf_energy_ros.nodes.gait_msgs import msg_to_segment  # noqa: E402

pytestmark = pytest.mark.ros


def schedule_from(robot, gait_msgs):
    first = msg_to_segment(gait_msgs[0][1])
    sched = GaitSchedule.of_segment(robot, first)        # its start ramp, if it announces one
    for _, m in gait_msgs[1:]:
        sched.add(msg_to_segment(m))
    return sched


def double(value):
    return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(value))


def pub_sees(probe, topic: str) -> bool:
    """A subscriber other than the probe itself is on ``topic``."""
    return probe.node.count_subscribers(topic) >= 1


def call(probe, client, request, timeout=10.0):
    assert client.wait_for_service(timeout_sec=timeout), "parameter service not available"
    future = client.call_async(request)
    probe.wait_for(future.done, timeout, "the parameter service's answer")
    return future.result()


def test_trajectory_topics_equal_the_model(robot, domain, probe):
    with NodeProcess("trajectory_publisher", domain, {"publish_rate": 200.0}) as pub:
        feet = probe.collect(FootTrajectory, "/scalf/foot_trajectory")
        joints = probe.collect(JointState, "/scalf/joint_setpoints")
        commands = probe.collect(Float64MultiArray, "/scalf/joint_commands")
        gaits = probe.collect(GaitParameters, "/scalf/gait_parameters", qos_for("/scalf/gait_parameters"))
        probe.wait_for(lambda: len(feet) >= 150 and len(joints) >= 150 and gaits and commands,
                       60, "150 trajectory messages", [pub])
    sched = schedule_from(robot, gaits)
    # the trunk model's law: S = 0.25 m plus the round feet's roll of 8.9 mm, over beta T
    seg = msg_to_segment(gaits[0][1])
    assert gaits[0][1].velocity == pytest.approx(float(law_velocity(robot, "trunk", seg.gait)))
    assert gaits[0][1].velocity == pytest.approx(1.0354, abs=5e-4)
    t = np.array([to_sec(m.header.stamp) for _, m in feet])
    state = sched.state_at(t)
    legs = list(robot.leg_names)
    first = feet[0][1]
    assert first.header.frame_id == "base_link"          # REP-105 body frame
    assert dict(zip(first.leg_name, first.frame_id)) == {n: f"{n}_hip" for n in legs}
    for i, (_, m) in enumerate(feet):
        order = [m.leg_name.index(n) for n in legs]     # matched by name
        np.testing.assert_allclose([m.position[j].x for j in order], state.motion.x[i], atol=1e-12)
        np.testing.assert_allclose([m.position[j].z for j in order], state.motion.z[i], atol=1e-12)
        np.testing.assert_allclose([m.velocity[j].x for j in order], state.motion.x_dot[i], atol=1e-12)
        assert [m.stance[j] for j in order] == list(state.motion.stance[i])
        np.testing.assert_allclose([m.cycle_phase[j] for j in order], state.motion.phase[i], atol=1e-12)
    tj = np.array([to_sec(m.header.stamp) for _, m in joints])
    js = sched.state_at(tj)
    names = list(robot.joint_names_full)
    assert set(names) == set(joints[0][1].name)
    for i, (_, m) in enumerate(joints):
        order = [m.name.index(n) for n in names]
        np.testing.assert_allclose(np.array(m.position)[order], js.theta[i].ravel(), atol=1e-12)
        np.testing.assert_allclose(np.array(m.velocity)[order], js.theta_dot[i].ravel(), atol=1e-9)
        np.testing.assert_allclose(np.array(m.effort)[order], js.torque[i].ravel(), rtol=1e-9, atol=1e-6)
    # the feed-forward comes from foot forces that carry the body (Eq. 20-22, a = 0), and the
    # stance legs' knees hold a large share of it (|tau| above 100 N m, swing legs far below)
    stance = js.motion.stance
    support = gaits[0][1].support_model
    if support == "paper":
        # each diagonal pair in stance carries the whole M g; at a tick exactly on the switch
        # both pairs are in stance and each carries it
        from scalf_energy_ros.model.description.params import trot_pairs
        for a, b in trot_pairs(robot):
            on = stance[:, a] & stance[:, b]
            assert on.any()
            np.testing.assert_allclose(js.foot_force[on][:, [a, b], 1].sum(-1),
                                       robot.body_mass * robot.gravity, rtol=1e-9)
    else:
        # trunk: the whole robot's Newton-Euler (the default gait has no flight, no bounce)
        from scalf_energy_ros.model.equations.whole_body import ground_wrench
        sag = robot.sagittal
        wrench = ground_wrench(robot, js.theta[..., sag], js.theta_dot[..., sag],
                               js.theta_ddot[..., sag])
        np.testing.assert_allclose(js.foot_force[..., 1].sum(-1), wrench[:, 1], rtol=1e-9)
        weight = (robot.body_mass + robot.legs_mass) * robot.gravity
        assert stance.any(-1).all()
        assert np.abs(wrench[:, 1] / weight - 1.0).max() < 0.2
    knee = robot.n_joints - 1
    assert np.abs(js.torque[..., knee][stance]).max() > 100.0
    assert np.abs(js.torque[..., knee][~stance]).max() < 100.0
    assert np.all(js.torque[..., 0] == 0.0) and np.all(js.theta[..., 0] == 0.0)   # rolling hip
    assert len(commands[0][1].data) == len(robot.joint_names_full) == 12


def test_a_start_ramp_is_announced_and_published(robot, gait, domain, probe):
    """``start_cycles:=2``: the gait message announces the ramp (a blend of two cycles from its
    start), and the feet follow it: stepping in place at first, the gait once it is over. On
    simulation time, one tick per step, so every tick of the ramp is seen however slow the
    machine (on the wall clock a late discovery missed the ramp's first half)."""
    hz = 100.0
    with NodeProcess("trajectory_publisher", domain,
                     {"publish_rate": hz, "start_cycles": 2.0, "use_sim_time": True}) as pub:
        feet = probe.collect(FootTrajectory, "/scalf/foot_trajectory")
        gaits = probe.collect(GaitParameters, "/scalf/gait_parameters",
                              qos_for("/scalf/gait_parameters"))
        clock = DrivenClock(probe)
        probe.wait_for(lambda: pub_sees(probe, "/clock")
                       and probe.node.count_publishers("/scalf/foot_trajectory") >= 1,
                       60, "the publisher on /clock and its feet", [pub])
        for _ in range(int(2.5 * gait.gait_cycle * hz)):
            clock.step(1.0 / hz, lambda: bool(feet) and to_sec(feet[-1][1].header.stamp)
                       >= clock.now - 1.5 / hz, 30, "a foot trajectory per tick", [pub])
    seg = msg_to_segment(gaits[0][1])
    assert seg.blend_duration == pytest.approx(2 * gait.gait_cycle)
    sched = schedule_from(robot, gaits)
    t = np.array([to_sec(m.header.stamp) for _, m in feet])
    x = np.array([[p.x for p in m.position] for _, m in feet])
    np.testing.assert_allclose(x, sched.state_at(t).motion.x, atol=1e-12)
    full = GaitSchedule(robot, seg.gait, seg.support_model, seg.begin).state_at(t).motion.x
    ramp = t < seg.begin + 0.5 * seg.blend_duration      # the stride at most half grown
    late = t >= seg.begin + seg.blend_duration
    assert ramp.any() and late.any()
    assert np.abs(x[ramp] - full[ramp]).max() > 0.05
    np.testing.assert_allclose(x[late], full[late], atol=1e-12)


def test_live_change_at_cycle_boundary_without_jump(robot, domain, probe):
    # the publisher on simulation time, the test the clock: one tick per step, so the blend is
    # seen setpoint for setpoint however slow the machine (on the wall clock a stalled process
    # skips ticks, and a busy run saw 47 of the blend's 150)
    hz = 250.0
    with NodeProcess("trajectory_publisher", domain,
                     {"publish_rate": hz, "use_sim_time": True}) as pub:
        joints = probe.collect(JointState, "/scalf/joint_setpoints")
        gaits = probe.collect(GaitParameters, "/scalf/gait_parameters", qos_for("/scalf/gait_parameters"))
        clock = DrivenClock(probe)
        probe.wait_for(lambda: pub_sees(probe, "/clock"), 60, "the publisher on /clock", [pub])

        def caught_up() -> bool:    # the publisher has published up to this tick (or the one
            # before: its tick index is a floor of float seconds, and catches up at the next)
            return bool(joints) and to_sec(joints[-1][1].header.stamp) >= clock.now - 1.5 / hz

        def tick(n_more: int, what: str) -> None:
            for _ in range(n_more):
                clock.step(1.0 / hz, caught_up, 30, what, [pub])

        tick(100, "a setpoint per tick")
        assert gaits
        client = probe.node.create_client(SetParametersAtomically,
                                          "/trajectory_publisher/set_parameters_atomically")
        req = SetParametersAtomically.Request(parameters=[
            ParameterMsg(name="step_length", value=double(0.32)),
            ParameterMsg(name="duty_cycle", value=double(0.42)),
            ParameterMsg(name="gait_cycle", value=double(0.6))])
        res = call(probe, client, req)
        assert res.result.successful, res.result.reason
        probe.wait_for(lambda: len(gaits) >= 2, 20, "the new GaitParameters", [pub])
        new = msg_to_segment(gaits[-1][1])
        assert new.gait.step_length == pytest.approx(0.32) and new.gait.duty_cycle == pytest.approx(0.42)
        old = msg_to_segment(gaits[0][1])
        # it begins at a cycle boundary of the old gait, after the request
        cycles = (new.begin - old.begin) / old.gait.gait_cycle
        assert cycles == pytest.approx(round(cycles), abs=1e-9) and round(cycles) >= 1
        end = new.begin + new.blend_duration + 0.5
        tick(int(math.ceil((end - clock.now) * hz)) + 2, "setpoints past the blend")
    t = np.array([to_sec(m.header.stamp) for _, m in joints])
    names = list(robot.joint_names_full)
    pos = np.array([np.array(m.position)[[m.name.index(n) for n in names]] for _, m in joints])
    dt = np.diff(t)
    rate = np.abs(np.diff(pos, axis=0)) / dt[:, None]               # rad/s between setpoints
    before = t[1:] < new.begin
    across = (t[1:] >= new.begin) & (t[1:] <= new.begin + new.blend_duration)
    after = t[1:] > new.begin + new.blend_duration
    # every tick of the blend, each once
    assert across.sum() >= int(new.blend_duration * hz) - 1
    assert np.all(dt > 0)
    # no jump: the joint speed across the change stays within what both gaits need
    limit = 1.5 * max(rate[before].max(), rate[after].max())
    assert rate[across].max() < limit
    # after the blend the setpoints are the new gait's
    sched = schedule_from(robot, gaits)
    late = t > new.begin + new.blend_duration
    np.testing.assert_allclose(pos[late], sched.state_at(t[late]).theta.reshape(-1, 12), atol=1e-12)
    pure = GaitSchedule(robot, new.gait, new.support_model, new.begin)
    np.testing.assert_allclose(pos[late], pure.state_at(t[late]).theta.reshape(-1, 12), atol=1e-12)


@pytest.mark.parametrize("name, value, reason", [
    ("standing_height", 0.9, "unreachable"),
    ("standing_height", 0.4, "outside its stroke"),
    ("duty_cycle", 1.5, ""),
])
def test_invalid_change_rejected_old_gait_stays(robot, domain, probe, name, value, reason):
    with NodeProcess("trajectory_publisher", domain, {"publish_rate": 100.0}) as pub:
        gaits = probe.collect(GaitParameters, "/scalf/gait_parameters", qos_for("/scalf/gait_parameters"))
        probe.wait_for(lambda: gaits, 60, "the gait", [pub])
        client = probe.node.create_client(SetParameters, "/trajectory_publisher/set_parameters")
        res = call(probe, client, SetParameters.Request(
            parameters=[ParameterMsg(name=name, value=double(value))]))
        assert not res.results[0].successful
        assert reason in res.results[0].reason
        getter = probe.node.create_client(GetParameters, "/trajectory_publisher/get_parameters")
        got = call(probe, getter, GetParameters.Request(names=[name]))
        assert got.values[0].double_value == pytest.approx(getattr(msg_to_segment(gaits[0][1]).gait, name))
        # and no new gait was announced
        probe.spin_for(1.0)
        assert len(gaits) == 1


def test_cmd_vel_sets_the_step_length(robot, domain, probe):
    """With enable_cmd_vel, linear.x sets S by the support model's law (trunk: S plus the round
    feet's roll, over beta T), the largest 5 mm step not above it; clamped to what is
    feasible."""
    from geometry_msgs.msg import Twist
    with NodeProcess("trajectory_publisher", domain,
                     {"publish_rate": 50.0, "enable_cmd_vel": True}) as pub:
        gaits = probe.collect(GaitParameters, "/scalf/gait_parameters", qos_for("/scalf/gait_parameters"))
        cmd = probe.node.create_publisher(Twist, "/cmd_vel", 10)
        probe.wait_for(lambda: gaits and cmd.get_subscription_count() > 0, 60, "the publisher",
                       [pub])
        msg = Twist()

        def send_until(x, done, what):
            """Publish linear.x = x every 0.5 s until ``done``: a matched subscription count
            does not mean the reader has matched the writer (one message can be lost)."""
            msg.linear.x = x
            sent = [-math.inf]

            def resend():
                if time.monotonic() - sent[0] >= 0.5:
                    cmd.publish(msg)
                    sent[0] = time.monotonic()
            probe.wait_for(done, 20, what, [pub], tick=resend)

        def step_length():
            return msg_to_segment(gaits[-1][1]).gait.step_length
        send_until(1.2, lambda: len(gaits) >= 2, "the gait change from /cmd_vel")
        wanted = float(step_length_for(robot, "trunk", 1.2, 0.5, 0.5, 0.6))   # 0.2896 m
        assert 0.28 < wanted < 0.3
        assert step_length() == pytest.approx(math.floor(wanted / 0.005) * 0.005)    # 0.285
        # far beyond reach: clamped, never invalid
        send_until(50.0, lambda: step_length() > 0.3 + 1e-9, "the clamped gait")
        clamped = msg_to_segment(gaits[-1][1]).gait
        assert 0.3 < clamped.step_length <= 1.0
        from scalf_energy_ros.model.prediction.feasibility import check_feasible
        check_feasible(robot, clamped, "paper", rate=50.0)


def test_infeasible_start_parameters_exit_cleanly(domain):
    """A node started with an unreachable gait says why in one line and exits 2."""
    with NodeProcess("trajectory_publisher", domain, {"standing_height": 0.9}) as pub:
        pub.proc.wait(timeout=60)
        out = pub.output()
    assert pub.proc.returncode == 2
    assert "unreachable" in out and "Traceback" not in out


def test_frame_ids_come_from_parameters(domain, probe):
    with NodeProcess("trajectory_publisher", domain,
                     {"base_frame": "scalf/base_link", "hip_frame_format": "scalf/{leg}_hip"}) as pub:
        feet = probe.collect(FootTrajectory, "/scalf/foot_trajectory")
        probe.wait_for(lambda: feet, 60, "a FootTrajectory", [pub])
    m = feet[0][1]
    assert m.header.frame_id == "scalf/base_link"
    assert m.frame_id[m.leg_name.index("lh")] == "scalf/lh_hip"
