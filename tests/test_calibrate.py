"""``scalf-energy calibrate``: the trunk's mass from the foot forces of the twin's own bags.

The twin's bags are what the robot would record (its cylinder lengths and forces come out of
MuJoCo, not of the model); the payload twin carries 30 kg more than the config says.
"""
from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
import yaml

from scalf_energy_ros.cli.main import main
from scalf_energy_ros.model.description.config import (gait_from_params, load_params,
                                                         robot_from_params)
from scalf_energy_ros.model.identification.ground_forces import ground_forces
from scalf_energy_ros.model.prediction.energy import cycle_quadrature
from scalf_energy_ros.model.prediction.robot_model import robot_state
from scalf_energy_ros.physics.measure import measure_gait
from scalf_energy_ros.physics.params import physics_from_params

PAYLOAD = 30.0
START = 1.8e9


@pytest.mark.parametrize("support", ["paper", "physical"])
def test_ground_forces_invert_eq16_on_the_models_own_motion(robot, gait, support):
    """Eq. 16 solved for F_G gives back the support model's foot forces from the model's own
    joint motion and torques, on every leg (swing legs: zero)."""
    for beta in (0.35, 0.5, 0.65):
        g = gait.replace(duty_cycle=beta)
        phase, _ = cycle_quadrature(robot, g, 600)
        s = robot_state(robot, g, phase, support)
        f = ground_forces(robot, s.theta, s.theta_dot, s.theta_ddot, s.torque)
        np.testing.assert_allclose(f, s.foot_force, atol=1e-6 * robot.weight)


def test_ground_forces_on_the_variant_robot(config_path):
    """The variant's hind knees bend the other way and its legs are of two kinds."""
    params = load_params(config_path.parent / "variant.yaml")
    robot, gait = robot_from_params(params), gait_from_params(params)
    phase, _ = cycle_quadrature(robot, gait, 600)
    s = robot_state(robot, gait, phase, "physical")
    f = ground_forces(robot, s.theta, s.theta_dot, s.theta_ddot, s.torque)
    np.testing.assert_allclose(f, s.foot_force, atol=1e-6 * robot.weight)


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    """Twin walks: the config's robot at two gaits, and the robot with a payload."""
    params = load_params()
    robot = robot_from_params(params)
    gait = gait_from_params(params)
    physics = physics_from_params(params)
    root = tmp_path_factory.mktemp("calibrate")
    out = {}
    loaded = dataclasses.replace(robot, body_mass=robot.body_mass + PAYLOAD)
    walks = {"nominal": (robot, gait, "/"),
             "nominal_b04": (robot, gait.replace(duty_cycle=0.4), "/"),
             "payload": (loaded, gait, "/"),
             "other_robot": (robot, gait, "/scalf2"), "short": (robot, gait, "/")}
    for name, (twin, g, ns) in walks.items():
        duration = 1.6 if name == "short" else 6.0
        run, _ = measure_gait(twin, physics, g, "paper", duration, root / name, start=START,
                              length_noise=1e-5, force_noise=20.0, seed=3)
        if ns != "/":
            import shutil
            from scalf_energy_ros.physics.recording import write_run_bag
            shutil.rmtree(root / name)
            write_run_bag(root / name, twin, run, START, namespace=ns)
        out[name] = root / name
    # the robot hung up: the same walk with the cylinders' forces read as nothing
    run, _ = measure_gait(robot, physics, gait, "paper", 6.0, root / "tmp", start=START)
    from scalf_energy_ros.physics.recording import write_run_bag
    write_run_bag(root / "hanging", robot, dataclasses.replace(run, force=np.zeros_like(run.force)),
                  START)
    out["hanging"] = root / "hanging"
    return out


def _calibrate(capsys, *args):
    code = main(["calibrate", *map(str, args)])
    cap = capsys.readouterr()
    return code, cap.out, cap.err


@pytest.mark.slow
def test_calibrate_finds_the_payload_and_writes_a_config(bags, tmp_path, capsys, robot):
    out = tmp_path / "cal"
    code, stdout, err = _calibrate(capsys, bags["payload"], "--out", out, "--json")
    assert code == 0, err
    d = json.loads(stdout)
    fitted = d["parameters"]["robot.body_mass"]
    assert fitted["start"] == robot.body_mass
    assert fitted["fitted"] == pytest.approx(robot.body_mass + PAYLOAD, abs=0.5)
    assert fitted["payload_kg"] == pytest.approx(PAYLOAD, abs=0.5)
    assert 0 < fitted["standard_error"] < 0.5
    assert set(d["not_identified"]) == {"robot.friction", "robot.hydraulics.leakage_flow",
                                        "support_model"}
    # the default leaves out the steady walk's settling cycles (and so any start ramp)
    from scalf_energy_ros.analysis.steady import SETTLE_CYCLES
    assert d["bags"][0]["cycles_used"] == d["bags"][0]["whole_cycles"] - SETTLE_CYCLES >= 7
    # the calibrated model is heavier: it predicts more, so measured/predicted falls
    assert d["energy"]["measured_over_predicted"] < d["energy"]["measured_over_predicted_start"]
    for name in ("calibrated.yaml", "calibration.json", "report.md", "calibration_fit.png",
                 "calibration_mass.png"):
        assert (out / name).stat().st_size > 0, name
    # a complete config: the starting one with the fitted value changed, and said so
    start, cal = load_params(None), load_params(out / "calibrated.yaml")
    assert set(start) == set(cal)
    assert {k for k in start if start[k] != cal[k]} == {"robot.body_mass"}
    text = (out / "calibrated.yaml").read_text()
    line = next(l for l in text.splitlines() if l.strip().startswith("body_mass:"))
    assert "# fitted:" in line and "kg" in line
    assert "Not identified" in text and "robot.friction" in text
    report = (out / "report.md").read_text()
    assert "robot.body_mass" in report and "calibration_fit.png" in report
    # every command takes the calibrated file
    code = main(["predict", "--config", str(out / "calibrated.yaml"), "--json"])
    pred = json.loads(capsys.readouterr().out)
    assert code == 0 and pred["total_energy_j"] > 0


@pytest.mark.slow
def test_calibrate_on_the_configs_robot_changes_nothing_that_matters(bags, tmp_path, capsys,
                                                                     robot):
    """Two bags at two duty cycles of the config's robot agree and give its own trunk back."""
    code, stdout, err = _calibrate(capsys, bags["nominal"], bags["nominal_b04"], "--out",
                                   tmp_path / "c", "--json")
    assert code == 0, err
    d = json.loads(stdout)
    assert d["parameters"]["robot.body_mass"]["fitted"] == pytest.approx(robot.body_mass,
                                                                          abs=0.3)
    assert [b["cycles_used"] for b in d["bags"]] and len(d["cycles"]) == sum(
        b["cycles_used"] for b in d["bags"])
    gaits = {c["gait"]["duty_cycle"] for c in d["cycles"]}
    assert gaits == {0.5, 0.4}                     # each cycle predicted at its own gait
    assert all(math.isfinite(c["predicted_j"]) for c in d["cycles"])
    # and summed per gait, in the JSON and the report
    assert [g["duty_cycle"] for g in d["gaits"]] == [0.5, 0.4]
    assert sum(g["cycles"] for g in d["gaits"]) == len(d["cycles"])
    report = (tmp_path / "c" / "report.md").read_text()
    assert "per gait" in report and "| 0.4 | paper |" in report


@pytest.mark.slow
def test_bags_of_different_robots_are_one_line(bags, tmp_path, capsys):
    code, _, err = _calibrate(capsys, bags["nominal"], bags["other_robot"], "--out",
                              tmp_path / "c")
    assert code == 2 and len(err.strip().splitlines()) <= 3
    assert "different robots" in err.strip().splitlines()[-1]
    assert not (tmp_path / "c").exists()


@pytest.mark.slow
def test_bags_whose_loads_disagree_are_one_line(bags, tmp_path, capsys):
    code, _, err = _calibrate(capsys, bags["nominal"], bags["payload"], "--out", tmp_path / "c")
    last = err.strip().splitlines()[-1]
    assert code == 2 and "different robot or payload" in last, err


@pytest.mark.slow
def test_too_few_whole_cycles_is_one_line(bags, tmp_path, capsys):
    code, _, err = _calibrate(capsys, bags["short"], "--out", tmp_path / "c")
    last = err.strip().splitlines()[-1]
    assert code == 2 and "whole cycle(s)" in last and "at least 3" in last, err
    assert not (tmp_path / "c").exists()


@pytest.mark.slow
def test_a_fit_that_does_not_converge_keeps_the_starting_config(bags, tmp_path, capsys):
    """The feet carry nothing (a robot on a crane, or dead force sensors): no trunk mass fits;
    the files are written with the starting config, and the command says so."""
    out = tmp_path / "c"
    code, _, err = _calibrate(capsys, bags["hanging"], "--out", out)
    last = err.strip().splitlines()[-1]
    assert code == 2 and "did not converge" in last and "starting config" in last, err
    assert load_params(out / "calibrated.yaml") == load_params(None)
    assert "did not converge" in (out / "calibrated.yaml").read_text()


@pytest.mark.slow
def test_bad_paths_are_one_line(bags, tmp_path, capsys):
    code, _, err = _calibrate(capsys, tmp_path / "missing", "--out", tmp_path / "c")
    assert code == 2 and len(err.strip().splitlines()) == 1
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code, _, err = _calibrate(capsys, bags["nominal"], "--out", blocker)
    assert code == 2 and "not a directory" in err.strip().splitlines()[-1]


@pytest.mark.slow
def test_calibrated_yaml_is_ros2_param_layout(bags, tmp_path, capsys):
    out = tmp_path / "c"
    assert _calibrate(capsys, bags["nominal"], "--out", out)[0] == 0
    doc = yaml.safe_load((out / "calibrated.yaml").read_text())
    assert list(doc) == ["/**"] and list(doc["/**"]) == ["ros__parameters"]


def test_calibrate_over_an_overlay_writes_one_complete_config(bags, tmp_path, capsys):
    """``--config scalf.yaml --config twins/position_loops.yaml``: calibrated.yaml is the
    configs laid in order, complete on its own (the overlay's servo loops kept), and its
    header names both files."""
    from conftest import REPO
    scalf, loops = REPO / "config" / "scalf.yaml", REPO / "config" / "twins" / "position_loops.yaml"
    out = tmp_path / "c"
    code, _, err = _calibrate(capsys, bags["nominal"], "--config", scalf, "--config", loops,
                              "--out", out)
    assert code == 0, err
    written = load_params(out / "calibrated.yaml")
    assert written["physics.feedforward_gain"] == 0.0
    assert written["physics.kp"] == [3000.0, 6000.0, 6000.0]
    assert written.keys() == load_params([scalf, loops]).keys()
    assert f"{scalf} + {loops}" in (out / "calibrated.yaml").read_text().splitlines()[0]


@pytest.mark.slow
def test_ctrl_c_stops_calibrate_with_nothing_half_written(bags, tmp_path):
    """SIGINT once the first bag is read: exit 130 and one line; the directory is either not
    made (still analysing) or whole (the files are written under a deferred SIGINT)."""
    import signal
    import subprocess
    import sys
    import time
    out = tmp_path / "c"
    cmd = [sys.executable, "-m", "scalf_energy_ros.cli", "calibrate", str(bags["nominal"]),
           str(bags["nominal_b04"]), str(bags["nominal"].parent / "tmp"), "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        first = proc.stderr.readline()              # the first bag's line
        assert "cycles, the feet carry" in first, first
        proc.send_signal(signal.SIGINT)
        rest = proc.communicate(timeout=max(1.0, deadline - time.monotonic()))[1]
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, rest
    lines = [line for line in rest.splitlines() if "interrupted" in line]
    assert len(lines) == 1, rest
    if out.exists():
        assert load_params(out / "calibrated.yaml")["robot.body_mass"] > 0


@pytest.mark.slow
def test_a_bag_converted_by_rosbags_calibrates_the_same(bags, tmp_path, capsys):
    """The twin's MCAP bag and its sqlite3 copy by rosbags-convert (another writer's layout)
    give the same fit, to rounding."""
    from bag_helpers import convert_sqlite3
    sqlite = convert_sqlite3(bags["nominal"], tmp_path / "sqlite3")
    fits = []
    for i, bag in enumerate((bags["nominal"], sqlite)):
        code, stdout, err = _calibrate(capsys, bag, "--out", tmp_path / f"c{i}", "--json")
        assert code == 0, err
        fits.append(json.loads(stdout)["parameters"]["robot.body_mass"])
    assert fits[0]["fitted"] == pytest.approx(fits[1]["fitted"], rel=1e-12)
    assert fits[0]["cycles"] == fits[1]["cycles"] > 0


@pytest.mark.ros
@pytest.mark.slow
def test_a_node_takes_the_calibrated_config(bags, tmp_path, capsys, domain, probe, gait):
    """`--params-file calibrated.yaml`: the energy monitor predicts with the fitted trunk (the
    payload's), not the installed config's."""
    pytest.importorskip("rclpy")
    from ros_harness import NodeProcess
    from scalf_energy_msgs.msg import EnergyEstimate, GaitParameters
    from scalf_energy_ros.model.prediction.energy import predict_energy
    from scalf_energy_ros.monitor.schedule import GaitSegment
    from scalf_energy_ros.nodes.gait_msgs import segment_to_msg
    from scalf_energy_ros.nodes.qos import qos_for
    out = tmp_path / "cal"
    assert _calibrate(capsys, bags["payload"], "--out", out)[0] == 0
    calibrated = robot_from_params(load_params(out / "calibrated.yaml"))
    expected = float(predict_energy(calibrated, gait, "physical").energy_cost)
    start = float(predict_energy(robot_from_params(load_params()), gait, "physical").energy_cost)
    assert expected > 1.05 * start                       # the payload shows in the model
    energy = probe.collect(EnergyEstimate, "scalf/energy")
    pub = probe.node.create_publisher(GaitParameters, "scalf/gait_parameters",
                                      qos_for("scalf/gait_parameters"))
    with NodeProcess("energy_monitor", domain, params_file=out / "calibrated.yaml") as mon:
        pub.publish(segment_to_msg(GaitSegment(gait, "physical", 0.0, 0.0), 0.0, robot=calibrated))
        probe.wait_for(lambda: any(m.predicted_energy_cost > 0 for _, m in energy), 60,
                       "an estimate with the gait's prediction", [mon])
    last = [m for _, m in energy if m.predicted_energy_cost > 0][-1]
    assert last.predicted_energy_cost == pytest.approx(expected, rel=1e-9)


@pytest.mark.slow
def test_after_calibrate_the_trunk_model_predicts_unseen_gaits_of_the_payload_twin(tmp_path,
                                                                                   capsys):
    """Issue 34's verification on a changed twin (a 30 kg payload): calibrate on two training
    walks, then the calibrated trunk model predicts two gaits it was not fitted on (one with
    flight phases) within 10 %, where the installed config's model is off by more."""
    from scalf_energy_ros.model.prediction.energy import predict_energy
    params = load_params()
    robot, gait = robot_from_params(params), gait_from_params(params)
    physics = physics_from_params(params)
    loaded = dataclasses.replace(robot, body_mass=robot.body_mass + PAYLOAD)

    def walk(name, v, beta, period):
        g = gait.replace(step_length=v * beta * period, duty_cycle=beta, gait_cycle=period)
        _, summary = measure_gait(loaded, physics, g, "trunk", 8.0, tmp_path / name,
                                  start=START, length_noise=1e-5, force_noise=20.0, seed=5)
        return g, summary["measured_energy_cost_j_per_m"]

    train = [walk("a", 0.6, 0.5, 0.6), walk("b", 1.0, 0.45, 0.6)]
    held_out = [walk("c", 0.6, 0.35, 0.8), walk("d", 0.8, 0.65, 0.8)]
    assert all(cost > 0 for _, cost in train)
    code, _, err = _calibrate(capsys, tmp_path / "a", tmp_path / "b", "--out", tmp_path / "cal")
    assert code == 0, err
    calibrated = robot_from_params(load_params(tmp_path / "cal" / "calibrated.yaml"))
    assert calibrated.body_mass == pytest.approx(loaded.body_mass, abs=0.5)
    worst_start = 0.0
    for g, measured in held_out:
        after = float(predict_energy(calibrated, g, "trunk").energy_cost)
        before = float(predict_energy(robot, g, "trunk").energy_cost)
        assert measured == pytest.approx(after, rel=0.10), (g, measured, after)
        worst_start = max(worst_start, abs(measured / before - 1.0))
    assert worst_start > 0.10
