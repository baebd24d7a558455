"""The rule table (model/ranges.py) walked through every door: the ROS parameters, the command
line, the config loader and the model. Each entry's bounds pass everywhere; a value just
outside, NaN or a string is refused everywhere in the same words.

Before the table, beta was (0, 1) in the model but [0.01, 0.99] as a ROS parameter,
and flush_interval [0.01, 60] for the node but (0, 3600] for ``record``."""
import argparse
import math
import re

import pytest

from scalf_energy_ros.bag.writer import DurableBagWriter
from scalf_energy_ros.cli.main import build_parser
from scalf_energy_ros.model.description.config import default_config_path, gait_from_params, load_params
from scalf_energy_ros.model.errors import InvalidParameterError
from scalf_energy_ros.model.description.params import validate_gait
from scalf_energy_ros.model.ranges import GAIT_RANGES, RANGES
from scalf_energy_ros.model.sensing.rules import SensorPathConfig
from scalf_energy_ros.nodes.parameters import SCHEMAS

SENSOR = ("max_gap", "max_future", "min_interval", "derivative_half_window",
          "torque_half_window", "fit_half_width", "torque_half_width", "clock_jump_samples")


def _values(rule):
    """(value, accepted) at and just beyond each bound, and values of the wrong kind."""
    if rule.kind is int:
        inside = [(rule.lo, True), (rule.hi, True), (rule.lo - 1, False), (rule.hi + 1, False)]
    else:
        step = lambda v: max(abs(v), 1.0) * 1e-9  # noqa: E731
        inside = [(rule.lo, True), (rule.hi, True), (rule.lo - step(rule.lo), False),
                  (rule.hi + step(rule.hi), False), (math.nan, False), (math.inf, False)]
    return inside


def _node_params(name):
    return [(node, p) for node, schema in SCHEMAS.items() for p in schema if p.name == name]


def _options():
    """Every command-line option whose type is a rule of the table: (command, flag, rule)."""
    found = []
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for command, p in sub.choices.items():
        for action in p._actions:
            name = getattr(action.type, "__name__", None)
            if name in RANGES:
                found.append((command, action.option_strings[-1], RANGES[name], action.type))
    return found


@pytest.mark.parametrize("name", sorted(RANGES))
def test_the_ros_parameters_follow_the_table(name):
    rule = RANGES[name]
    params = _node_params(name)
    if name == "min_interval":
        assert params == []           # not a ROS parameter: the model's constant only
        return
    assert params, f"{name} is in the table but no node declares it"
    for node, param in params:
        assert (param.type, param.lo, param.hi) == (rule.kind, rule.lo, rule.hi), node
        for value, ok in _values(rule):
            why = param.check(value)
            assert (why is None) == ok, (node, value, why)
            if not ok:
                assert why == rule.why_not(value)


def test_every_ranged_parameter_of_a_node_that_the_table_knows_comes_from_it():
    for node, schema in SCHEMAS.items():
        for p in schema:
            if p.name in RANGES:
                assert p.rule is RANGES[p.name], (node, p.name)


def test_the_command_line_options_follow_the_table(capsys):
    options = _options()
    assert {(c, f) for c, f, _, _ in options} >= {
        ("predict", "--duty-cycle"), ("predict", "--standing-height"),
        ("simulate", "--step-length"), ("simulate", "--gait-cycle"),
        ("record", "--flush-interval")}
    parser = build_parser()
    for command, flag, rule, parse in options:
        for value, ok in _values(rule):
            text = repr(value) if not isinstance(value, float) or math.isfinite(value) \
                else str(value)
            if ok:
                continue                # parsing the whole command needs its other options
            with pytest.raises(SystemExit) as exc:
                parser.parse_args([command, f"{flag}={text}"])
            assert exc.value.code == 2
            err = capsys.readouterr().err.strip().splitlines()
            assert len(err) == 1 and rule.name in err[-1], err
        for value in (rule.lo, rule.hi):     # the option's own type (the rest needs more)
            assert parse(repr(value)) == value


@pytest.mark.parametrize("rule", GAIT_RANGES, ids=lambda r: r.name)
def test_the_model_and_the_config_follow_the_table(rule, tmp_path):
    base = gait_from_params(load_params(None))
    for value, ok in _values(rule):
        gait = base.replace(**{rule.name: value})
        if ok:
            validate_gait(gait)
        else:
            with pytest.raises(InvalidParameterError) as exc:
                validate_gait(gait)
            assert str(exc.value) == rule.why_not(float(value))
    config = tmp_path / "gait.yaml"          # the shipped config with the value out of range
    text = default_config_path().read_text()
    config.write_text(re.sub(rf"(?m)^(\s*{rule.name}:)\s*\S+", rf"\g<1> {rule.hi * 1.5 + 1}",
                             text, count=1))
    with pytest.raises(InvalidParameterError, match=rf"^{rule.name}=.* is outside"):
        gait_from_params(load_params(config))


@pytest.mark.parametrize("name", SENSOR)
def test_the_sensor_path_follows_the_table(name):
    rule = RANGES[name]
    for value, ok in _values(rule):
        if name == "min_interval" and value >= SensorPathConfig().max_gap:
            continue
        # the torque's window within the derivative's (a row waits for k samples)
        other = {"torque_half_window": 0} if name == "derivative_half_window" else {}
        if name == "torque_half_window":
            other = {"derivative_half_window": RANGES["derivative_half_window"].hi}
        if ok:
            SensorPathConfig(**{name: value}, **other)
        else:
            with pytest.raises(InvalidParameterError) as exc:
                SensorPathConfig(**{name: value}, **other)
            assert str(exc.value) == rule.why_not(value)
    with pytest.raises(InvalidParameterError, match="below max_gap"):
        SensorPathConfig(max_gap=1e-3, min_interval=1e-3)
    with pytest.raises(InvalidParameterError, match="must not exceed derivative_half_window"):
        SensorPathConfig(derivative_half_window=2, torque_half_window=3)


def test_the_writer_follows_the_table(tmp_path):
    rule = RANGES["flush_interval"]
    for value, ok in _values(rule):
        if ok:
            DurableBagWriter(tmp_path / f"ok_{value}", "mcap", value).close()
        else:
            with pytest.raises(InvalidParameterError) as exc:
                DurableBagWriter(tmp_path / "bad", "mcap", value)
            assert str(exc.value) == rule.why_not(value)
    with pytest.raises(InvalidParameterError, match="storage must be one of mcap, sqlite3"):
        DurableBagWriter(tmp_path / "bad", "rosbag1")


def test_the_start_ramp_follows_the_table_in_the_config_and_the_schedule(robot, gait, tmp_path):
    from scalf_energy_ros.model.description.config import start_cycles_from_params
    from scalf_energy_ros.monitor.schedule import GaitSchedule
    rule = RANGES["start_cycles"]
    assert start_cycles_from_params(load_params(None)) == 0.0
    assert start_cycles_from_params({}) == 0.0              # a config without it: no ramp
    for value, ok in _values(rule):
        if ok:
            assert start_cycles_from_params({"start_cycles": value}) == value
            GaitSchedule(robot, gait, "paper", 0.0, start_cycles=value)
        else:
            for door in (lambda: start_cycles_from_params({"start_cycles": value}),
                         lambda: GaitSchedule(robot, gait, "paper", 0.0, start_cycles=value)):
                with pytest.raises(InvalidParameterError) as exc:
                    door()
                assert str(exc.value) == rule.why_not(float(value))
    config = tmp_path / "ramp.yaml"
    config.write_text(re.sub(r"(?m)^(\s*start_cycles:)\s*\S+", r"\g<1> 4.0",
                             default_config_path().read_text(), count=1))
    with pytest.raises(InvalidParameterError, match=r"^start_cycles=4.0 is outside \[0, 3\]$"):
        start_cycles_from_params(load_params(config))
