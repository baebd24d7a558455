"""The robot is data: the second robot of config/variant.yaml (legs fl/fr/hl/hr, no rf, hind
legs shorter and lighter with their knees bent backward) through the model, the tools and
the twin; what the model does not cover is refused with one line."""
import json
import subprocess
import sys

import numpy as np
import pytest

from conftest import REPO
from scalf_energy_ros.model.equations import kinematics, legs
from scalf_energy_ros.model.description.config import load_params, robot_from_params
from scalf_energy_ros.model.prediction.energy import predict_energy
from scalf_energy_ros.model.errors import ConfigError
from scalf_energy_ros.model.prediction.robot_model import robot_state
from scalf_energy_ros.model.prediction.energy import cycle_quadrature

VARIANT = REPO / "config" / "variant.yaml"


@pytest.fixture(scope="module")
def variant():
    return robot_from_params(load_params(VARIANT))


def test_the_variant_is_described_by_its_config(variant):
    assert variant.leg_names == ("fl", "fr", "hl", "hr") and "rf" not in variant.leg_names
    assert variant.reference_leg == "fl" and not variant.uniform
    front, hind = variant.leg_kinds[0], variant.leg_kinds[2]
    assert variant.leg_kinds[1] is front and variant.leg_kinds[3] is hind
    assert (front.knee, hind.knee) == (1.0, -1.0)
    assert hind.leg.thigh_length < front.leg.thigh_length
    assert hind.leg.shank_mass < front.leg.shank_mass
    assert hind.leg.hip_length == front.leg.hip_length      # not overridden: the front's
    assert variant.actuator_names[0] == "fl_hip_cylinder"


def test_a_backward_knee_reaches_the_same_foot_on_the_other_branch(variant):
    hind = variant.leg_kinds[2].leg
    x, z = np.array([0.1, -0.05, 0.0]), np.array([-0.55, -0.6, -0.65])
    for knee in (1.0, -1.0):
        t1, t2 = kinematics.inverse_kinematics(hind, x, z, knee=knee)
        fx, fz = kinematics.forward_kinematics(hind, t1, t2)
        np.testing.assert_allclose(fx, x, atol=1e-12)
        np.testing.assert_allclose(fz, z, atol=1e-12)
        assert np.all(knee * t2 > 0)


def test_legs_that_differ_differ_and_the_shortcut_of_equal_legs_holds(variant, gait):
    """Per-leg energy of the variant by the model's representative legs (one of each pair of
    legs that repeat each other half a cycle apart) equals the brute force over all four."""
    pred = predict_energy(variant, gait, "physical")
    e = pred.leg_energy
    assert e[0] == pytest.approx(e[1], rel=1e-12) and e[2] == pytest.approx(e[3], rel=1e-12)
    assert abs(e[2] / e[0] - 1) > 0.01                     # the hind legs are not the front's
    phase, weight = cycle_quadrature(variant, gait, 2000)
    state = robot_state(variant, gait, phase, "physical")
    power = (np.abs(state.torque * state.theta_dot)
             + variant.friction.power_of_velocity(state.cylinder_velocity)).sum(-1)
    brute = (power * weight[:, None]).sum(0) * gait.gait_cycle
    np.testing.assert_allclose(e, brute, rtol=1e-9)
    # the cylinders of the backward knees stay inside their strokes and pull and push as the
    # front ones do (a signed moment arm: power balance tau theta' = -f x_p')
    assert legs.length_in_range(variant, state.cylinder_length).all()
    np.testing.assert_allclose(state.torque * state.theta_dot,
                               -state.cylinder_force * state.cylinder_velocity, rtol=1e-9,
                               atol=1e-9)


def test_the_sensor_path_reads_the_variants_cylinders_back_to_its_angles(variant, gait):
    phase, _ = cycle_quadrature(variant, gait, 400)
    state = robot_state(variant, gait, phase, "physical")
    theta = legs.joint_angles(variant, state.cylinder_length)
    np.testing.assert_allclose(theta, state.theta, atol=1e-9)
    tau = state.cylinder_force * legs.signed_moment_arm(variant, state.cylinder_length)
    np.testing.assert_allclose(tau, state.torque, atol=1e-6)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "scalf_energy_ros.cli", *args,
                           "--config", str(VARIANT)], capture_output=True, text=True,
                          timeout=300, cwd=REPO)


def _run(capsys, *args) -> str:
    """``scalf-energy ARGS --config config/variant.yaml`` in this process; its stdout."""
    from scalf_energy_ros.cli.main import main
    assert main([*args, "--config", str(VARIANT)]) == 0, capsys.readouterr().err
    return capsys.readouterr().out


@pytest.mark.slow
def test_predict_sweep_and_optimize_run_on_the_variant(capsys, monkeypatch):
    out = json.loads(_run(capsys, "predict", "--json"))
    assert out["reference_leg"] == "fl" and "fl_total_energy_j" in out
    assert set(out["legs"]) == {"fl", "fr", "hl", "hr"}
    assert out["support_model"] == "trunk"
    rows = json.loads(_run(capsys, "sweep", "--param", "duty_cycle", "--values", "0.4,0.5,0.6",
                           "--json"))
    assert [row["feasible"] for row in rows] == [True] * 3
    import functools
    from scalf_energy_ros.studies import optimize
    monkeypatch.setattr(optimize, "optimize_gait",        # the search on a small budget
                        functools.partial(optimize.optimize_gait, maxiter=15))
    best = json.loads(_run(capsys, "optimize", "--velocity", "0.8", "--json"))
    assert 0 < best["energy_cost_j_per_m"] < out["energy_cost_j_per_m"]


@pytest.mark.parametrize("edit, words", [
    ({"robot.leg_names": ["a", "b", "c", "d", "e", "f"],
      "robot.phase_offsets": [0.0] * 6}, "6 legs"),
    ({"robot.joint_names": ["hip_roll", "hip_pitch", "knee_pitch"]},
     "must have 3 values, one per joint of robot.joint_names"),
    ({"robot.reference_leg": "rf"}, "reference_leg 'rf' is not one of"),
    ({"robot.knees": ["forward", "sideways", "forward", "forward"]}, "robot.knees"),
    ({"robot.hind.leg.foot_length": 0.1}, "robot.hind.leg.foot_length: no such parameter"),
    ({"robot.front_legs": ["fl", "xx"]}, "robot.front_legs"),
    ({"robot.phase_offsets": [0.0, 0.5, 0.25, 0.0]}, "pairs of equal phase offset"),
])
def test_what_the_model_does_not_cover_is_one_line(edit, words):
    params = load_params(VARIANT)
    params.update(edit)
    with pytest.raises(ConfigError, match=words):
        robot_from_params(params)


def test_a_hexapod_config_is_one_error_line_and_exit_2(tmp_path):
    text = VARIANT.read_text().replace("leg_names: [fl, fr, hl, hr]",
                                       "leg_names: [fl, fr, ml, mr, hl, hr]")
    bad = tmp_path / "hexapod.yaml"
    bad.write_text(text)
    r = subprocess.run([sys.executable, "-m", "scalf_energy_ros.cli", "predict", "--config",
                        str(bad)], capture_output=True, text=True, timeout=120, cwd=REPO)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.count("\n") == 1 and "6 legs" in r.stderr and "hexapod" in r.stderr


@pytest.mark.slow
def test_simulate_on_the_variant_and_analyze_its_bag(tmp_path):
    """The twin walks the variant; its bag analyses to the same energy cost, and the measured
    cost is within 40 % of the model's (SCalf's test's bound)."""
    pytest.importorskip("mujoco")
    r = _cli("simulate", "--out", str(tmp_path), "--duration", "6", "--json")
    assert r.returncode == 0, r.stderr
    sim = json.loads(r.stdout)
    measured = sim["measured_energy_cost_j_per_m"]
    assert not sim["fell"] and abs(sim["measured_over_predicted"] - 1) < 0.4
    r = _cli("analyze", str(tmp_path / "bag"), "--json")
    assert r.returncode == 0, r.stderr
    report = json.loads(r.stdout)
    assert set(report["legs"]) == {"fl", "fr", "hl", "hr"}
    assert report["summary"]["energy_cost_j_per_m"] == pytest.approx(measured, rel=1e-6)


def _monitor_estimate(probe, domain, params_file, robot, gait):
    """The energy monitor started with ``--params-file params_file`` alone, told ``gait``:
    its last estimate that carries the gait's prediction."""
    from ros_harness import NodeProcess
    from scalf_energy_msgs.msg import EnergyEstimate, GaitParameters
    from scalf_energy_ros.monitor.schedule import GaitSegment
    from scalf_energy_ros.nodes.gait_msgs import segment_to_msg
    from scalf_energy_ros.nodes.qos import qos_for
    energy = probe.collect(EnergyEstimate, "scalf/energy")
    pub = probe.node.create_publisher(GaitParameters, "scalf/gait_parameters",
                                      qos_for("scalf/gait_parameters"))
    with NodeProcess("energy_monitor", domain, params_file=params_file) as mon:
        pub.publish(segment_to_msg(GaitSegment(gait, "physical", 0.0, 0.0), 0.0, robot=robot))
        probe.wait_for(lambda: any(m.predicted_energy_cost > 0 for _, m in energy), 60,
                       "an estimate with the gait's prediction", [mon])
    return [m for _, m in energy if m.predicted_energy_cost > 0][-1]


@pytest.mark.ros
def test_a_node_takes_the_variant_from_its_params_file(domain, probe, gait):
    """`--params-file config/variant.yaml` alone (the installed config is SCalf's): the energy
    monitor names the variant's legs and predicts with its hind legs, parameters the installed
    config does not have (robot.hind.*, robot.knees) included."""
    variant = robot_from_params(load_params(VARIANT))
    expected = float(predict_energy(variant, gait, "physical").energy_cost)
    scalf = float(predict_energy(robot_from_params(load_params()), gait, "physical").energy_cost)
    assert abs(expected / scalf - 1) > 0.01                 # the two robots are told apart
    last = _monitor_estimate(probe, domain, VARIANT, variant, gait)
    assert list(last.leg_name) == ["fl", "fr", "hl", "hr"]
    assert last.predicted_energy_cost == pytest.approx(expected, rel=1e-9)


@pytest.mark.ros
def test_a_node_and_the_tools_type_a_params_file_alike(tmp_path, domain, probe, gait):
    """The same file, as ros2 param types it: `body_mass: 2e2` is a double to the node and to
    the tools (PyYAML alone reads it as text), and a quoted "200.0" is text to both, refused
    by both in one line (test_config.py has the tools' side in detail)."""
    from ros_harness import NodeProcess
    text = (REPO / "config" / "scalf.yaml").read_text()
    assert "      body_mass: 200.0 " in text
    plain, quoted = tmp_path / "plain.yaml", tmp_path / "quoted.yaml"
    plain.write_text(text.replace("      body_mass: 200.0 ", "      body_mass: 2e2 ", 1))
    quoted.write_text(text.replace("      body_mass: 200.0 ", '      body_mass: "200.0" ', 1))
    robot = robot_from_params(load_params(plain))
    expected = float(predict_energy(robot, gait, "physical").energy_cost)
    last = _monitor_estimate(probe, domain, plain, robot, gait)
    assert last.predicted_energy_cost == pytest.approx(expected, rel=1e-9)
    with NodeProcess("energy_monitor", domain, params_file=quoted) as mon:
        assert mon.proc.wait(timeout=60) == 2
        said = [ln for ln in mon.output().splitlines() if "robot.body_mass" in ln]
    assert said and "must be a number" in said[0], mon.output()
    r = subprocess.run([sys.executable, "-m", "scalf_energy_ros.cli", "predict", "--config",
                        str(quoted)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.strip().splitlines() == [
        "scalf-energy: error: parameter 'robot.body_mass' must be a number, not '200.0'"]
