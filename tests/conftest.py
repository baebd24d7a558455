"""Shared fixtures: the robot and default gait from the package's own config/ YAML."""
from __future__ import annotations

import pathlib
import signal

import pytest

from scalf_energy_ros.model.config import load_config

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
def gait(loaded):
    return loaded[1]


from ros_harness import domain, probe  # noqa: E402,F401  (fixtures for the DDS tests)
