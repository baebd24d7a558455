"""SCalf's MuJoCo twin alone: the robot on the bus, publishing ``/clock`` (docs/physics.md).

    ros2 launch scalf_energy_ros twin.launch.py namespace:=robot1 real_time_factor:=1.0 base:=free
    ros2 launch scalf_energy_ros twin.launch.py overlay:=config/twins/position_loops.yaml

It stands until setpoints arrive on ``scalf/joint_setpoints`` (from a trajectory publisher or a
controller of your own) and publishes ``scalf/cylinder_states``, ``scalf/odom``,
``joint_states``, ``scalf/foot_contacts``, ``robot_description`` and ``/clock``.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, GroupAction, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from scalf_energy_ros.launching import common_arguments, scope


def _nodes(context):
    actions, params_files = scope(context)
    rtf = float(LaunchConfiguration("real_time_factor").perform(context))
    given = {"real_time_factor": rtf}
    base = LaunchConfiguration("base").perform(context)
    if base:                       # else the config's physics.base (the rig)
        given["physics.base"] = base
    actions.append(Node(package="scalf_energy_ros", executable="scalf_physics_sim",
                        output="screen", parameters=[*params_files, given]))
    return [GroupAction(actions)]


def generate_launch_description():
    return LaunchDescription(common_arguments() + [
        DeclareLaunchArgument("real_time_factor", default_value="1.0",
                              description="simulated seconds per wall second"),
        DeclareLaunchArgument("base", default_value="",
                              description="rig or free (default: the config's physics.base)"),
        OpaqueFunction(function=_nodes),
    ])
