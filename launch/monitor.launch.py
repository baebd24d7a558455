"""The energy monitor and the recorder for a real robot, on the robot's own topic names.

    ros2 launch scalf_energy_ros monitor.launch.py namespace:=robot1 \
        cylinder_states:=/robot1/hydraulics/cylinders odom:=/robot1/odometry/filtered

The monitor reads ``scalf/cylinder_states`` (CylinderState), ``scalf/odom`` (Odometry) and
``scalf/gait_parameters``; the arguments remap them onto the robot's names (empty: unchanged).
``use_sim_time`` for a robot that plays back a bag with ``--clock``. ``monitor_prefix`` runs
the monitor under a command, e.g. ``monitor_prefix:='nice -n -10'`` or ``'chrt -f 50'``: on a
robot computer busy with other work, the priority that keeps a 4 kHz sensor stream whole
(docs/performance.md, Live).
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, GroupAction, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from scalf_energy_ros.launching import common_arguments, scope, truthy

REMAPPABLE = {"cylinder_states": "scalf/cylinder_states", "odom": "scalf/odom",
              "gait_parameters": "scalf/gait_parameters"}


def _nodes(context):
    actions, params_files = scope(context)
    sim_time = truthy(LaunchConfiguration("use_sim_time").perform(context))
    remaps = [(ours, theirs) for arg, ours in REMAPPABLE.items()
              if (theirs := LaunchConfiguration(arg).perform(context))]
    common = [*params_files, {"use_sim_time": sim_time}]
    prefix = LaunchConfiguration("monitor_prefix").perform(context).strip() or None
    actions.append(Node(package="scalf_energy_ros", executable="energy_monitor",
                        output="screen", parameters=common, remappings=remaps, prefix=prefix))
    if truthy(LaunchConfiguration("record").perform(context)):
        actions.append(Node(package="scalf_energy_ros", executable="bag_recorder",
                            output="screen", parameters=common, remappings=remaps))
    return [GroupAction(actions)]


def generate_launch_description():
    return LaunchDescription(
        common_arguments()
        + [DeclareLaunchArgument("use_sim_time", default_value="false",
                                 description="follow /clock"),
           DeclareLaunchArgument("record", default_value="true", description="record a bag"),
           DeclareLaunchArgument("monitor_prefix", default_value="",
                                 description="a command the monitor runs under, e.g. "
                                             "'nice -n -10' ('': none)")]
        + [DeclareLaunchArgument(arg, default_value="",
                                 description=f"the robot's topic for {ours} ('': unchanged)")
           for arg, ours in REMAPPABLE.items()]
        + [OpaqueFunction(function=_nodes)])
