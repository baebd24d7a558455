"""The MuJoCo twin: its geometry against Eq. 36/42/44, its masses against the config, and what
it does when it walks (no DDS here; tests/test_ros_physics.py puts it on the bus)."""
from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from conftest import REPO  # noqa: E402
from scalf_energy_ros.model.equations import legs  # noqa: E402
from scalf_energy_ros.model.description.config import load_params, robot_from_params  # noqa: E402
from scalf_energy_ros.model.sensing.sensors import process_batch  # noqa: E402
from scalf_energy_ros.physics.controller import JointCommand  # noqa: E402
from scalf_energy_ros.physics.mjcf import trunk_inertia, trunk_mass  # noqa: E402
from scalf_energy_ros.physics.offline import run_twin  # noqa: E402
from scalf_energy_ros.physics.params import physics_from_params  # noqa: E402
from scalf_energy_ros.physics.twin import Twin, command_problem, joint_limits  # noqa: E402
from scalf_energy_ros.physics.twin import command_problem as twin_command_problem  # noqa: E402
from scalf_energy_ros.model.errors import ConfigError  # noqa: E402


@pytest.fixture(scope="module")
def physics():
    return physics_from_params(load_params())


@pytest.fixture(scope="module")
def twin(robot, physics):
    return Twin(robot, physics)


# the geometry checks run on SCalf and on the variant of config/variant.yaml (legs named
# fl/fr/hl/hr, shorter and lighter hind legs whose knees bend backward)
@pytest.fixture(scope="module", params=["scalf", "variant"])
def built(request):
    path = REPO / "config" / f"{request.param}.yaml"
    params = load_params(path)
    robot, physics = robot_from_params(params), physics_from_params(params)
    return robot, Twin(robot, physics)


def random_configurations(robot, n, seed=0):
    lim = joint_limits(robot)
    rng = np.random.default_rng(seed)
    return rng.uniform(lim[..., 0], lim[..., 1], size=(n,) + robot.actuator_shape)


def test_joint_angle_from_mujoco_length_is_eq42(built):
    """1,000 configurations inside the strokes: Eq. 42 of MuJoCo's actuator_length = qpos."""
    robot, twin = built
    worst = 0.0
    for theta in random_configurations(robot, 1000):
        twin.set_joint_angles(theta)
        length = np.asarray(twin.data.actuator_length)[twin.actuator_index]
        assert legs.length_in_range(robot, length).all()
        worst = max(worst, float(np.abs(legs.joint_angles(robot, length) - theta).max()))
    print(f"max |Eq. 42(actuator_length) - qpos| = {worst:.2e} rad")
    assert worst < 1e-9


def test_joint_torque_from_mujoco_tendon_is_eq44(built):
    """MuJoCo's torque of a cylinder force (its tendon Jacobian) = corrected Eq. 44, with the
    package's sign (positive f is tension: MuJoCo's actuator force is -f)."""
    robot, twin = built
    rng = np.random.default_rng(1)
    worst = 0.0
    for theta in random_configurations(robot, 1000, seed=2):
        twin.set_joint_angles(theta)
        f = rng.uniform(-0.9, 0.9, size=theta.shape) * robot.pull_force_limit  # inside it
        f[np.abs(f) < 100.0] = 100.0                 # relative error of a near-zero torque
        twin.data.ctrl[twin.actuator_index] = -f
        mujoco.mj_forward(twin.model, twin.data)
        tau_mj = np.asarray(twin.data.qfrc_actuator)[twin.dof_index]
        length = np.asarray(twin.data.actuator_length)[twin.actuator_index]
        tau = f * legs.signed_moment_arm(robot, length)
        worst = max(worst, float(np.abs(tau_mj / tau - 1.0).max()))
    twin.data.ctrl[:] = 0.0
    print(f"max relative |tau_MuJoCo / Eq. 44 - 1| = {worst:.2e}")
    assert worst < 1e-9


def test_the_printed_eq44_is_not_what_mujoco_computes(robot, twin):
    """The paper's printed sqrt(1 - cos psi) (docs/errata.md) misses MuJoCo's torque by more
    than 10 % somewhere in the stroke; the corrected sin psi does not (above)."""
    act = robot.actuator
    worst = 0.0
    for theta in random_configurations(robot, 200, seed=3):
        twin.set_joint_angles(theta)
        c = np.asarray(twin.data.actuator_length)[twin.actuator_index]
        a, b = act.a, act.b
        cos_psi = (a ** 2 + c ** 2 - b ** 2) / (2 * a * c)
        printed = a * np.sqrt(1 - cos_psi)
        moment = np.abs(twin.moment())
        worst = max(worst, float(np.abs(printed / moment - 1).max()))
    assert worst > 0.1


def test_masses_coms_and_inertias_are_the_config(built):
    robot, twin = built
    m = twin.model
    physics = physics_from_params(load_params(REPO / "config" / (
        "scalf.yaml" if "rf" in robot.leg_names else "variant.yaml")))
    body = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, i): i for i in range(m.nbody)}
    assert m.body_mass[body["trunk"]] == trunk_mass(robot, physics)
    if robot.rolling_hip:           # the hip links that roll are taken from the trunk
        assert trunk_mass(robot, physics) == robot.body_mass - 4 * physics.hip_link_mass
        assert all(m.body_mass[body[f"{n}_hip"]] == physics.hip_link_mass for n in robot.leg_names)
    else:
        assert trunk_mass(robot, physics) == robot.body_mass
    np.testing.assert_allclose(m.body_inertia[body["trunk"]],
                               np.sort(trunk_inertia(robot, physics)), rtol=1e-12)
    for name, kind in zip(robot.leg_names, robot.leg_kinds):
        leg = kind.leg
        for link, mass, dist, angle, inertia in (
                ("thigh", leg.thigh_mass, leg.thigh_com_distance, leg.thigh_com_angle,
                 leg.thigh_inertia),
                ("shank", leg.shank_mass, leg.shank_com_distance, leg.shank_com_angle,
                 leg.shank_inertia)):
            i = body[f"{name}_{link}"]
            assert m.body_mass[i] == mass
            # COM at l_m along the link (straight down from the joint) turned by epsilon
            expected = dist * np.array([-math.sin(angle), 0.0, -math.cos(angle)])
            np.testing.assert_allclose(m.body_ipos[i], expected, atol=1e-12)
            np.testing.assert_allclose(m.body_inertia[i], [inertia] * 3, rtol=1e-12)
    total = sum(k.leg.thigh_mass + k.leg.shank_mass for k in robot.leg_kinds)
    assert math.isclose(float(m.body_mass.sum()), robot.body_mass + total, rel_tol=1e-12)
    if "rf" in robot.leg_names:
        assert math.isclose(float(m.body_mass.sum()), 225.36, rel_tol=1e-12)  # 200 + 4 (4.10 + 2.24)
    else:      # the variant: front as SCalf's, hind 3.60 + 1.95
        assert math.isclose(float(m.body_mass.sum()), 200 + 2 * 6.34 + 2 * 5.55, rel_tol=1e-12)


def test_cylinder_is_between_its_mounts_at_distances_a_and_b(built):
    """Each tendon's sites are a_i and b_i from its joint axis (Table 2)."""
    robot, twin = built
    m, d = twin.model, twin.data
    twin.set_joint_angles(random_configurations(robot, 1)[0])
    for leg, kind in zip(robot.leg_names, robot.leg_kinds):
        for i, (cyl, joint) in enumerate(zip(robot.actuator_suffixes, robot.joint_names)):
            j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{leg}_{joint}")
            axis = d.xanchor[j]
            base = d.site_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{leg}_{cyl}_base")]
            rod = d.site_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{leg}_{cyl}_rod")]
            assert math.isclose(np.linalg.norm(base - axis), kind.actuator.a[i], rel_tol=1e-12)
            assert math.isclose(np.linalg.norm(rod - axis), kind.actuator.b[i], rel_tol=1e-12)


@pytest.mark.parametrize("beta", [0.5, 0.4])
@pytest.mark.slow
def test_rig_walks_60_s_without_falling(robot, gait, physics, beta):
    g = gait.replace(duty_cycle=beta)
    run = run_twin(robot, physics, g, "paper", 60.0)
    assert run.fell is None, run.fell
    z = run.body_position[:, 2]
    stand = g.standing_height - robot.hip_offset_z + robot.foot_radius
    assert np.all(np.abs(z - stand) < 0.10), (z.min(), z.max())      # docs/physics.md bounds
    pitch = [2 * (q[0] * q[2] - q[3] * q[1]) for q in run.body_quaternion]
    assert np.max(np.abs(pitch)) < 0.15
    v = (run.body_position[-1, 0] - run.body_position[0, 0]) / run.duration
    paper, physical = float(g.paper_velocity()), float(g.stance_velocity())
    print(f"beta {beta}: {v * run.duration:.2f} m in {run.duration:.0f} s = {v:.3f} m/s; "
          f"2S/T {paper:.3f}, S/(beta T) {physical:.3f}; {run.duration / run.wall_seconds:.1f}x "
          f"real time")
    # the feet push the body at the stance speed S/(beta T) (at beta 0.4: 1.25 m/s, not 2S/T)
    assert abs(v / physical - 1.0) < 0.10


@pytest.mark.slow
def test_same_seed_same_energy(robot, gait, physics, tmp_path):
    from scalf_energy_ros.physics.recording import write_run_bag
    from scalf_energy_ros.physics.report import summarize
    energies = []
    for k in range(2):
        run = run_twin(robot, physics, gait, "paper", 3.0, length_noise=1e-5, force_noise=20.0,
                       seed=7)
        write_run_bag(tmp_path / f"b{k}", robot, run, 1.7e9)
        energies.append(summarize(robot, run, tmp_path / f"b{k}")["measured_energy_j"])
    other = run_twin(robot, physics, gait, "paper", 3.0, length_noise=1e-5, force_noise=20.0,
                     seed=8)
    write_run_bag(tmp_path / "b2", robot, other, 1.7e9)
    assert abs(energies[0] - energies[1]) <= 1e-9 * energies[0]
    assert summarize(robot, other, tmp_path / "b2")["measured_energy_j"] != energies[0]


@pytest.mark.slow
def test_forces_saturate_at_what_the_supply_gives(robot, gait, physics):
    """A weak supply (1.5 MPa: push p_s A_A - p_t A_B = 1447 N, pull p_s A_B - p_t A_A = 686 N)
    clips the cylinders there, in the controller and in MuJoCo, asymmetrically."""
    import dataclasses
    weak = dataclasses.replace(robot, hydraulics=dataclasses.replace(
        robot.hydraulics, supply_pressure=1.5e6))
    push, pull = weak.push_force_limit, weak.pull_force_limit
    hip = robot.sagittal.start
    assert push[hip] == pytest.approx(1446.7, abs=1.0) and pull[hip] == pytest.approx(686.3, abs=1.0)
    run = run_twin(weak, physics, gait, "paper", 1.0, stop_on_fall=False)
    assert run.saturated_ticks > 0
    assert run.force.max() <= pull.max() + 1e-9            # tension positive: the pull
    assert -run.force.min() <= push.max() + 1e-9
    assert run.force.max() > 0.9 * pull.max() and -run.force.min() > 0.9 * push.max()


def test_command_rules(robot, gait):
    """The twin's setpoint rule, as the tests call it and as the node does, with the limits
    it computed once (``command_limits``): the same answer every time."""
    from scalf_energy_ros.physics.twin import command_limits
    limits = command_limits(robot)

    def command_problem(robot, cmd):
        alone = twin_command_problem(robot, cmd)
        assert twin_command_problem(robot, cmd, limits) == alone
        return alone

    theta = robot.with_all_joints(np.tile([-0.8, 1.6], (4, 1)))
    zero = np.zeros(robot.actuator_shape)
    hip = robot.sagittal.start
    assert command_problem(robot, JointCommand(0.0, theta, zero, zero)) is None
    bad = theta.copy()
    bad[0, 0] = np.nan
    assert command_problem(robot, JointCommand(0.0, bad, zero, zero)) == "non-finite setpoint"
    bad = theta.copy()
    bad[2, hip + 1] = 3.0
    assert "joint range" in command_problem(robot, JointCommand(0.0, bad, zero, zero))
    bad = theta.copy()
    bad[1, 0] = 0.6                                   # the rolling hip beyond its stroke
    assert "joint range" in command_problem(robot, JointCommand(0.0, bad, zero, zero))
    fast = zero.copy()
    fast[1, hip] = robot.limits.max_joint_speed * 1.01
    assert "speed" in command_problem(robot, JointCommand(0.0, theta, fast, zero))
    strong = zero.copy()
    strong[3, hip + 1] = 1e6                            # N m: beyond any cylinder's arm
    assert "feed-forward torque" in command_problem(robot, JointCommand(0.0, theta, zero,
                                                                        strong))


def test_physics_config_is_checked():
    params = dict(load_params())
    params["physics.control_rate"] = 1500.0          # not a whole number of 0.5 ms steps
    with pytest.raises(ConfigError, match="control_rate"):
        physics_from_params(params)
    params = dict(load_params())
    params["physics.kp"] = [1.0]                        # one gain for three joints
    from scalf_energy_ros.physics.params import check_against
    with pytest.raises(ConfigError, match="physics.kp' must have 3 values, one per joint"):
        check_against(robot_from_params(params), physics_from_params(params))
    params = dict(load_params())
    params["physics.base"] = "ceiling"
    with pytest.raises(ConfigError, match="physics.base"):
        physics_from_params(params)
    params = dict(load_params())
    del params["physics.foot_friction"]                 # no hidden default in the code
    with pytest.raises(ConfigError, match="'physics.foot_friction' is missing"):
        physics_from_params(params)


def cli(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "scalf_energy_ros.cli", *args],
                          capture_output=True, text=True, timeout=timeout)


@pytest.mark.slow
def test_simulate_bag_analyses_unchanged_and_energy_is_within_40_percent(tmp_path, robot, gait):
    out = tmp_path / "sim"
    r = cli("simulate", "--duration", "20", "--out", str(out), "--start-time", "1700000000",
            "--json")
    assert r.returncode == 0, r.stderr
    report = json.loads(r.stdout)
    assert report == json.loads((out / "simulate.json").read_text())
    assert (out / "simulate_power.png").stat().st_size > 10_000
    ratio = report["measured_over_predicted"]
    print(f"default gait on the twin: measured {report['measured_energy_cost_j_per_m']:.1f} J/m,"
          f" predicted {report['predicted_energy_cost_j_per_m']:.1f} J/m, ratio {ratio:.3f}")
    assert abs(ratio - 1.0) < 0.40
    a = cli("analyze", str(out / "bag"), "--json")
    assert a.returncode == 0, a.stderr
    analysed = json.loads(a.stdout)
    assert analysed["summary"]["energy_j"] == report["measured_energy_j"]
    assert analysed["summary"]["distance_source"] == "odometry"
    assert analysed["errors"] == []


def test_setpoint_buffer_plays_back_late_and_interpolates():
    from scalf_energy_ros.physics.controller import SetpointBuffer
    buf = SetpointBuffer(delay=0.01)
    one = np.ones((4, 2))
    assert buf.at(0.0) is None
    assert buf.add(JointCommand(1.000, 0 * one, one, 10 * one))
    assert buf.add(JointCommand(1.002, 2 * one, 3 * one, 30 * one))
    assert not buf.add(JointCommand(1.002, one, one, one))          # not after the newest
    mid = buf.at(1.011)                                              # plays t - 10 ms = 1.001
    np.testing.assert_allclose(mid.position, one)
    np.testing.assert_allclose(mid.velocity, 2 * one)
    np.testing.assert_allclose(mid.effort, 20 * one)
    assert buf.at(1.005).t == 1.000                                  # before both: the first
    assert buf.at(1.5).t == 1.002                                    # after both: the newest


def test_controller_extrapolates_then_holds(robot, physics):
    from scalf_energy_ros.physics.controller import JointController
    ctl = JointController(robot, physics)
    one = np.ones((4, 2))
    cmd = JointCommand(0.0, 0 * one, one, 0 * one)
    q, qd = ctl.target(cmd, 0.02)
    np.testing.assert_allclose(q, 0.02 * one)
    np.testing.assert_allclose(qd, one)
    q, qd = ctl.target(cmd, 10.0)                                    # held after setpoint_hold
    np.testing.assert_allclose(q, physics.setpoint_hold * one)
    np.testing.assert_allclose(qd, 0 * one)


def test_feed_forward_beyond_the_cylinders_is_refused(robot):
    act = robot.actuator
    theta = robot.with_all_joints(np.tile([-0.8, 1.6], (4, 1)))
    zero = np.zeros(robot.actuator_shape)
    strongest = np.maximum(robot.push_force_limit, robot.pull_force_limit)
    most = strongest * np.minimum(act.a, act.b)                     # the largest moment arm
    assert command_problem(robot, JointCommand(0.0, theta, zero, zero + 0.99 * most)) is None
    for joint in range(robot.n_joints):
        over = zero.copy()
        over[3, joint] = 1.01 * most[joint]
        assert "feed-forward" in command_problem(robot, JointCommand(0.0, theta, zero, over))


def test_rates_must_divide_the_control_rate(robot, gait, physics):
    from scalf_energy_ros.model.errors import InvalidParameterError
    with pytest.raises(InvalidParameterError, match="publish_rate"):
        run_twin(robot, physics, gait, "paper", 0.1, publish_rate=300.0)


@pytest.mark.slow
def test_physics_sweep_measures_each_feasible_gait_as_simulate_does(tmp_path):
    """``sweep --measure physics``: each feasible gait walked on the twin; a row's measured
    E_cost is what ``simulate`` measures for that gait (same seed, same duration), the
    infeasible gait is marked and not simulated, kept bags analyse unchanged."""
    bags = tmp_path / "bags"
    r = cli("sweep", "--param", "standing_height", "--values", "0.6,0.9", "--fixed",
            "gait_cycle=0.6", "--measure", "physics", "--duration", "4", "--start-time",
            "1700000000", "--bags", str(bags), "--json", "--plot", str(tmp_path / "s.png"))
    assert r.returncode == 0, r.stderr
    ok, bad = json.loads(r.stdout)
    assert bad["feasible"] is False and bad["measured_energy_cost_j_per_m"] is None
    assert bad["bag"] is None and "unreachable" in bad["reason"]
    assert ok["feasible"] and ok["fell"] is None and ok["simulated_s"] == pytest.approx(4, abs=0.01)
    assert (tmp_path / "s.png").stat().st_size > 10_000
    assert sorted(p.name for p in bags.iterdir()) == ["standing_height=0.6"]
    s = cli("simulate", "--gait-cycle", "0.6", "--duration", "4", "--start-time", "1700000000",
            "--out", str(tmp_path / "one"), "--json")
    assert s.returncode == 0, s.stderr
    one = json.loads(s.stdout)
    assert ok["measured_energy_cost_j_per_m"] == pytest.approx(
        one["measured_energy_cost_j_per_m"], rel=1e-9)
    assert ok["measured_over_predicted"] == pytest.approx(
        ok["measured_energy_cost_j_per_m"] / ok["energy_cost_j_per_m"], rel=1e-12)
    assert ok["energy_cost_j_per_m"] == pytest.approx(one["predicted_energy_cost_j_per_m"],
                                                      rel=1e-3)
    a = cli("analyze", ok["bag"], "--json")
    assert a.returncode == 0, a.stderr
    report = json.loads(a.stdout)
    assert report["summary"]["energy_cost_j_per_m"] == pytest.approx(
        ok["measured_energy_cost_j_per_m"], rel=1e-12)
    # the steady columns: the bag's whole cycles after the first three (5 whole cycles in 4 s)
    steady = report["cycles"][3:]
    assert ok["steady_cycles"] == one["steady_cycles"] == len(steady) >= 1
    cost = sum(c["total_energy_j"] for c in steady) / sum(c["distance_m"] for c in steady)
    assert ok["steady_energy_cost_j_per_m"] == pytest.approx(cost, rel=1e-12)
    assert one["steady_energy_cost_j_per_m"] == pytest.approx(cost, rel=1e-9)
    assert ok["steady_over_predicted"] == pytest.approx(cost / ok["energy_cost_j_per_m"],
                                                        rel=1e-12)


@pytest.mark.parametrize("args, words", [
    (["--range", "0.3:0.7:0.001"], "at most 100 gaits"),
    (["--values", "0.5", "--plot", "/proc/x.png"], "--plot /proc/x.png"),
    (["--values", "0.5", "--force-noise", "-1"], "--force-noise"),
    (["--values", "0.5", "--duration", "0"], "--duration"),
])
def test_physics_sweep_refuses_before_simulating(args, words):
    r = cli("sweep", "--param", "duty_cycle", "--measure", "physics", *args, timeout=60)
    assert r.returncode == 2
    assert words in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_twin_options_need_measure_physics():
    r = cli("sweep", "--param", "duty_cycle", "--values", "0.5", "--duration", "5", timeout=60)
    assert r.returncode == 2 and "--duration is for --measure physics" in r.stderr


# -- the free base ------------------------------------------------------------------------------
@pytest.mark.slow    # a twin walk or a long stream: over the fast lane's 2 s
def test_the_free_base_walks_straight_at_the_velocity_law_and_takes_a_push(robot, gait, physics):
    """Under its balance controller the free trunk walks the default trot for 12 s, holds its
    roll, keeps its heading, walks at S/(beta T) within 10 %; a 30 N s sideways push at mid-run
    (+0.13 m/s on 225 kg) is taken and recovered."""
    from scalf_energy_ros.physics.twin import roll_pitch
    free = physics.replace(base="free")
    calm = run_twin(robot, free, gait, "paper", 12.0)
    pushed = run_twin(robot, free, gait, "paper", 12.0, push_lateral=30.0)
    for run in (calm, pushed):
        assert run.fell is None
        x = run.body_position[:, 0]
        assert (x[-1] - x[0]) / run.duration == pytest.approx(float(gait.stance_velocity()), rel=0.1)
        roll = np.array([roll_pitch(q)[0] for q in run.body_quaternion])
        assert np.abs(roll).max() < 0.3
        assert abs(run.body_position[-1, 1]) < 1.5          # no circle: the heading is held
    t, vy = pushed.body_t, pushed.body_velocity[:, 1]
    after = (t > 6.1) & (t < 6.3)
    before = (t > 5.8) & (t < 6.0)
    gained = vy[after].mean() - calm.body_velocity[after, 1].mean()
    assert 0.08 < gained < 0.25, gained                    # the push was felt: ~30/225 m/s
    assert vy[before].mean() == pytest.approx(calm.body_velocity[before, 1].mean(), abs=1e-9)
    assert pushed.meta["push_lateral_n_s"] == 30.0 and pushed.meta["push_time_s"] == 6.0
    # the rolling hips do the balance's work, and the sensor path counts it: 2.8 % of the calm
    # walk's energy, 26-125 J a hip (2.1 % with the trunk model's feed-forward, the demo's; 20 %
    # and 15 % when a stance rolling hip kept a fifth of its loop's damping, docs/physics.md).
    # No sensor noise here: on the rig the same sum is 0
    steps = process_batch(robot, calm.t, calm.length, calm.force).energy_steps.sum(0)
    assert steps[:, 0].min() > 10.0 and steps[:, 0].sum() > 0.01 * steps.sum(), steps


def test_without_its_balance_the_free_base_falls_sideways(robot, gait, physics, monkeypatch):
    """The balance controller is what holds it: the bus's trot alone (the rolling hips held at
    0 by their position loops) rolls the free trunk over within seconds (1.1 s before it)."""
    import scalf_energy_ros.physics.twin as twin_module

    class Off:                           # the reactive layer taken out: the bus's trot as sent
        def __init__(self, *args, **kw):
            pass

        def command(self, t, trunk, contact, theta, cmd):
            return cmd

        def stance_torque(self, trunk, contact, theta_dot, torque):
            pass

    monkeypatch.setattr(twin_module, "BalanceController", Off)
    run = run_twin(robot, physics.replace(base="free"), gait, "paper", 8.0)
    assert run.fell is not None and "roll" in run.fell and run.fall_time < 5.0


def test_the_stance_legs_share_the_roll_moment_with_the_trunk_s_sign(robot, physics):
    """The stance rolling hips apply -M about x to the trunk (a joint on a left leg turns about
    +x, on a right one about -x; the trunk gets the reaction), M = k phi + d phi_dot; the swing
    legs' feet are placed by the lateral velocity, through the trunk's roll."""
    import math
    from scalf_energy_ros.physics.balance import BalanceController, TrunkState
    g = physics.balance
    side = np.array([-1.0, 1.0, -1.0, 1.0])                       # rf, lf, rh, lh
    ctl = BalanceController(g, side, [1, 1, -1, -1], [k.leg for k in robot.leg_kinds],
                            centre_height_offset=robot.foot_radius - robot.hip_offset_z,
                            gravity=robot.gravity)
    roll = 0.01
    rot = np.array([[1, 0, 0], [0, math.cos(roll), -math.sin(roll)],
                    [0, math.sin(roll), math.cos(roll)]])
    trunk = TrunkState(rot, [1.0, 0.1, 0.0], [0.2, 0.0, 0.0])
    assert trunk.roll == pytest.approx(roll) and trunk.lateral_velocity == pytest.approx(0.1)
    contact = np.array([True, False, False, True])                # RF and LH in stance
    theta = robot.with_all_joints(np.tile([-0.6, 1.2], (4, 1)))
    cmd = JointCommand(0.0, theta.copy(), np.zeros_like(theta), np.zeros_like(theta))
    placed = ctl.command(0.0, trunk, contact, theta, cmd)
    tau = np.zeros_like(theta)
    ctl.stance_torque(trunk, contact, np.zeros_like(theta), tau)
    moment = g.roll_stiffness * roll + g.roll_damping * 0.2
    on_trunk = -(side * tau[:, 0])[contact].sum()
    assert on_trunk == pytest.approx(-moment)
    assert np.all(tau[~contact, 0] == 0.0)
    # swing feet placed towards the lateral velocity (+y): the left leg abducts, the right one
    # adducts, both less the trunk's roll
    assert placed.position[1, 0] > 0 > placed.position[2, 0]
    np.testing.assert_array_equal(placed.position[contact], theta[contact])
    np.testing.assert_array_equal(placed.position[:, 1:], theta[:, 1:])


def test_the_swing_feet_go_to_the_lateral_capture_point(robot, physics):
    """y = v_y sqrt(z_c / g) + k_v v_y, z_c the trunk centre's height over the feet (the legs'
    mean hip-to-foot height, the hips' depth and the foot's radius); ``raibert`` keeps the law
    of before, y = v_y T_st / 2 + k_v v_y."""
    from dataclasses import replace
    from scalf_energy_ros.physics.balance import BalanceController
    offset = robot.foot_radius - robot.hip_offset_z
    legs_ = [k.leg for k in robot.leg_kinds]
    for law, k_v in (("capture_point", 0.0), ("capture_point", 0.1), ("raibert", 0.2)):
        gains = replace(physics.balance, foot_placement=law, lateral_velocity_gain=k_v)
        ctl = BalanceController(gains, [-1, 1, -1, 1], [1, 1, -1, -1], legs_, stance_time=0.4,
                                centre_height_offset=offset, gravity=robot.gravity)
        lead = (math.sqrt((0.6 + offset) / robot.gravity) if law == "capture_point" else 0.2)
        assert ctl.placement(0.3, 0.6) == pytest.approx(0.3 * (lead + k_v), rel=1e-12)


def test_the_strides_steer_the_heading_back(robot, physics):
    """Turned right by 0.1 rad, the right legs step longer and the left ones shorter by
    k_s 0.1 (and the yaw rate's share): each leg's commanded foot x in its hip frame is the
    bus's stretched by 1 - side s, at every leg, stance or swing; at no heading error and no
    yaw rate the bus's command passes unchanged where no foot swings."""
    from scalf_energy_ros.model.equations.kinematics import forward_kinematics
    from scalf_energy_ros.physics.balance import STRIDE_LIMIT, BalanceController, TrunkState
    from scalf_energy_ros.physics.controller import JointCommand
    from scalf_energy_ros.monitor.schedule import GaitSchedule
    g = physics.balance
    assert g.stride_yaw_gain == 0.5 and g.stride_yaw_rate_gain == 0.1 and g.yaw_gain == 0.0
    side = [-1.0, 1.0, -1.0, 1.0]                                    # rf, lf, rh, lh
    legs_ = [k.leg for k in robot.leg_kinds]
    state = GaitSchedule(robot, gait_of(robot), "trunk", 0.0).state_at(np.array([0.1]))
    cmd = JointCommand(0.1, state.theta[0], state.theta_dot[0], state.torque[0])
    x0 = forward_kinematics(robot.leg, cmd.position[:, -2], cmd.position[:, -1])[0]

    def steered(yaw, yaw_rate):
        ctl = BalanceController(g, side, [1, 1, -1, -1], legs_, centre_height_offset=0.17,
                                gravity=robot.gravity, knees=[k.knee for k in robot.leg_kinds])
        ctl.heading = 0.0
        c, s_ = math.cos(yaw), math.sin(yaw)
        trunk = TrunkState([c, -s_, 0, s_, c, 0, 0, 0, 1], [1.0, 0, 0], [0, 0, yaw_rate])
        return ctl.command(0.1, trunk, [True] * 4, cmd.position, cmd)

    out = steered(-0.1, 0.2)
    stretch = 0.5 * 0.1 - 0.1 * 0.2
    x = forward_kinematics(robot.leg, out.position[:, -2], out.position[:, -1])[0]
    np.testing.assert_allclose(x, x0 * (1.0 - np.array(side) * stretch), rtol=1e-12)
    np.testing.assert_array_equal(out.position[:, 0], cmd.position[:, 0])   # the stance hips
    np.testing.assert_array_equal(out.velocity, cmd.velocity)
    assert steered(0.0, 0.0) is cmd
    far = steered(-3.0, 0.0)                                         # held at the limit
    x = forward_kinematics(robot.leg, far.position[:, -2], far.position[:, -1])[0]
    np.testing.assert_allclose(x, x0 * (1.0 - np.array(side) * STRIDE_LIMIT), rtol=1e-12)
    # hind knees that bend backward keep their branch (Eq. 2-3's knee = -1)
    from scalf_energy_ros.model.equations.kinematics import inverse_kinematics
    knees = [1.0, 1.0, -1.0, -1.0]
    pos = cmd.position.copy()
    fx, fz = forward_kinematics(robot.leg, pos[:, -2], pos[:, -1])
    pos[2:, -2], pos[2:, -1] = inverse_kinematics(robot.leg, fx[2:], fz[2:], knee=-1.0)
    ctl = BalanceController(g, side, [1, 1, -1, -1], legs_, centre_height_offset=0.17,
                            gravity=robot.gravity, knees=knees)
    ctl.stride(pos, 0.05)
    assert (pos[2:, -1] < 0).all() and (pos[:2, -1] > 0).all()
    x, z = forward_kinematics(robot.leg, pos[:, -2], pos[:, -1])
    np.testing.assert_allclose(x, fx * (1.0 - np.array(side) * 0.05), rtol=1e-12)
    np.testing.assert_allclose(z, fz, rtol=1e-12)


def gait_of(robot):
    from scalf_energy_ros.model.description.config import gait_from_params
    return gait_from_params(load_params())


def test_a_config_of_before_the_strides_steers_by_the_feet_alone(tmp_path, physics):
    """A config without ``stride_yaw_gain`` and ``stride_yaw_rate_gain`` gets 0 (the law of
    before them); a negative or non-finite gain is refused by the one range rule."""
    params = dict(load_params())
    for name in ("stride_yaw_gain", "stride_yaw_rate_gain"):
        params.pop(f"physics.balance.{name}")
    old = physics_from_params(params).balance
    assert (old.stride_yaw_gain, old.stride_yaw_rate_gain) == (0.0, 0.0)
    for bad in (-0.5, float("nan"), "fast"):
        with pytest.raises(ConfigError, match="stride_yaw_gain"):
            physics_from_params({**load_params(), "physics.balance.stride_yaw_gain": bad})


@pytest.mark.slow     # two 10 s walks on the free base
def test_the_strides_keep_a_long_cycle_from_crabbing(robot, gait, physics):
    """β 0.55, T 0.8 s at 1 m/s on the free base: steered by the feet's lateral offsets alone
    (``yaw_gain`` 0.2, the law until 2026-12-25) the robot settled into a crab, turned and
    walking sideways; steered by its strides it walks straight at the speed asked."""
    from dataclasses import replace
    from scalf_energy_ros.model.equations.support import step_length_for
    free = physics.replace(base="free")
    g = gait.replace(duty_cycle=0.55, gait_cycle=0.8)
    g = g.replace(step_length=float(step_length_for(robot, "trunk", 1.0, 0.8, 0.55,
                                                    g.standing_height)))
    old = free.replace(balance=replace(free.balance, yaw_gain=0.2, stride_yaw_gain=0.0,
                                       stride_yaw_rate_gain=0.0))
    drift = {}
    for name, p in (("strides", free), ("feet alone", old)):
        run = run_twin(robot, p, g, "trunk", 10.0)
        assert run.fell is None, name
        late = run.body_t >= 4.0
        v = run.body_velocity[late]
        drift[name] = (float(v[:, 0].mean()), float(v[:, 1].mean()))
    assert drift["feet alone"][1] < -0.15 and drift["feet alone"][0] < 0.93
    assert abs(drift["strides"][1]) < 0.03 and drift["strides"][0] > 0.97


@pytest.mark.parametrize("stance_time", [0.2, 0.3, 0.45, 0.5, 0.65, 0.8])
def test_the_capture_point_damps_the_sway_at_every_stance_time(stance_time):
    """The linear inverted pendulum's lateral velocity over one stance, with the feet placed
    a v to its side: v -> v (cosh(w T) - a w sinh(w T)). The capture point's factor is
    exp(-w T), in (0, 1) at any stance; Raibert's (k_v 0.2 s) leaves (-1, 1) above 0.446 s,
    where the long stances swayed and crabbed (docs/physics.md)."""
    w = math.sqrt(9.81 / 0.77)                       # SCalf's trunk centre over its feet
    factor = {a: math.cosh(w * stance_time) - a * w * math.sinh(w * stance_time)
              for a in (1 / w, stance_time / 2 + 0.2)}
    assert factor[1 / w] == pytest.approx(math.exp(-w * stance_time))
    assert 0 < factor[1 / w] < 1
    raibert = factor[stance_time / 2 + 0.2]
    assert (abs(raibert) < 1) == (stance_time < 0.45), raibert


@pytest.mark.slow    # two 10 s twin walks
def test_a_long_stance_walks_free_at_the_capture_point_as_it_swayed_before(robot, physics):
    """beta 0.55, T 1.0 s at 0.6 m/s (a stance of 0.55 s): Raibert's placement let the trunk
    sway and crab, 2.7 x the rig's prediction; the capture point walks it near the rig's cost
    (1.19 x on 2026-12-25), with a fraction of the rolling hips' work. Both steered as they
    did then, by the swing feet's lateral offsets (``yaw_gain`` 0.2, no stride steering)."""
    from dataclasses import replace
    from scalf_energy_ros.model.description.params import Gait
    gait = Gait(0.6 * 0.55 * 1.0, 1.0, 0.08, 0.6, 0.55)
    joules, hips = {}, {}
    for law, k_v in (("capture_point", 0.0), ("raibert", 0.2)):
        free = physics.replace(base="free", balance=replace(
            physics.balance, foot_placement=law, lateral_velocity_gain=k_v, yaw_gain=0.2,
            stride_yaw_gain=0.0, stride_yaw_rate_gain=0.0))
        run = run_twin(robot, free, gait, "trunk", 10.0)
        assert run.fell is None, law
        steps = process_batch(robot, run.t, run.length, run.force).energy_steps.sum(0)
        metres = float(run.body_position[-1, 0] - run.body_position[0, 0])
        joules[law], hips[law] = steps.sum() / metres, steps[:, 0].sum() / steps.sum()
    assert joules["capture_point"] < 0.6 * joules["raibert"], joules
    assert hips["capture_point"] < 0.5 * hips["raibert"], hips


def test_an_unknown_foot_placement_is_a_config_error(physics):
    from dataclasses import replace
    with pytest.raises(ConfigError, match="foot_placement must be one of"):
        physics.replace(balance=replace(physics.balance, foot_placement="hop"))


def test_a_config_of_before_the_foot_placement_says_what_to_add(tmp_path):
    """A complete config written before foot_placement existed (a calibrated.yaml of then):
    one line and exit 2 that names the key and both choices, not a law picked for it."""
    text = (REPO / "config" / "scalf.yaml").read_text()
    old = "\n".join(line for line in text.splitlines() if "foot_placement:" not in line)
    (tmp_path / "old.yaml").write_text(old)
    with pytest.raises(ConfigError, match="add 'foot_placement: capture_point'"):
        physics_from_params(load_params(tmp_path / "old.yaml"))
    r = cli("simulate", "--free-base", "--duration", "1", "--config", tmp_path / "old.yaml",
            "--out", tmp_path / "out")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "foot_placement" in r.stderr and not (tmp_path / "out").exists()


def test_a_config_of_before_the_foot_moved_says_where_it_went(tmp_path):
    """The foot's radius was the twin's (physics.foot_radius) until 2026-12-25; the model's
    velocity law reads it now, as robot.foot_radius. A config of before, or one that gives
    both, is one line and exit 2 for the model's commands and the twin's alike, never read
    with one of the two values ignored."""
    text = (REPO / "config" / "scalf.yaml").read_text()
    lines = text.splitlines()
    robot_line = next(ln for ln in lines if ln.strip().startswith("foot_radius:"))
    old = [ln for ln in lines if ln != robot_line]
    at = next(i for i, ln in enumerate(old) if ln.strip().startswith("foot_friction:"))
    old.insert(at, robot_line)                             # back under physics:
    (tmp_path / "old.yaml").write_text("\n".join(old))
    both = lines[:]
    both.insert(next(i for i, ln in enumerate(both) if ln.strip().startswith("foot_friction:")),
                robot_line)
    (tmp_path / "both.yaml").write_text("\n".join(both))
    for name in ("old.yaml", "both.yaml"):
        with pytest.raises(ConfigError, match="'physics.foot_radius' is now 'robot.foot_radius'"):
            physics_from_params(load_params(tmp_path / name))
        for args in (["predict"], ["simulate", "--duration", "1", "--out", tmp_path / "out"]):
            r = cli(*args, "--config", tmp_path / name)
            assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
            assert "robot.foot_radius" in r.stderr and not (tmp_path / "out").exists()


def test_the_foot_radius_range(tmp_path, robot, physics, gait):
    """robot.foot_radius lies in [0, 0.1] m: 0 is a point foot, for which the trunk model's
    law is the level models' S / (beta T); the twin's sphere needs a radius > 0."""
    from scalf_energy_ros.model.description.config import robot_from_params
    from scalf_energy_ros.model.equations.support import law_velocity, step_length_for
    from scalf_energy_ros.physics.params import check_against
    params = dict(load_params(None))
    for bad in (-0.01, 0.5, float("nan")):
        with pytest.raises(ConfigError, match="robot.foot_radius"):
            robot_from_params({**params, "robot.foot_radius": bad})
    point = robot_from_params({**params, "robot.foot_radius": 0.0})
    assert float(law_velocity(point, "trunk", gait)) == float(gait.stance_velocity())
    assert float(step_length_for(point, "trunk", 1.0, 0.5, 0.5, 0.6)) == 0.25
    with pytest.raises(ConfigError, match="needs a radius > 0"):
        check_against(point, physics)
    check_against(robot, physics)


def test_push_and_free_base_rules_are_one_line_and_exit_2(tmp_path):
    for args, words in ((["--push-lateral", "30"], "the rig holds it"),
                        (["--free-base", "--push-lateral", "nan"], "finite impulse"),
                        (["--free-base", "--push-lateral", "1e9"], "at most 1000 N s"),
                        (["--free-base", "--config", str(REPO / "config" / "variant.yaml")],
                         "needs a rolling hip")):
        r = cli("simulate", "--duration", "1", "--out", tmp_path / "out", *args)
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, (args, r.stderr)
        assert words in r.stderr, (args, r.stderr)
        assert not (tmp_path / "out").exists()          # refused before anything is written


def test_the_twin_s_contacts_are_its_feet_on_the_ground(robot, physics, gait):
    from scalf_energy_ros.monitor.schedule import GaitSchedule
    free = Twin(robot, physics.replace(base="free"), standing=gait.standing_height)
    theta = GaitSchedule(robot, gait, "paper", 0.0).state_at(np.array([0.0])).theta[0]
    free.reset(theta)                                 # the feet at z = -H0: on the ground
    free.command = JointCommand(0.0, theta, np.zeros_like(theta), np.zeros_like(theta))
    for k in range(300):                              # 0.3 s standing on its four feet
        free.tick(k / physics.control_rate)
    assert free.contacts().all()
    assert np.all(free.foot_forces()[:, 2] > 100.0)
    free.data.qpos[2] += 0.5                          # lifted clear of the ground
    mujoco.mj_forward(free.model, free.data)
    assert not free.contacts().any()


@pytest.mark.slow    # a twin walk: over the fast lane's 2 s
def test_the_free_base_stands_until_the_bus_commands_then_walks(robot, gait, physics):
    """As scalf_physics_sim runs it: standing on the gait's first pose until the first setpoint
    (2 s here; the demo's twin waits as long for its publisher), then the bus's trot. It stands
    on its joints' position loops, four feet down (under the balance controller's free stance
    hips the legs splayed and the trunk fell sideways at 0.9 s, in every demo --free-base run),
    and the balance controller takes over with the walk."""
    from scalf_energy_ros.monitor.schedule import GaitSchedule
    free = Twin(robot, physics.replace(base="free"), standing=gait.standing_height)
    schedule = GaitSchedule(robot, gait, "paper", 0.0)
    first = schedule.state_at(np.array([0.0]))
    free.reset(first.theta[0])
    free.command = JointCommand(-math.inf, first.theta[0], np.zeros_like(first.theta[0]),
                                first.torque[0])
    rate, wait = physics.control_rate, 2.0
    for k in range(int(wait * rate)):
        free.tick(k / rate)
        assert free.contacts().all() and free.fallen() is None, k
    assert abs(free.trunk_state().roll) < 0.1
    x0 = free.body().position[0]
    n = int(3.0 * rate)
    t = wait + np.arange(n) / rate
    walk = schedule.state_at(t - wait)
    for k in range(n):
        if k % 2 == 0:                                   # the publisher's 500 Hz
            free.setpoints.add(JointCommand(float(t[k]), walk.theta[k], walk.theta_dot[k],
                                            walk.torque[k]))
        free.tick(float(t[k]))
        assert free.fallen() is None, t[k]
    assert (free.body().position[0] - x0) / 3.0 > 0.5 * float(gait.stance_velocity())


def test_a_fallen_twin_is_set_on_its_feet_where_it_lies(robot, gait, physics):
    """stand_up: upright on its heading, at rest, its position over the ground kept (the
    odometry does not jump), its joints at the setpoint; it then stands."""
    from scalf_energy_ros.monitor.schedule import GaitSchedule
    from scalf_energy_ros.physics.twin import roll_pitch
    free = Twin(robot, physics.replace(base="free"), standing=gait.standing_height)
    theta = GaitSchedule(robot, gait, "paper", 0.0).state_at(np.array([0.0])).theta[0]
    free.reset(theta)
    d = free.data
    d.qpos[0:3] = (2.0, -1.0, 0.3)                     # lying on its side, 2 m on
    d.qpos[3:7] = (math.cos(0.7), math.sin(0.7), 0.0, 0.0)
    mujoco.mj_forward(free.model, free.data)
    assert free.fallen() is not None
    free.stand_up(theta)
    body = free.body()
    assert body.position[:2] == pytest.approx([2.0, -1.0]) and free.fallen() is None
    assert max(map(abs, roll_pitch(body.quaternion))) < 1e-12
    assert np.all(d.qvel == 0.0)
    free.command = JointCommand(0.0, theta, np.zeros_like(theta), np.zeros_like(theta))
    for k in range(500):
        free.tick(k / physics.control_rate)
    assert free.fallen() is None


@pytest.mark.slow
def test_physics_sweep_on_the_free_base_measures_the_free_twin(tmp_path):
    """``sweep --measure physics --free-base``: each gait walked free, as ``simulate
    --free-base`` walks it (same seed, same duration: the same energy to 1e-9)."""
    r = cli("sweep", "--param", "duty_cycle", "--values", "0.5", "--measure", "physics",
            "--free-base", "--duration", "4", "--start-time", "1700000000", "--json")
    assert r.returncode == 0, r.stderr
    row, = json.loads(r.stdout)
    assert row["feasible"] and row["fell"] is None
    s = cli("simulate", "--free-base", "--duration", "4", "--start-time", "1700000000",
            "--out", str(tmp_path / "one"), "--json")
    assert s.returncode == 0, s.stderr
    one = json.loads(s.stdout)
    # the rolling hips' work is counted: 4.8 % of these 4 s (the start's transient in them),
    # against 0.03 % that the sensors' noise reads on the rig's held hips
    assert one["twin"]["base"] == "free" and one["rolling_hip_share"] > 0.01
    assert row["measured_energy_cost_j_per_m"] == pytest.approx(
        one["measured_energy_cost_j_per_m"], rel=1e-9)


@pytest.mark.slow    # a twin walk
def test_the_twin_energy_tool_splits_the_reference_leg_as_the_model_does():
    """tools/twin_energy.py (docs/physics.md): the split by phase and by tenth adds up to the
    total, on both sides, and the trunk's mass reaches the model."""
    import re
    out = {}
    for mass in ("200", "174.64"):
        r = subprocess.run([sys.executable, str(REPO / "tools" / "twin_energy.py"), "--seconds",
                            "2.5", "--cycles", "2", "--trunk-mass", mass],
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        total = re.search(r"twin ([\d.]+) J .* model ([\d.]+) J", r.stdout)
        parts = [tuple(map(float, m)) for m in re.findall(r"per cycle, twin/model J: ([\d.]+)/([\d.]+)",
                                                          r.stdout)]
        tenths = [tuple(map(float, m)) for m in re.findall(r"\d\.\d-\d\.\d:\s+([\d.]+) /\s+([\d.]+)",
                                                           r.stdout)]
        twin, model = float(total[1]), float(total[2])
        assert len(parts) == 2 and len(tenths) == 10, r.stdout
        for side, value in ((0, twin), (1, model)):      # each part printed to 0.1 J a cycle
            assert sum(p[side] for p in parts) * 2 == pytest.approx(value, abs=2 * 2 * 0.05 + 0.05)
            assert sum(p[side] for p in tenths) * 2 == pytest.approx(value, abs=10 * 2 * 0.05 + 0.05)
        out[mass] = model
    assert out["174.64"] < out["200"]


@pytest.mark.parametrize("args, words", [
    (["--trunk-mass", "nan"], "'robot.body_mass' must be finite"),
    (["--kd", "-1"], "physics.kp and physics.kd must be finite and >= 0"),
    (["--support", "bogus"], "must be one of"),
    (["--cycles", "40"], "do not fit in --seconds"),
])
def test_the_twin_energy_tool_refuses_bad_input(args, words):
    r = subprocess.run([sys.executable, str(REPO / "tools" / "twin_energy.py"), *args],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and words in r.stderr, r.stderr


@pytest.mark.parametrize("user_gl", [None, "glfw"])
def test_mujoco_is_imported_without_opengl_and_the_environment_is_left_alone(user_gl):
    """The twin never renders: MuJoCo comes without its GL context (no GLFW, no subprocess
    asking for its version) unless the user's MUJOCO_GL asks; the variable is not left set."""
    import os
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    if user_gl:
        env["MUJOCO_GL"] = user_gl
    code = ("import os, sys; from scalf_energy_ros.physics.twin import import_mujoco; "
            "m = import_mujoco(); print(os.environ.get('MUJOCO_GL'), 'glfw' in sys.modules, "
            "m.MjModel is not None)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       cwd=REPO, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ([user_gl, "True", "True"] if user_gl else ["None", "False", "True"])


@pytest.mark.slow     # a fall within a cycle, then an 8 s walk, on the free base
def test_a_start_ramp_walks_the_long_flight_trot_that_a_full_stride_start_falls_in(
        robot, gait, physics, tmp_path):
    """β 0.45, T 1.0 s at 1 m/s on the free base: thrown into its full stride from standing the
    trunk is pushed sideways in the first stance and falls within a cycle (the grid's two
    falls, docs/physics.md); with the stride grown over two cycles (``start_cycles``) it walks,
    at the law's speed once the ramp is over. Its bag announces the ramp, so the analysis
    reads the walk the twin followed."""
    from rosbags.highlevel import AnyReader
    from scalf_energy_ros.bag.typestore import typestore
    from scalf_energy_ros.model.equations.support import law_velocity, step_length_for
    from scalf_energy_ros.physics.measure import measure_gait
    free = physics.replace(base="free")
    g = gait.replace(duty_cycle=0.45, gait_cycle=1.0)
    g = g.replace(step_length=float(step_length_for(robot, "trunk", 1.0, 1.0, 0.45,
                                                    g.standing_height)))
    thrown = run_twin(robot, free, g, "trunk", 3.0)
    assert thrown.fell is not None and thrown.fall_time < g.gait_cycle, thrown.fall_time
    run, summary = measure_gait(robot, free, g, "trunk", 8.0, tmp_path / "bag", start=1.8e9,
                                start_cycles=2.0)
    assert run.fell is None and run.meta["start_cycles"] == 2.0
    late = run.body_t >= 3.0
    x = run.body_position[late, 0]
    v = (x[-1] - x[0]) / (run.body_t[late][-1] - run.body_t[late][0])
    assert v == pytest.approx(float(law_velocity(robot, "trunk", g)), rel=0.05)
    assert abs(run.body_velocity[late, 1].mean()) < 0.1
    with AnyReader([tmp_path / "bag"], default_typestore=typestore()) as reader:
        msgs = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(
            [c for c in reader.connections if c.topic.endswith("gait_parameters")])]
    assert len(msgs) == 1 and msgs[0].blend_duration == pytest.approx(2.0)
    assert summary["steady_cycles"] >= 3 and summary["steady_velocity_m_s"] == pytest.approx(
        float(law_velocity(robot, "trunk", g)), rel=0.05)
