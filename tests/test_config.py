"""config/ YAML in the ros2-param format: loading, flattening, and clear errors."""
import pytest

from scalf_energy_ros.model.description.config import load_config, load_params, robot_from_params
from scalf_energy_ros.model.errors import ConfigError


def test_flat_ros2_param_names(config_path):
    params = load_params(config_path)
    assert params["step_length"] == 0.25
    assert params["robot.leg.thigh_length"] == 0.451
    assert params["robot.actuator.mount_a"] == [0.200, 0.28926, 0.28926]


def test_si_units_and_table_values(robot, gait):
    assert robot.leg.hip_length == pytest.approx(0.045)
    assert robot.body_mass == 200.0 and robot.hip_offset_x == 0.68
    assert (gait.step_length, gait.gait_cycle, gait.step_height, gait.standing_height,
            gait.duty_cycle) == (0.25, 0.5, 0.08, 0.6, 0.5)
    assert robot.joint_names_full[:3] == ("rf_hip_roll", "rf_hip_pitch", "rf_knee_pitch")
    assert robot.actuator_names[:3] == ("rf_roll_cylinder", "rf_hip_cylinder", "rf_knee_cylinder")
    assert len(robot.actuator_names) == 12 and robot.sagittal == slice(1, 3)


def test_robot_is_frozen(robot):
    import dataclasses
    with pytest.raises(dataclasses.FrozenInstanceError):
        robot.body_mass = 1.0


def test_node_section_overrides(tmp_path, config_path):
    text = config_path.read_text() + "\nmy_node:\n  ros__parameters:\n    duty_cycle: 0.4\n"
    path = tmp_path / "c.yaml"
    path.write_text(text)
    assert load_params(path, "my_node")["duty_cycle"] == 0.4
    assert load_params(path)["duty_cycle"] == 0.5


@pytest.mark.parametrize("mutate, message", [
    (lambda p: p.pop("robot.leg.thigh_mass"), "robot.leg.thigh_mass' is missing"),
    (lambda p: p.update({"robot.actuator.mount_a": [0.3]}), "must have 3 values, one per joint"),
    (lambda p: p.update({"robot.actuator.stroke_max": [0.235, 0.5, 0.32]}), "geometric range"),
    (lambda p: p.update({"robot.hydraulics.piston_diameter": [0.04, 0.04]}),
     "piston_diameter' must have 3 values, one per joint"),
    (lambda p: p.update({"robot.actuator.names": ["hip_cylinder", "knee_cylinder"]}),
     "must name 3 distinct cylinders, one per joint"),
    (lambda p: p.update({"robot.joint_names": ["hip_roll", "hip_pitch", "knee_pitch", "x"]}),
     "must name 2 or 3 distinct joints"),
    (lambda p: p.update({"robot.joint_names": ["hip_pitch", "hip_pitch", "knee_pitch"]}),
     "must name 2 or 3 distinct joints"),
    (lambda p: p.pop("robot.actuator.roll_mount_angle"), "roll_mount_angle' is missing"),
    (lambda p: p.update({"robot.actuator.roll_mount_angle": 200.0}), r"must lie in \(0, pi\)"),
    (lambda p: p.update({"robot.actuator.roll_mount_angle": 30.0}),
     "rolling hip's cylinder is 0.1510 m long at theta0 = 0"),
    (lambda p: p.update({"physics.kp": [3000.0, 3000.0]}),
     "physics.kp' must have 3 values, one per joint"),
    (lambda p: p.update({"robot.leg.shank_mass": "heavy"}),
         "'robot.leg.shank_mass' must be a number, not 'heavy'"),
])
def test_bad_robot_parameters(config_path, mutate, message):
    params = load_params(config_path)
    mutate(params)
    from scalf_energy_ros.physics.params import check_against, physics_from_params
    with pytest.raises(ConfigError, match=message):
        check_against(robot_from_params(params), physics_from_params(params))   # twin's gains


def test_not_ros2_param_layout(tmp_path):
    path = tmp_path / "x.yaml"
    path.write_text("step_length: 0.25\n")
    with pytest.raises(ConfigError, match="ros__parameters"):
        load_config(path)


def test_each_robot_value_is_written_once_in_the_config():
    """The dataclasses have no default for what the config gives: a config without a value
    is refused with one line, never completed by a number hidden in the code."""
    import dataclasses

    from scalf_energy_ros.model.description.config import load_params, robot_from_params
    from scalf_energy_ros.model.errors import ConfigError
    from scalf_energy_ros.model.description.params import (ActuatorGeometry, MotionLimits,
                                               RobotParameters)
    from scalf_energy_ros.model.description.supply import SupplyParameters
    from scalf_energy_ros.physics.params import PhysicsParameters
    # absent: the hind legs are the front's; no rolling hip (a 2-joint leg)
    optional = {"hind_leg", "hind_actuator", "knees", "roll_mount_angle"}
    for cls in (RobotParameters, MotionLimits, ActuatorGeometry, SupplyParameters,
                PhysicsParameters):
        defaulted = {f.name for f in dataclasses.fields(cls)
                     if f.default is not dataclasses.MISSING
                     or f.default_factory is not dataclasses.MISSING} - optional
        assert not defaulted, (cls.__name__, defaulted)
    for name in ("robot.body_mass", "robot.limits.min_swing_time",
                 "robot.hydraulics.pump_efficiency", "robot.actuator.max_velocity"):
        params = load_params()
        del params[name]
        with pytest.raises(ConfigError, match=name.replace(".", r"\.")):
            robot_from_params(params)


def _numeric_keys():
    import numbers
    out = []
    for key, value in load_params().items():
        if not key.startswith(("robot.", "physics.", "optimize.")) or isinstance(value, bool):
            continue
        if isinstance(value, numbers.Real) or (
                isinstance(value, list) and value
                and all(isinstance(v, numbers.Real) and not isinstance(v, bool) for v in value)):
            out.append(key)
    return out


NUMERIC_KEYS = _numeric_keys()


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), float("-inf")])
def test_no_number_of_the_description_may_be_nan_or_infinite(bad):
    """YAML's .nan and .inf are floats, and a range check such as `mass <= 0` lets NaN through:
    every number under robot., physics. and optimize. is refused unless finite, naming its
    parameter (51 of them passed before, and an infinite min_swing_setpoints was a traceback)."""
    from scalf_energy_ros.physics.params import physics_from_params
    from scalf_energy_ros.studies.optimize import bounds_from_params
    assert len(NUMERIC_KEYS) > 60
    loader = {"robot.": robot_from_params, "physics.": physics_from_params,
              "optimize.": bounds_from_params}
    for key in NUMERIC_KEYS:
        params = load_params()
        value = params[key]
        params[key] = [bad] + list(value[1:]) if isinstance(value, list) else bad
        load = next(f for prefix, f in loader.items() if key.startswith(prefix))
        with pytest.raises(ConfigError, match=f"'{key}' must be finite"):
            load(params)


@pytest.mark.parametrize("bad", [True, False])
def test_no_number_of_the_config_may_be_true_or_false(bad):
    """YAML's true and false are bools, and float(True) is 1.0: `body_mass: true` was a trunk
    of 1 kg, predicted without a word. Every number of the description, the twin, the
    optimizer's box and the gait is refused as a bool, naming its parameter."""
    from scalf_energy_ros.model.description.config import gait_from_params
    from scalf_energy_ros.physics.params import physics_from_params
    from scalf_energy_ros.studies.optimize import bounds_from_params
    loader = {"robot.": robot_from_params, "physics.": physics_from_params,
              "optimize.": bounds_from_params, "": gait_from_params}
    gait_keys = ["step_length", "gait_cycle", "step_height", "standing_height", "duty_cycle"]
    for key in NUMERIC_KEYS + gait_keys:
        params = load_params()
        value = params[key]
        params[key] = [bad] + list(value[1:]) if isinstance(value, list) else bad
        load = next(f for prefix, f in loader.items() if key.startswith(prefix))
        with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
            load(params)


def test_a_config_types_its_numbers_as_ros2_param_does(tmp_path, config_path):
    """rcl's parser reads a plain `25e-2` or `2e2` as a double and a quoted "0.25" as text; PyYAML
    (YAML 1.1) had read the first as text, and float() had then let the quoted one through. The
    tools now type a file as a node does: the same file loads in both or is refused by both
    (test_robots.py starts the node on the same two files)."""
    text = config_path.read_text()
    assert "    step_length: 0.25 " in text and "      body_mass: 200.0 " in text
    plain = tmp_path / "plain.yaml"
    plain.write_text(text.replace("    step_length: 0.25 ", "    step_length: 25e-2 ", 1)
                     .replace("      body_mass: 200.0 ", "      body_mass: 2e2 ", 1))
    params = load_params(plain)
    assert params["step_length"] == 0.25 and params["robot.body_mass"] == 200.0
    assert isinstance(params["robot.body_mass"], float)
    assert load_config(plain) == load_config(config_path)
    quoted = tmp_path / "quoted.yaml"
    quoted.write_text(text.replace("    step_length: 0.25 ", '    step_length: "0.25" ', 1))
    assert load_params(quoted)["step_length"] == "0.25"              # text, as for a node
    with pytest.raises(ConfigError, match="'step_length' must be a number, not '0.25'"):
        load_config(quoted)


def test_a_count_of_the_config_is_a_whole_number():
    params = load_params()
    params["robot.limits.min_swing_setpoints"] = 2.5        # int() made it 2
    with pytest.raises(ConfigError, match="'robot.limits.min_swing_setpoints' must be a whole"):
        robot_from_params(params)
    params["robot.limits.min_swing_setpoints"] = 3.0
    assert robot_from_params(params).limits.min_swing_setpoints == 3


def test_a_nan_mass_in_a_config_file_is_one_line(tmp_path, config_path):
    import subprocess
    import sys
    text = config_path.read_text()
    assert "      body_mass: 200.0" in text
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("      body_mass: 200.0", "      body_mass: .nan", 1))
    r = subprocess.run([sys.executable, "-m", "scalf_energy_ros.cli", "predict", "--config",
                        str(bad)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip().splitlines() == [
        "scalf-energy: error: parameter 'robot.body_mass' must be finite, not nan"], r.stderr


def test_an_absurd_mass_is_refused_by_the_force_limit_in_a_short_line(tmp_path, config_path):
    """A 1e300 kg trunk is finite and positive, so the config loads; the gait then needs more
    force than the supply gives, and the message says so in a line a person can read."""
    from scalf_energy_ros.cli.main import main
    bad = tmp_path / "heavy.yaml"
    bad.write_text(config_path.read_text().replace("      body_mass: 200.0",
                                                   "      body_mass: 1e300", 1))
    import contextlib
    import io
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        assert main(["predict", "--config", str(bad)]) == 2
    line, = err.getvalue().strip().splitlines()
    assert "e+30" in line and "beyond the 17778 N the supply gives it" in line
    assert len(line) < 300, line
