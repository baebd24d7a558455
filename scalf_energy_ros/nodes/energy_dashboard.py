"""energy_dashboard: the robot's energy on a web page, live (docs/dashboard.md).

Subscribes, in its namespace, to scalf/energy, scalf/gait_parameters, scalf/optimizer_state and
the shared /diagnostics (its own robot's statuses only), and serves one page at
``http://<bind>:<port>/`` updated ``update_rate`` times a second (dashboard/server.py). With
``foxglove_port`` (not -1) it also serves the Foxglove WebSocket protocol on the same address
(dashboard/foxglove_bridge.py): :data:`FOXGLOVE_TOPICS`, in its namespace, forwarded as the bus'
own CDR bytes. It publishes nothing and commands nothing. The messages become plain values
here; what the page shows is dashboard/state.py's.
"""
from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray
from scalf_energy_msgs.msg import EnergyEstimate, GaitParameters, OptimizerState

from .. import topics
from ..dashboard.server import DashboardServer, is_loopback
from ..dashboard.state import ESTIMATE_FIELDS, GAIT_FIELDS, DashboardState
from ..errors import ScalfError
from .base import ScalfNode
from .msg_types import ros_type
from .parameters import ENERGY_DASHBOARD
from .process import spin_nodes
from .stamps import to_sec

# what the Foxglove app gets: what the page shows, and the cylinders the shipped layout plots
FOXGLOVE_TOPICS = (topics.ENERGY, topics.CYLINDER_STATES, topics.GAIT_PARAMETERS,
                   topics.OPTIMIZER_STATE, topics.DIAGNOSTICS)

OPTIMIZER_FIELDS = ("phase", "reason", "trial", "evaluations", "budget", "target_velocity",
                    "measured_energy_cost", "measured_velocity", "measurement_counts",
                    "best_energy_cost")


class DashboardError(ScalfError):
    """The page cannot be served (the port is taken, the address is not this machine's)."""


def _gait(msg: GaitParameters) -> dict:
    return {k: getattr(msg, k) for k in GAIT_FIELDS}


class EnergyDashboard(ScalfNode):
    NODE_NAME = "energy_dashboard"
    SCHEMA = ENERGY_DASHBOARD

    def __init__(self, **kwargs) -> None:
        super().__init__(with_robot=False, **kwargs)
        v = self.values
        self.state = DashboardState(self.get_namespace())
        self.server = DashboardServer(self.state, int(v["port"]), str(v["bind"]),
                                      float(v["update_rate"]))
        try:
            self.server.start()
        except OSError as exc:
            raise DashboardError(f"cannot listen on {v['bind']}:{v['port']}: "
                                 f"{exc.strerror or exc}") from None
        if not is_loopback(str(v["bind"])):
            self.get_logger().warn(
                f"listening on {v['bind']}, beyond this machine: anyone who reaches it can read "
                "the robot's energy (read-only; nothing can be commanded)")
        self.get_logger().info(f"the dashboard is at {self.server.url}")
        self.foxglove = None
        if int(v["foxglove_port"]) >= 0:
            self._serve_foxglove(int(v["foxglove_port"]), str(v["bind"]))
        self.subscribe(EnergyEstimate, topics.ENERGY, self._on_energy)
        self.subscribe(GaitParameters, topics.GAIT_PARAMETERS, self._on_gait)
        self.subscribe(OptimizerState, topics.OPTIMIZER_STATE, self._on_optimizer)
        self.subscribe(DiagnosticArray, topics.DIAGNOSTICS, self._on_diagnostics)

    def _serve_foxglove(self, port: int, bind: str) -> None:
        from ..bag.typestore import typestore
        from ..dashboard.foxglove_bridge import FoxgloveBridge
        try:
            self.foxglove = FoxgloveBridge(port, bind, name=self.get_fully_qualified_name())
        except ScalfError:
            self.server.stop()
            raise
        store, ns = typestore(), self.get_namespace()
        for relative in FOXGLOVE_TOPICS:
            topic, msgtype = topics.in_namespace(relative, ns), topics.TABLE[relative].type
            self.foxglove.add(topic, msgtype, store.generate_msgdef(msgtype, ros_version=2)[0])
            self.subscribe(ros_type(msgtype), relative,
                           lambda data, t=topic: self.foxglove.forward(
                               t, data, self.get_clock().now().nanoseconds), raw=True)
        self.get_logger().info(f"Foxglove: open {self.foxglove.url} in the Foxglove app "
                               "(Open connection, Foxglove WebSocket)")

    @property
    def url(self) -> str:
        return self.server.url

    @property
    def foxglove_url(self) -> str:
        """The Foxglove WebSocket address ('' when off)."""
        return self.foxglove.url if self.foxglove is not None else ""

    def _on_energy(self, msg: EnergyEstimate) -> None:
        self.state.add_estimate(to_sec(msg.header.stamp),
                                {k: getattr(msg, k) for k in ESTIMATE_FIELDS},
                                list(msg.leg_name), list(msg.leg_total_power),
                                list(msg.leg_energy))

    def _on_gait(self, msg: GaitParameters) -> None:
        self.state.set_gait(_gait(msg))

    def _on_optimizer(self, msg: OptimizerState) -> None:
        best = _gait(msg.best) if msg.best_energy_cost > 0 else None
        self.state.set_optimizer({k: getattr(msg, k) for k in OPTIMIZER_FIELDS}, best)

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        ns = self.get_namespace()
        for status in msg.status:
            if topics.diagnostic_in_namespace(status.name, ns):
                self.state.set_diagnostic(status.name, int.from_bytes(status.level, "little")
                                          if isinstance(status.level, bytes)
                                          else int(status.level), status.message,
                                          {kv.key: kv.value for kv in status.values})

    def destroy_node(self) -> None:
        self.server.stop()
        if self.foxglove is not None and not self.foxglove.stop():
            self.get_logger().warn("a stalled Foxglove viewer held the shutdown; not waiting "
                                   "for it")
        super().destroy_node()


def main(args=None) -> int:
    """``ros2 run scalf_energy_ros energy_dashboard``."""
    return spin_nodes([EnergyDashboard], args=args)


if __name__ == "__main__":
    raise SystemExit(main())
