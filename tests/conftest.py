"""Shared fixtures: the robot and default gait from the package's own config/ YAML."""
from __future__ import annotations

import pathlib

import pytest

from scalf_energy_ros.model.config import load_config

REPO = pathlib.Path(__file__).resolve().parents[1]
CONFIG = REPO / "config" / "scalf.yaml"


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
