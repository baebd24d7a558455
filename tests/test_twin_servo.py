"""The twin's servo loops: the share of the bus's feed-forward they add
(``physics.feedforward_gain``), configs laid over each other, and
config/twins/position_loops.yaml, the twin whose loops add none of it, against the paper's one
measurement (Sec. 5.1: the RF leg used 393.69 J in 5 cycles of the Table 4 gait)."""
from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from conftest import REPO
from scalf_energy_ros.model.description.config import (gait_from_params, load_params,
                                                       robot_from_params)
from scalf_energy_ros.model.errors import ConfigError
from scalf_energy_ros.physics.controller import JointCommand, JointController
from scalf_energy_ros.physics.params import physics_from_params

SCALF = REPO / "config" / "scalf.yaml"
LOOPS = REPO / "config" / "twins" / "position_loops.yaml"
REAL_RF_5_CYCLES = 393.69          # J, the RF leg over 5 cycles of the Table 4 gait (Sec. 5.1)


def cli(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "scalf_energy_ros.cli", *args],
                          capture_output=True, text=True, timeout=timeout)


def test_configs_are_read_in_order_the_later_file_winning(tmp_path):
    base = load_params(SCALF)
    laid = load_params([SCALF, LOOPS])
    assert base["physics.feedforward_gain"] == 1.0 and laid["physics.feedforward_gain"] == 0.0
    assert laid["physics.kp"] == [3000.0, 6000.0, 6000.0]
    assert laid["physics.kd"] == [100.0, 200.0, 200.0]
    changed = {k for k in base if base[k] != laid[k]}
    assert changed == {"physics.feedforward_gain", "physics.kp", "physics.kd"}
    assert laid.keys() == base.keys()
    third = tmp_path / "third.yaml"
    third.write_text("/**:\n  ros__parameters:\n    physics:\n      feedforward_gain: 0.25\n")
    assert load_params([SCALF, LOOPS, third])["physics.feedforward_gain"] == 0.25
    assert load_params([SCALF, third, LOOPS])["physics.feedforward_gain"] == 0.0
    assert load_params([]) == load_params(None) == load_params((SCALF,))


def test_an_overlay_alone_is_not_a_robot():
    with pytest.raises(ConfigError, match="is missing from the configuration"):
        robot_from_params(load_params(LOOPS))


@pytest.mark.parametrize("bad", [-0.1, 1.5, math.nan, math.inf, "half", [0.5]])
def test_the_feedforward_gain_is_a_share_from_0_to_1(bad):
    params = dict(load_params())
    params["physics.feedforward_gain"] = bad
    with pytest.raises(ConfigError, match="feedforward_gain"):
        physics_from_params(params)


def test_a_config_of_before_the_gain_adds_the_whole_feedforward():
    params = dict(load_params())
    del params["physics.feedforward_gain"]
    assert physics_from_params(params).feedforward_gain == 1.0


def test_the_servo_loops_add_their_share_of_the_feedforward(robot):
    physics = physics_from_params(load_params())
    rng = np.random.default_rng(3)
    shape = robot.actuator_shape
    cmd = JointCommand(0.0, rng.normal(size=shape), rng.normal(size=shape),
                       rng.normal(0.0, 100.0, size=shape))
    theta, rate = rng.normal(size=shape), rng.normal(size=shape)
    full = JointController(robot, physics).torque(cmd, 0.0, theta, rate)
    kp, kd = np.asarray(physics.kp), np.asarray(physics.kd)
    # the whole feed-forward is the law as it was, to the bit (the twin's walks are unchanged)
    np.testing.assert_array_equal(full, cmd.effort + kp * (cmd.position - theta)
                                  + kd * (cmd.velocity - rate))
    for gain in (0.0, 0.5):
        ctl = JointController(robot, physics.replace(feedforward_gain=gain))
        np.testing.assert_allclose(ctl.torque(cmd, 0.0, theta, rate),
                                   full - (1.0 - gain) * cmd.effort, atol=1e-9)


def _rf_energy_of_last_cycles(params, cycles=5, seconds=8.0):
    """(the RF leg's energy over the last ``cycles`` whole cycles of a walk of the config's
    gait, through the sensor path, J; the trunk's speed over the walk, m/s)."""
    from scalf_energy_ros.model.sensing.rules import SensorPathConfig
    from scalf_energy_ros.model.sensing.sensors import process_batch
    from scalf_energy_ros.physics.offline import run_twin
    robot, gait, physics = (robot_from_params(params), gait_from_params(params),
                            physics_from_params(params))
    run = run_twin(robot, physics, gait, str(params["support_model"]), seconds,
                   length_noise=1e-5, force_noise=20.0)
    assert run.fell is None
    end = math.floor((run.duration + 1e-9) / gait.gait_cycle) * gait.gait_cycle
    keep = run.t >= end - cycles * gait.gait_cycle - 1e-9
    keep &= run.t <= end + 1e-9
    est = process_batch(robot, run.t[keep], run.length[keep], run.force[keep],
                        SensorPathConfig()).estimate
    power = est.power[:, robot.reference_index, :].sum(axis=1)
    x = run.body_position[:, 0]
    return float((power * np.gradient(est.t)).sum()), float((x[-1] - x[0]) / run.duration)


@pytest.mark.slow    # two 8 s twin walks
def test_position_loops_alone_use_what_the_real_robot_measured():
    """Position loops alone: within 10 % of the 393.69 J measured (406 J, 2026-12-25), near
    the commanded 1 m/s; the default twin, whose loops add the whole feed-forward and track the
    trajectory, uses 38 % more (542 J; docs/physics.md, "Position loops alone")."""
    robot_like, speed = _rf_energy_of_last_cycles(load_params([SCALF, LOOPS]))
    assert robot_like == pytest.approx(REAL_RF_5_CYCLES, rel=0.10)
    assert 0.95 <= speed <= 1.05
    default, _ = _rf_energy_of_last_cycles(load_params(SCALF))
    assert default > 1.25 * REAL_RF_5_CYCLES


@pytest.mark.slow    # a twin walk in a child process
def test_simulate_walks_the_twin_of_the_overlay(tmp_path):
    r = cli("simulate", "--config", str(SCALF), "--config", str(LOOPS), "--duration", "2",
            "--out", str(tmp_path / "sim"), "--json")
    assert r.returncode == 0, r.stderr
    twin = json.loads(r.stdout)["twin"]
    assert twin["feedforward_gain"] == 0.0 and twin["kp"] == [3000.0, 6000.0, 6000.0]


def test_a_bad_overlay_is_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("/**:\n  ros__parameters:\n    physics:\n      feedforward_gain: 2.0\n")
    r = cli("simulate", "--config", str(SCALF), "--config", str(bad), "--duration", "1",
            "--out", str(tmp_path / "sim"))
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "feedforward_gain" in r.stderr
    assert not (tmp_path / "sim").exists()


@pytest.mark.slow    # a twin walk in a child process
def test_the_twin_energy_tool_draws_the_shapes_of_figures_10_to_12(tmp_path):
    """tools/twin_energy.py --plot (docs/physics.md, "Position loops alone"): the overlay's
    servo loops reach the walk, the shapes are printed, the PNG is written; an unwritable
    path is one line and exit 2."""
    tool = [sys.executable, str(REPO / "tools" / "twin_energy.py"), "--seconds", "2.5",
            "--cycles", "2", "--config", str(SCALF), "--config", str(LOOPS)]
    r = subprocess.run(tool + ["--plot", str(tmp_path / "rf.png")], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "feed-forward 0," in r.stdout and "hip_pitch torque" in r.stdout, r.stdout
    assert (tmp_path / "rf.png").read_bytes()[:4] == b"\x89PNG"
    r = subprocess.run(tool + ["--plot", str(tmp_path / "no" / "such" / "rf.png")],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "cannot write" in r.stderr


def test_the_twin_energy_tool_refuses_a_gain_outside_0_to_1():
    r = subprocess.run([sys.executable, str(REPO / "tools" / "twin_energy.py"),
                        "--feedforward-gain", "1.5"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "feedforward_gain" in r.stderr


def test_the_free_base_overlay_walks_free_from_a_start_ramp(tmp_path):
    """config/twins/free_base.yaml: the free base, started from stepping in place over three
    cycles, as the bag's gait message and the report say."""
    free = REPO / "config" / "twins" / "free_base.yaml"
    r = cli("simulate", "--config", str(SCALF), "--config", str(free), "--duration", "2",
            "--out", str(tmp_path / "sim"), "--json")
    assert r.returncode == 0, r.stderr
    twin = json.loads(r.stdout)["twin"]
    assert twin["base"] == "free" and twin["start_cycles"] == 3.0
    r = cli("simulate", "--config", str(SCALF), "--config", str(free), "--duration", "2",
            "--start-cycles", "0", "--out", str(tmp_path / "thrown"), "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["twin"]["start_cycles"] == 0.0      # the option wins
