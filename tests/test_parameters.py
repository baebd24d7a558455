"""The parameter schema (nodes/parameters.py): one table for declaration, validation and docs."""
import pathlib

import pytest

from scalf_energy_ros.nodes import parameters as P

DOCS = pathlib.Path(__file__).resolve().parents[1] / "docs" / "nodes.md"


def test_docs_tables_are_the_schema():
    text = DOCS.read_text()
    assert P.render(text) == text, ("docs/nodes.md is out of date: run "
                                    "python -m scalf_energy_ros.nodes.parameters --write docs/nodes.md")


@pytest.mark.parametrize("node, name, value, words", [
    ("trajectory_publisher", "step_length", 5.0, "outside [0.01, 1]"),
    ("trajectory_publisher", "support_model", "moon", "one of paper, physical"),
    ("trajectory_publisher", "publish_rate", float("nan"), "finite"),
    ("energy_monitor", "derivative_half_window", 0, "outside [1, 50]"),
    ("energy_monitor", "cost_window_cycles", 0, "outside [1, 1000]"),
    ("energy_monitor", "publish_rate", True, "must be a number"),
    ("energy_monitor", "clock_jump_samples", 2.5, "whole number"),
    ("bag_recorder", "storage", "tape", "one of mcap, sqlite3"),
    ("bag_recorder", "topics", "/a", "list of strings"),
])
def test_invalid_values_named_with_their_limit(node, name, value, words):
    with pytest.raises(P.ParameterError, match=words.replace("[", r"\[").replace("]", r"\]")):
        P.validate(P.SCHEMAS[node], {name: value})


def test_defaults_pass_their_own_checks(config_path):
    from scalf_energy_ros.model.description.config import load_params
    config = load_params(config_path)
    for schema in P.SCHEMAS.values():
        P.validate(schema, {p.name: p.default_from(config) for p in schema})


def test_monitor_defaults_are_the_model_cores():
    """One source for the sensor path's defaults: SensorPathConfig, not a copy."""
    from scalf_energy_ros.model.sensing.rules import SensorPathConfig
    table = P.by_name(P.ENERGY_MONITOR)
    cfg = SensorPathConfig()
    for name in ("max_gap", "max_future", "clock_jump_samples", "derivative_half_window"):
        assert table[name].default == getattr(cfg, name)
