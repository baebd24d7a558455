"""Energy model of the hydraulic quadruped SCalf as ROS 2 software (Yang et al., 2019)."""

__version__ = "0.1.0"
