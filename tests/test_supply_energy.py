"""What the pump pays, end to end: the twin's recorded bag analysed, the live monitor's core on
the same messages, the closed form of a pressure-compensated supply, the supply modes' rules
over the paper's gaits, the config's rules and ``optimize --objective supply``."""
import dataclasses
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from scalf_energy_ros.analysis.analyze import analyze_bag
from scalf_energy_ros.monitor.monitor import EnergyMonitorCore, MonitorConfig
from scalf_energy_ros.monitor.schedule import segment_from_message
from scalf_energy_ros.model.description.config import load_params, robot_from_params
from scalf_energy_ros.model.prediction.energy import predict_energy
from scalf_energy_ros.model.errors import ConfigError, InvalidParameterError
from scalf_energy_ros.model.description.params import Gait
from scalf_energy_ros.physics.offline import run_twin
from scalf_energy_ros.physics.params import physics_from_params
from scalf_energy_ros.physics.recording import run_messages, write_run_bag
from scalf_energy_ros.studies.paper_data import TABLES

START = 1.7e9
MODES = ("pressure_compensated", "fixed_displacement", "load_sensing")


@pytest.fixture(scope="module")
def twin(robot, gait):
    """4 s of the default gait on the twin, noise-free sensors (the closed form needs the
    lengths themselves)."""
    return run_twin(robot, physics_from_params(load_params()), gait, "paper", 4.0)


@pytest.fixture(scope="module")
def twin_bag(twin, robot, tmp_path_factory):
    path = tmp_path_factory.mktemp("supply") / "bag"
    write_run_bag(path, robot, twin, START)
    return path


def _mode(robot, mode):
    return dataclasses.replace(robot, hydraulics=dataclasses.replace(robot.hydraulics,
                                                                     supply_mode=mode))


def _live(robot, twin):
    """The monitor's core fed the bag's messages in the bag's order."""
    core = EnergyMonitorCore(robot, MonitorConfig(keep_cycles=1000))
    for _, msgtype, ns, msg in run_messages(robot, twin, START):
        if msgtype.endswith("GaitParameters"):
            core.set_gait(segment_from_message(msg, robot))
            continue
        stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        if msgtype.endswith("Odometry"):
            core.add_odometry(stamp, msg.pose.pose.position.x)
        elif msgtype.endswith("CylinderState"):
            core.add_cylinder_state(stamp, list(msg.name), msg.length.tolist(),
                                    msg.force.tolist(), ns * 1e-9)
    core.flush()
    return core


@pytest.mark.parametrize("mode", MODES)
def test_live_equals_offline_for_the_supply_keys(robot, twin, twin_bag, mode):
    robot = _mode(robot, mode)
    res = analyze_bag(twin_bag, robot)
    snap = _live(robot, twin).snapshot()
    s = res.summary
    assert s["supply_mode"] == snap["supply_mode"] == mode
    pairs = {"supply_energy": "supply_energy_j", "valve_loss_energy": "valve_loss_j",
             "leakage_energy": "leakage_energy_j", "relief_loss_energy": "relief_loss_j",
             "shaft_energy": "shaft_energy_j", "hydraulic_efficiency": "hydraulic_efficiency",
             "samples_beyond_supply": "samples_beyond_supply"}
    for live, offline in pairs.items():
        assert snap[live] == pytest.approx(s[offline], rel=1e-9, abs=1e-9), live
    assert s["supply_energy_j"] > 5 * s["energy_j"]
    last = res.cycles[-4:]                       # the monitor's window: the last 4 whole cycles
    cost = sum(c["supply_energy_j"] for c in last) / sum(c["distance_m"] for c in last)
    assert snap["supply_energy_cost"] == pytest.approx(cost, rel=1e-9)
    legs = [res.legs[leg]["supply_energy_j"] for leg in robot.leg_names]
    assert snap["leg_supply_energy"] == pytest.approx(legs, rel=1e-9)


def test_pressure_compensated_supply_is_the_closed_form(robot, twin, twin_bag):
    """p_s (A_A x total extension + A_B x total retraction) + p_s Q_leak (8 valves) (time).

    The analysis integrates p_s A |c'| with c' the least-squares slope over +-k samples
    (Eq. 43); the closed form sums the length increments of the samples themselves. On smooth,
    noise-free lengths the two differ only where the piston reverses: the slope is a local
    average, so around a reversal it cancels a little travel that the raw increments keep. The
    test bounds that at 0.2 % of the travel term for the central difference (measured:
    0.026 %) and at 0.5 % for the default +-5 ms fit (measured: 0.36 %, the price of reading
    noisy lengths without bias, docs/sensing.md); leakage is exact."""
    from scalf_energy_ros.model.sensing.rules import SensorPathConfig
    central = MonitorConfig(keep_cycles=1_000_000, sensor=SensorPathConfig(
        derivative_half_window=1, torque_half_window=0))
    for config, bound in ((central, 2e-3), (MonitorConfig(keep_cycles=1_000_000), 5e-3)):
        _closed_form_holds(analyze_bag(twin_bag, robot, config=config), robot, twin, bound)


def _closed_form_holds(res, robot, twin, bound):
    h = robot.hydraulics
    dc = np.diff(twin.length, axis=0)                          # (N-1, legs, 2), m
    extension = np.clip(dc, 0, None).sum(0)
    retraction = np.clip(-dc, 0, None).sum(0)
    travel = h.supply_pressure * float((h.piston_area * extension + h.rod_side_area
                                        * retraction).sum())
    duration = res.summary["integrated_time_s"]
    leakage = h.supply_pressure * float(np.sum(h.leakage_flow)) * len(robot.leg_names) * duration
    assert res.summary["leakage_energy_j"] == pytest.approx(leakage, rel=1e-12)
    measured_travel = res.summary["supply_energy_j"] - res.summary["leakage_energy_j"]
    assert measured_travel == pytest.approx(travel, rel=bound)
    assert measured_travel < travel                            # the filter only ever cancels


def test_fixed_displacement_does_not_depend_on_the_forces(robot, twin_bag):
    """The pump delivers pump_flow at p_s whatever the cylinders do: over a bag p_s Q t, over a
    cycle p_s Q T, for a light gait and a heavy one alike."""
    fixed = _mode(robot, "fixed_displacement")
    h = fixed.hydraulics
    res = analyze_bag(twin_bag, fixed)
    assert res.summary["supply_energy_j"] == pytest.approx(
        h.supply_pressure * h.pump_flow * res.summary["integrated_time_s"], rel=1e-12)
    light = Gait(0.1, 0.5, 0.04, 0.6, 0.5)
    heavy = Gait(0.3, 0.5, 0.12, 0.6, 0.5)
    for g in (light, heavy):
        sup = predict_energy(fixed, g, "paper", supply=True).supply
        assert float(sup.supply_energy) == pytest.approx(h.supply_pressure * h.pump_flow * 0.5,
                                                         rel=1e-12)
    a, b = (predict_energy(fixed, g, "paper", supply=True) for g in (light, heavy))
    assert float(b.total_energy) > 3 * float(a.total_energy)   # the forces differ a lot
    assert float(b.supply.relief_loss) < float(a.supply.relief_loss)


@pytest.mark.parametrize("table", sorted(TABLES))
def test_load_sensing_never_costs_more_than_pressure_compensated(robot, gait, table):
    """On every gait of Tables 5-8, in both support models, by predict's own path."""
    name, values, _ = TABLES[table]
    gaits = gait.replace(**{name: np.asarray(values, dtype=float)})
    for support in ("paper", "physical"):
        pc = predict_energy(_mode(robot, "pressure_compensated"), gaits, support, check=False,
                            supply=True).supply
        ls = predict_energy(_mode(robot, "load_sensing"), gaits, support, check=False,
                            supply=True).supply
        ok = np.isfinite(pc.supply_energy)
        assert ok.any()
        assert np.all(ls.supply_energy[ok] < pc.supply_energy[ok]), (table, support)


def _params(**changes):
    params = load_params()
    params.update(changes)
    return params


@pytest.mark.parametrize("name,value,words", [
    ("robot.hydraulics.rod_diameter", [0.018, 0.040, 0.025], "narrower than the piston"),
    ("robot.hydraulics.rod_diameter", [0.05, 0.022, 0.025], "narrower than the piston"),
    ("robot.hydraulics.supply_pressure", 0.0, "pressure > 0"),
    ("robot.hydraulics.supply_pressure", -1e6, "pressure > 0"),
    ("robot.hydraulics.return_pressure", 0.0, "pressure > 0"),
    ("robot.hydraulics.return_pressure", 21e6, "below the supply pressure"),
    ("robot.hydraulics.leakage_flow", [5e-6, -1e-6, 5e-6], ">= 0"),
    ("robot.hydraulics.pump_efficiency", -0.1, "(0, 1]"),
    ("robot.hydraulics.pump_efficiency", 1.2, "(0, 1]"),
    ("robot.hydraulics.supply_mode", "magic", "must be one of"),
    # NaN is the description's one finiteness rule's (config.check_finite), before any range
    ("robot.hydraulics.supply_pressure", float("nan"), "must be finite"),
])
def test_bad_hydraulics_are_refused(name, value, words):
    with pytest.raises((InvalidParameterError, ConfigError), match=None) as info:
        robot_from_params(_params(**{name: value}))
    assert words in str(info.value) and name in str(info.value)


def test_the_old_max_force_is_refused_with_the_way_out():
    with pytest.raises(ConfigError, match="robot.hydraulics"):
        robot_from_params(_params(**{"robot.actuator.max_force": [25000.0, 25000.0]}))


def test_the_force_rule_follows_from_the_supply(robot):
    """Push p_s A_A - p_t A_B, pull p_s A_B - p_t A_A (40/22 mm, 21/0.5 MPa: 26.0/17.8 kN); at
    6 MPa the pull limit is 4.63 kN, below the 5.04 kN the default gait's hip needs."""
    a_a, a_b = math.pi / 4 * 0.04 ** 2, math.pi / 4 * (0.04 ** 2 - 0.022 ** 2)
    assert robot.push_force_limit[1:] == pytest.approx([21e6 * a_a - 0.5e6 * a_b] * 2)
    assert robot.pull_force_limit[1:] == pytest.approx([21e6 * a_b - 0.5e6 * a_a] * 2)
    r_a, r_b = math.pi / 4 * 0.032 ** 2, math.pi / 4 * (0.032 ** 2 - 0.018 ** 2)   # rolling hip
    assert robot.push_force_limit[0] == pytest.approx(21e6 * r_a - 0.5e6 * r_b)
    assert robot.pull_force_limit[0] == pytest.approx(21e6 * r_b - 0.5e6 * r_a)
    weak = dataclasses.replace(robot, hydraulics=dataclasses.replace(robot.hydraulics,
                                                                     supply_pressure=6e6))
    gait = Gait(0.25, 0.5, 0.08, 0.6, 0.5)
    predict_energy(robot, gait, "paper")                         # feasible at 21 MPa
    from scalf_energy_ros.model.errors import GaitLimitError
    with pytest.raises(GaitLimitError, match="beyond the .* N the supply gives it"):
        predict_energy(weak, gait, "paper")


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "scalf_energy_ros.cli", *args],
                          capture_output=True, text=True, timeout=600)


def test_bad_hydraulics_in_a_config_file_is_one_line_and_exit_2(tmp_path):
    from scalf_energy_ros.model.description.config import default_config_path
    src = default_config_path().read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(src.replace("rod_diameter: [0.018, 0.022, 0.022]",
                                "rod_diameter: [0.018, 0.045, 0.022]"))
    r = _cli("predict", "--config", str(bad))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "rod_diameter" in r.stderr and "narrower than the piston" in r.stderr


@pytest.mark.slow
def test_optimize_for_the_pump(capsys):
    """The supply optimum is feasible, costs the pump less than the joint optimum does, and
    walks differently: it lengthens the stance (beta up) and the cycle (T up), because the pump
    pays for piston travel per metre, not for the joints' work. The searches run as the command
    does, to convergence (45 and 49 generations), on the paper's support model (with the
    default trunk model both optima sit at beta 0.5, where the trunk neither bounces nor
    shares its weight among four feet)."""
    from scalf_energy_ros.cli.main import main

    def run(*args):
        assert main(["optimize", "--velocity", "1.0", "--support", "paper", *args,
                     "--json"]) == 0
        return json.loads(capsys.readouterr().out)
    joint, supply = run(), run("--objective", "supply")
    assert supply["objective"] == "supply" and joint["objective"] == "joint"
    robot = robot_from_params(load_params())
    gait = Gait(*(supply[k] for k in ("step_length", "gait_cycle", "step_height",
                                      "standing_height", "duty_cycle")))
    assert supply["support_model"] == "paper"
    pred = predict_energy(robot, gait, "paper", supply=True)   # raises if not
    assert float(pred.supply.energy_cost) == pytest.approx(supply["supply_energy_cost_j_per_m"])
    assert supply["supply_energy_cost_j_per_m"] < 0.95 * joint["supply_energy_cost_j_per_m"]
    assert supply["energy_cost_j_per_m"] > joint["energy_cost_j_per_m"]
    assert supply["duty_cycle"] > joint["duty_cycle"] + 0.1
    assert supply["gait_cycle"] > joint["gait_cycle"]


@pytest.mark.ros
@pytest.mark.parametrize("node", ["energy_monitor", "trajectory_publisher"])
def test_a_node_refuses_bad_hydraulics_at_start(tmp_path, node):
    """One error line and exit 2 before any DDS traffic: the robot is built (and its supply
    checked) from the node's read-only parameters."""
    pytest.importorskip("rclpy")
    from ros_harness import next_domain, ros_env
    from scalf_energy_ros.model.description.config import default_config_path
    bad = tmp_path / "bad.yaml"
    bad.write_text(default_config_path().read_text().replace(
        "return_pressure: 500000.0", "return_pressure: 30000000.0"))
    env = ros_env(next_domain())
    env["ROS_LOG_DIR"] = str(tmp_path / "log")
    r = subprocess.run([sys.executable, "-m", f"scalf_energy_ros.nodes.{node}", "--ros-args",
                        "--params-file", str(bad)], capture_output=True, text=True, timeout=60,
                       env=env)
    assert r.returncode == 2, r.stdout + r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "robot.hydraulics.return_pressure" in lines[0], r.stderr
    assert "below the supply pressure" in lines[0]
