"""The constructor block every node of the package shares, once: the node's name, its robot
from the read-only ``robot.*`` parameters (config/ or ``--params-file``), its own parameters
from the schema (nodes/parameters.py) with live changes validated by it, and publishers and
subscriptions with the QoS of the topic table (``topics.TABLE``)."""
from __future__ import annotations

from typing import Callable, Dict, Optional, Sequence

from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node

from ..model.description.params import RobotParameters
from .declare import (config_defaults, declare_robot_parameters, declare_schema, result,
                      schema_check)
from .parameters import Param
from .qos import qos_for


class ScalfNode(Node):
    """A node of the package. Subclasses set ``NODE_NAME`` and ``SCHEMA``, may override
    :meth:`validate_parameters` (checks beyond the schema) and define ``apply_parameters``
    (called after a change is accepted)."""

    NODE_NAME: str = ""
    SCHEMA: Sequence[Param] = ()

    def __init__(self, *, with_robot: bool = True, config: Optional[Dict[str, object]] = None,
                 overrides: Optional[Dict[str, object]] = None, **kwargs) -> None:
        super().__init__(self.NODE_NAME, **kwargs)
        self.config = config_defaults() if config is None else config
        self.robot: Optional[RobotParameters] = (
            declare_robot_parameters(self, self.config) if with_robot else None)
        self.values = declare_schema(self, self.SCHEMA, self.config, overrides)
        self.add_on_set_parameters_callback(self.validate_parameters)
        apply = getattr(self, "apply_parameters", None)
        if apply is not None:
            self.add_post_set_parameters_callback(apply)

    def validate_parameters(self, params) -> SetParametersResult:
        """Refuse a change that breaks the schema (type, range, read-only), with the reason."""
        why = schema_check(self.SCHEMA, params)
        return result(why is None, why or "")

    def publisher(self, msg_type, topic: str, depth: Optional[int] = None):
        """A publisher on ``topic`` with the table's QoS."""
        return self.create_publisher(msg_type, topic, qos_for(topic, depth))

    @staticmethod
    def heard(publisher) -> bool:
        """Whether a subscription is matched to ``publisher`` now. A message of a volatile
        topic that no subscription is matched to reaches no one, and one that joins later
        does not get it, so a high-rate stream is not built for no one (the setpoint
        publisher's foot trajectory and joint commands, 57 µs a tick at 500 Hz; the twin's
        state streams). A latched (transient-local) topic is always published."""
        return publisher.get_subscription_count() > 0

    def subscribe(self, msg_type, topic: str, callback: Callable, depth: Optional[int] = None,
                  **kwargs):
        """A subscription on ``topic`` with the table's QoS (``depth``: its own queue)."""
        return self.create_subscription(msg_type, topic, callback, qos_for(topic, depth),
                                        **kwargs)
