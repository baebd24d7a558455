"""What the launch files in launch/ share: the config they default to, the URDF they hand to
robot_state_publisher, and the test for it (no ROS import at module level: the launch files run
in the launch process)."""
from __future__ import annotations

import pathlib

from .errors import ScalfError


class LaunchArgumentError(ScalfError):
    """A launch argument that is not what it must be."""


def truthy(text: str) -> bool:
    """A launch argument's boolean ("true"/"false", "1"/"0", as ROS spells them)."""
    value = str(text).strip().lower()
    if value in ("true", "1", "yes", "on"):
        return True
    if value in ("false", "0", "no", "off", ""):
        return False
    raise LaunchArgumentError(f"{text!r} is not a boolean (true or false)")


def default_params_file() -> str:
    """The installed config/scalf.yaml (or $SCALF_ENERGY_CONFIG)."""
    from .model.description.config import default_config_path
    return str(default_config_path())


def robot_description(params_files) -> str:
    """The URDF of the robot that ``params_files`` describe (one file, or several laid in
    order: ``load_params``; physics/urdf.py)."""
    from .model.description.config import load_params, robot_from_params
    from .physics.params import physics_from_params
    from .physics.urdf import build_urdf
    params = load_params(params_files)
    return build_urdf(robot_from_params(params), physics_from_params(params))


def has_robot_state_publisher() -> bool:
    """Whether Jazzy's robot_state_publisher is installed (it is not on PyPI)."""
    try:
        from ament_index_python.packages import (PackageNotFoundError,
                                                 get_package_prefix)
    except ImportError:
        return False
    try:
        prefix = pathlib.Path(get_package_prefix("robot_state_publisher"))
    except PackageNotFoundError:
        return False
    return (prefix / "lib" / "robot_state_publisher" / "robot_state_publisher").exists()


def common_arguments():
    """The arguments every launch file of the package takes: ``namespace``, ``params_file``,
    ``overlay``."""
    from launch.actions import DeclareLaunchArgument
    return [DeclareLaunchArgument("namespace", default_value="", description="robot namespace"),
            DeclareLaunchArgument("params_file", default_value="",
                                  description="robot and gait config (default: the installed "
                                              "config/scalf.yaml)"),
            DeclareLaunchArgument("overlay", default_value="",
                                  description="a config laid over params_file, its values "
                                              "winning (config/twins/position_loops.yaml; "
                                              "docs/robots.md)")]


def scope(context):
    """``(actions, params_files)``: the namespace push (if any) the nodes go after, and the
    config files in the order a node reads them (the config, then the overlay), from the
    common arguments."""
    from launch.substitutions import LaunchConfiguration
    from launch_ros.actions import PushRosNamespace
    ns = LaunchConfiguration("namespace").perform(context)
    params_file = LaunchConfiguration("params_file").perform(context) or default_params_file()
    overlay = LaunchConfiguration("overlay").perform(context)
    return ([PushRosNamespace(ns)] if ns else []), [params_file] + ([overlay] if overlay else [])
