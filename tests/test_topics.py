"""One table of topics (name, type, QoS): the nodes, the bag writer and the docs agree with it."""
import re

import pytest

from scalf_energy_ros import topics
from scalf_energy_ros.bag import qos as bag_qos
from conftest import REPO

WORDS = {topics.SENSOR: "sensor", topics.COMMAND: "command", topics.LATCHED: "latched"}


def test_every_recorded_topic_is_in_the_table_and_matched_in_any_namespace():
    for name in topics.RECORDED:
        assert topics.topic_of(name) is not None, name
        assert topics.topic_of("/robot1/" + name.lstrip("/")).name == name
    assert topics.qos_of("/robot1/scalf/odom") == topics.SENSOR
    assert topics.qos_of("/someone/elses/topic") == topics.COMMAND
    # the bag writer's default for a topic without a live publisher is the table's
    assert bag_qos.default_profile("/scalf/gait_parameters") == topics.LATCHED


def test_the_docs_topic_tables_say_the_tables_qos_and_type():
    """Every topic row of docs/nodes.md (| `name` | in/out | `type` | QoS | ...) names the
    table's type and, for a publisher, the table's QoS word."""
    rows = re.findall(r"^\| `([^`]+)` \| (in|out) \| `?([\w/]+)`? \| ([^|]+) \|",
                      (REPO / "docs" / "nodes.md").read_text(), re.M)
    checked = 0
    for name, direction, type_, qos in rows:
        entry = topics.TABLE.get(name)
        if entry is None:
            continue                         # a parameter-named topic (joint_state_topic)
        assert entry.type.replace("/msg/", "/").endswith(type_.split("/")[-1]), (name, type_)
        word = WORDS.get(entry.qos)
        if direction == "out" and word is not None:
            assert qos.strip() == word, (name, qos)
        checked += 1
    assert checked >= 15


def test_nodes_offer_the_tables_qos():
    pytest.importorskip("rclpy")
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
    from scalf_energy_ros.nodes.qos import qos_for
    odom = qos_for(topics.ODOM)
    assert odom.reliability == ReliabilityPolicy.BEST_EFFORT and odom.depth == 200
    gait = qos_for("/robot1/" + topics.GAIT_PARAMETERS)
    assert gait.durability == DurabilityPolicy.TRANSIENT_LOCAL and gait.depth == 1
    assert qos_for(topics.CYLINDER_STATES, depth=17).depth == 17
