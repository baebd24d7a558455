"""The estimate's fields, declared once (monitor/fields.py): the .msg, the monitor's output, the
report's summary, its table columns, the fleet table and the docs all agree with the table."""
import pathlib

import pytest

from bag_helpers import make_bag
from scalf_energy_ros.analysis.analyze import analyze_bag
from scalf_energy_ros.analysis.report import SUMMARY_COLUMNS, summary_csv
from scalf_energy_ros.bag.typestore import typestore
from scalf_energy_ros.fleet.table import COLUMNS as FLEET_COLUMNS
from scalf_energy_ros.monitor import fields
from scalf_energy_ros.monitor.monitor import EnergyMonitorCore, MonitorConfig

ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def result(tmp_path_factory, robot, gait):
    path = tmp_path_factory.mktemp("fields") / "bag"
    make_bag(path, robot, gait, seconds=3.0)
    return analyze_bag(path, robot)


def test_the_msg_file_is_the_table():
    assert (ROOT / "msg_defs/msg/EnergyEstimate.msg").read_text() == fields.render_msg(), \
        "regenerate: python -m scalf_energy_ros.monitor.fields --write"


def test_the_message_type_has_exactly_the_fields_of_the_table():
    msgdef = typestore().fielddefs["scalf_energy_msgs/msg/EnergyEstimate"][1]
    assert [name for name, _ in msgdef] == ["header", *fields.NAMES]


def test_the_docs_tables_are_the_table():
    for doc, (name, make) in fields.TABLES.items():
        text = (ROOT / doc).read_text()
        assert fields.render(text, name, make) == text, \
            f"{doc}: regenerate with python -m scalf_energy_ros.monitor.fields --write"


def test_the_monitor_gives_exactly_the_fields(robot, gait):
    snap = EnergyMonitorCore(robot, MonitorConfig()).snapshot()
    assert tuple(snap) == fields.NAMES


def test_the_summary_has_exactly_the_declared_keys(result):
    present = tuple(result.summary)
    assert present == tuple(k.key for k in fields.SUMMARY if k.always or k.key in present)
    assert set(fields.SUMMARY_KEYS) - set(present) == {"actuator_name_problem"}


def test_the_naming_rule_holds_where_no_reason_is_given():
    units = set(fields.UNIT_SUFFIX)
    for key in fields.SUMMARY:
        if key.live is None:
            assert not key.because
            continue
        field = fields.BY_NAME[key.live]
        assert field.unit in units, field
        assert key.unit == field.unit, key
        follows = key.key == fields.report_key(field)
        assert follows != bool(key.because), (key.key, fields.report_key(field), key.because)
    assert sum(bool(k.because) for k in fields.SUMMARY) == 4


def test_the_tables_take_their_columns_from_the_declaration(result):
    declared = set(fields.SUMMARY_KEYS)
    assert [c for c in SUMMARY_COLUMNS if c in declared] == list(fields.summary_columns())
    header = summary_csv([result]).splitlines()[0].split(",")
    assert header == SUMMARY_COLUMNS
    fleet = [c for c, _ in FLEET_COLUMNS]
    for column, kind in FLEET_COLUMNS:
        if column in declared:
            unit = next(k.unit for k in fields.SUMMARY if k.key == column)
            assert kind == ("float64" if unit else kind), column
    assert {"energy_j", "energy_cost_j_per_m", "whole_cycles"} <= set(fleet)


def test_what_the_reports_read_of_a_summary_is_declared():
    """The Markdown report and the twin's report read summary keys by name (``s`` is the
    summary there): each must be a declared key, or a typo would print '-' for ever."""
    import re
    package = ROOT / "scalf_energy_ros"
    for path in (package / "analysis" / "report.py", package / "physics" / "report.py"):
        keys = set(re.findall(r"\bs(?:\.get\(|\[)[\"'](\w+)[\"']", path.read_text()))
        assert keys, path
        assert keys <= set(fields.SUMMARY_KEYS), (path.name, keys - set(fields.SUMMARY_KEYS))
