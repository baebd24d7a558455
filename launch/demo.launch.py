"""The demo as a launch file: SCalf's twin (or the kinematic robot), the trajectory publisher,
the energy monitor and the bag recorder, in a namespace, on simulation time.

    ros2 launch scalf_energy_ros demo.launch.py namespace:=robot1 use_sim_time:=true

Arguments: ``namespace`` (default: none), ``use_sim_time`` (true: every node follows the twin's
``/clock``), ``robot`` (``physics``: the MuJoCo twin, ``kinematic``: the model's own replay),
``params_file`` (the robot and gait config; default the installed config/scalf.yaml), ``overlay``
(a config laid over it, e.g. config/twins/position_loops.yaml; docs/robots.md), ``record``
(true: a bag under ``bag_dir``, default ``scalf_<date>_<time>`` in the working directory),
``dashboard`` (a port: the live energy dashboard on http://127.0.0.1:PORT/; '': none),
``foxglove`` (a port: with ``dashboard``, the Foxglove WebSocket protocol beside it). Where
Jazzy's robot_state_publisher is installed it runs on the robot's URDF (docs/ros.md).
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, GroupAction, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from scalf_energy_ros.launching import (common_arguments, has_robot_state_publisher,
                                        robot_description, scope, truthy)

PACKAGE = "scalf_energy_ros"


def _port(context, name):
    """The TCP port the launch argument ``name`` gives, None for ''."""
    text = LaunchConfiguration(name).perform(context).strip()
    if not text:
        return None
    if not text.isdigit() or not 0 <= int(text) <= 65535:
        raise RuntimeError(f"{name}:={text}: must be a TCP port, 0-65535 ('': none)")
    return int(text)


def _nodes(context):
    actions, params_files = scope(context)
    sim_time = truthy(LaunchConfiguration("use_sim_time").perform(context))
    robot = LaunchConfiguration("robot").perform(context)
    common = [*params_files, {"use_sim_time": sim_time}]
    rsp = has_robot_state_publisher()
    if robot == "physics":
        # the twin is the clock: it never follows /clock itself
        actions.append(Node(package=PACKAGE, executable="scalf_physics_sim", output="screen",
                            parameters=[*params_files, {"publish_robot_description": not rsp}]))
    elif robot == "kinematic":
        actions.append(Node(package=PACKAGE, executable="scalf_sim", output="screen",
                            parameters=[*params_files, {"use_sim_time": False}]))
    else:
        raise RuntimeError(f"robot:={robot}: must be physics or kinematic")
    actions += [Node(package=PACKAGE, executable="trajectory_publisher", output="screen",
                     parameters=common),
                Node(package=PACKAGE, executable="energy_monitor", output="screen",
                     parameters=common)]
    if truthy(LaunchConfiguration("record").perform(context)):
        actions.append(Node(package=PACKAGE, executable="bag_recorder", output="screen",
                            parameters=common + [{"out": LaunchConfiguration("bag_dir")
                                                  .perform(context)}]))
    port = _port(context, "dashboard")
    foxglove = _port(context, "foxglove")
    if foxglove is not None and port is None:
        raise RuntimeError(f"foxglove:={foxglove} serves beside the dashboard: "
                           "give dashboard:=PORT")
    if port is not None:
        actions.append(Node(package=PACKAGE, executable="energy_dashboard", output="screen",
                            parameters=[{"port": port, "use_sim_time": sim_time,
                                         "foxglove_port": -1 if foxglove is None
                                         else foxglove}]))
    if rsp:
        actions.append(Node(package="robot_state_publisher", executable="robot_state_publisher",
                            output="screen",
                            parameters=[{"robot_description": robot_description(params_files),
                                         "use_sim_time": sim_time}]))
    return [GroupAction(actions)]


def generate_launch_description():
    return LaunchDescription(common_arguments() + [
        DeclareLaunchArgument("use_sim_time", default_value="true",
                              description="follow the twin's /clock (robot:=physics)"),
        DeclareLaunchArgument("robot", default_value="physics",
                              description="physics (MuJoCo twin) or kinematic"),
        DeclareLaunchArgument("record", default_value="true", description="record a bag"),
        DeclareLaunchArgument("bag_dir", default_value="",
                              description="bag directory to create ('': scalf_<date>_<time>)"),
        DeclareLaunchArgument("dashboard", default_value="",
                              description="a port: serve the live energy dashboard on "
                                          "http://127.0.0.1:PORT/ ('': none)"),
        DeclareLaunchArgument("foxglove", default_value="",
                              description="a port: with dashboard, also serve the Foxglove "
                                          "WebSocket protocol on ws://127.0.0.1:PORT ('': none)"),
        OpaqueFunction(function=_nodes),
    ])
