"""Shared fixtures: the robot and default gait from the package's own config/ YAML."""
from __future__ import annotations

import pathlib
import signal

import pytest

from scalf_energy_ros.model.description.config import load_config

REPO = pathlib.Path(__file__).resolve().parents[1]
CONFIG = REPO / "config" / "scalf.yaml"

# A suite started as a background job of a non-interactive shell (a CI step, `make test &`)
# inherits SIGINT as ignored, and every process it starts would too: the tests that stop a node
# or a command by SIGINT (a terminal's Ctrl-C) would then see it ignored. An installed handler,
# unlike an ignored signal, is reset to the default in a child at exec.
signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture(scope="session")
def config_path() -> pathlib.Path:
    return CONFIG


@pytest.fixture(scope="session")
def loaded():
    return load_config(CONFIG)


@pytest.fixture(scope="session")
def robot(loaded):
    return loaded[0]


@pytest.fixture(scope="session")
def planar_robot(robot):
    """SCalf with the paper's planar leg (hip and knee pitch only): for the paper's equations
    on its two joints."""
    return robot.planar()


@pytest.fixture(scope="session")
def gait(loaded):
    return loaded[1]


@pytest.fixture(scope="session")
def support(loaded):
    """The config's support model: what the nodes and the commands use by default."""
    return loaded[2]


from ros_harness import domain, probe  # noqa: E402,F401  (fixtures for the DDS tests)


def pytest_collection_modifyitems(config, items):
    """The test files with the most slow or DDS tests first (a stable sort: each file's tests
    keep their order): pytest-xdist hands a file to the next free worker, so the long files start
    early and the run does not end with one of them running alone."""
    import collections
    weight = collections.Counter(
        item.module.__name__ for item in items
        if item.get_closest_marker("slow") or item.get_closest_marker("ros"))
    items.sort(key=lambda item: -weight[item.module.__name__])
