"""The rclpy message class of a ROS type name, for the nodes that handle topics by their type
(the recorder, the Foxglove bridge)."""
from __future__ import annotations

import importlib


def ros_type(msgtype: str):
    """The rclpy message class of 'pkg/msg/Type', or None."""
    try:
        pkg, _, name = msgtype.split("/")
        return getattr(importlib.import_module(f"{pkg}.msg"), name)
    except (ValueError, ImportError, AttributeError):
        return None
