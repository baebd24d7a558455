"""``scalf-energy urdf``: the robot's URDF, as the launch files give robot_state_publisher."""
from __future__ import annotations

from .common import add_config_option


def register(sub) -> None:
    """Add the sub-command."""
    p = sub.add_parser("urdf", help="print the robot's URDF (robot_description) of the config",
                       description="The URDF that the launch files hand robot_state_publisher "
                                   "(links, joints, limits and inertias of the config; "
                                   "docs/ros.md), on standard output.")
    add_config_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    """Build and print."""
    from ..model.description.config import load_params, robot_from_params
    from ..physics.params import physics_from_params
    from ..physics.urdf import build_urdf
    params = load_params(args.config)
    print(build_urdf(robot_from_params(params), physics_from_params(params)), end="")
    return 0
