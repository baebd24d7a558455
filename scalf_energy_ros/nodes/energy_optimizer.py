"""energy_optimizer: closed-loop energy seeking on the bus (a thin adapter over seek.loop).

Reads the monitor's ``scalf/energy`` and the publisher's ``scalf/gait_parameters``; commands each
candidate gait through the trajectory publisher's parameter service (validated by it, applied at
its next cycle boundary and blended); publishes its state on ``scalf/optimizer_state`` and
``/diagnostics``. It holds the best measured gait when paused, when the monitor goes quiet,
when the budget is spent and on shutdown.
"""
from __future__ import annotations

import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from scalf_energy_msgs.msg import EnergyEstimate, GaitParameters, OptimizerState

from .. import topics
from .parameters import ENERGY_OPTIMIZER
from ..model.description.params import GAIT_PARAMETER_NAMES, Gait
from ..seek.evaluation import EvaluationRule
from ..seek.loop import DONE, PAUSED, Estimate, SeekLoop, same_gait
from ..seek.seeker import EnergySeeker, SeekError
from ..seek.space import SearchSpace, parse_params
from ..studies.optimize import bounds_from_params
from .base import ScalfNode
from .process import spin_nodes
from .stamps import now_sec

SHUTDOWN_COMMAND_TIMEOUT = 3.0     # s the node waits, on shutdown, for the best gait to be set


def _seconds(t) -> float:
    return t.sec + 1e-9 * t.nanosec


class EnergyOptimizer(ScalfNode):
    """See the module's doc."""

    NODE_NAME = "energy_optimizer"
    SCHEMA = ENERGY_OPTIMIZER

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        v = self.values
        self._params = parse_params(v["search_params"])
        self._rule = EvaluationRule(settle_cycles=int(v["settle_cycles"]),
                                    eval_cycles=int(v["eval_cycles"]),
                                    speed_band=float(v["speed_band"]),
                                    objective=str(v["objective"]))
        self._velocity = float(v["target_velocity"])
        self._cmd_vel = None
        self.loop = SeekLoop(self._make_seeker, self._rule,
                             monitor_timeout=float(v["monitor_timeout"]))
        self._frame = v["base_frame"]
        self._client = AsyncParameterClient(self, v["publisher"])
        self.pub_state = self.publisher(OptimizerState, topics.OPTIMIZER_STATE)
        self.pub_diag = self.publisher(DiagnosticArray, topics.DIAGNOSTICS)
        self.subscribe(EnergyEstimate, topics.ENERGY, self._on_energy)
        self.subscribe(GaitParameters, topics.GAIT_PARAMETERS, self._on_gait)
        self.subscribe(Twist, topics.CMD_VEL, self._on_cmd_vel)
        # the robot's falls: a status of this robot's namespace whose "falls" count grows
        self.subscribe(DiagnosticArray, topics.DIAGNOSTICS, self._on_diagnostics)
        self._falls: dict = {}
        self.create_timer(0.05, self._tick)
        self.create_timer(1.0 / float(v["state_rate"]), self._publish_state)

    # -- the search -----------------------------------------------------------------------------
    def _target(self) -> float:
        return self._velocity if self._velocity > 0 else (self._cmd_vel or 0.0)

    def _make_seeker(self, start: Gait) -> EnergySeeker:
        g = lambda n: self.get_parameter(n).value  # noqa: E731
        bounds = bounds_from_params(self.config)
        space = SearchSpace(self.robot, start, bounds, self._target(), g("support_model"),
                            self._params)
        if not space.reachable():
            raise SeekError(f"no feasible gait reaches {space.velocity:g} m/s inside the "
                            f"config's optimize box: no search")
        priors = [("in force", {n: float(getattr(start, n)) for n in self._params})]
        if g("model_prior"):
            from ..seek.priors import model_priors
            priors.extend(model_priors(self.robot, space, self._rule.objective))
        self.get_logger().info(f"searching {', '.join(self._params)} at {space.velocity:g} m/s "
                               f"({g('budget')} evaluations)")
        return EnergySeeker(space, int(g("budget")), seed=int(g("seed")), priors=priors,
                            objective=self._rule.objective)

    def _tick(self) -> None:
        if self._target() <= 0:
            return                          # no speed to hold yet (target_velocity 0, no cmd_vel)
        before = (self.loop.phase, self.loop.evaluations_done())
        gait = self.loop.tick(now_sec(self))
        if gait is not None:
            self._command(gait)
        if (self.loop.phase, self.loop.evaluations_done()) != before:
            self._publish_state()
            self._log_change()

    def _gait_parameters(self, gait: Gait) -> list:
        """The publisher's parameters of a candidate: the gait and the search's support model
        (its feed-forward torques: a trial on the bus is the experiment ``tune`` makes)."""
        return [Parameter(n, value=float(getattr(gait, n))) for n in GAIT_PARAMETER_NAMES] + [
            Parameter("support_model", value=str(self.get_parameter("support_model").value))]

    def _command(self, gait: Gait) -> None:
        """Set the publisher's gait parameters as one atomic change."""
        self._client.set_parameters_atomically(self._gait_parameters(gait)).add_done_callback(
            self._on_set)

    def _on_set(self, future) -> None:
        try:
            res = future.result()
        except Exception as exc:  # noqa: BLE001 - the service failed: the gait was not set
            self.loop.on_refused(f"parameter service: {exc}")
            return
        if res is None:
            self.loop.on_refused("no answer from the publisher's parameter service")
        elif not res.result.successful:
            self.get_logger().warn(f"the publisher refused a candidate: {res.result.reason}")
            self.loop.on_refused(res.result.reason)

    def _log_change(self) -> None:
        loop = self.loop
        if loop.phase == DONE and loop.seeker is None:
            self.get_logger().error(loop.reason)
            return
        if loop.phase in (PAUSED, DONE):
            best = loop.seeker.best if loop.seeker else None
            g = best.gait if best else None
            tail = (f"; best {best.evaluation.cost:.1f} J/m at "
                    f"{best.evaluation.velocity:.3f} m/s (trial {best.number}): "
                    f"S={g.step_length:.4f} T={g.gait_cycle:.4f} H={g.step_height:.4f} "
                    f"H0={g.standing_height:.4f} beta={g.duty_cycle:.4f}" if best else "")
            self.get_logger().info(f"{loop.phase}: {loop.reason}{tail}")

    # -- inputs ---------------------------------------------------------------------------------
    def _on_energy(self, msg: EnergyEstimate) -> None:
        self.loop.on_estimate(Estimate(
            cycles_completed=msg.cycles_completed,
            cycles_without_odometry=msg.cycles_without_odometry, gaps=msg.gaps,
            samples_used=msg.samples_used, samples_rejected=msg.samples_rejected,
            cycle_start=msg.cycle_start, cycle_end=msg.cycle_end,
            cycle_distance=msg.cycle_distance, cycle_total_energy=msg.cycle_total_energy,
            cycle_supply_energy=msg.cycle_supply_energy),
            now_sec(self))

    def _on_gait(self, msg: GaitParameters) -> None:
        gait = Gait(*(float(getattr(msg, n)) for n in GAIT_PARAMETER_NAMES))
        self.loop.on_gait(gait, _seconds(msg.cycle_start), float(msg.blend_duration))

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        ns = self.get_namespace()
        for status in msg.status:
            if not topics.diagnostic_in_namespace(status.name, ns):
                continue                       # another robot's, on the shared /diagnostics
            count = next((kv.value for kv in status.values if kv.key == "falls"), None)
            try:
                falls = int(count) if count is not None else None
            except ValueError:
                continue
            if falls is None:
                continue
            seen = self._falls.get(status.name)
            self._falls[status.name] = falls
            if seen is not None and falls > seen:
                self.get_logger().warn(f"the robot fell ({status.message[:200]}): the trial "
                                       "fails, the best gait measured is held")
                self.loop.on_fall(status.message[:200])

    def _on_cmd_vel(self, msg: Twist) -> None:
        v = float(msg.linear.x)
        if not math.isfinite(v) or v <= 0 or self._velocity > 0:
            return
        if self._cmd_vel is None or abs(v - self._cmd_vel) > 1e-6:
            self._cmd_vel = v
            self.loop.restart()

    def apply_parameters(self, params) -> None:
        names = {p.name: p.value for p in params}
        if "target_velocity" in names:
            self._velocity = float(names["target_velocity"])
            self.loop.restart()
        if "paused" in names:
            self.loop.pause(bool(names["paused"]))
        if names.get("restart"):
            self.loop.restart()
            self.set_parameters([Parameter("restart", value=False)])
        if "monitor_timeout" in names:
            self.loop.monitor_timeout = float(names["monitor_timeout"])

    # -- outputs --------------------------------------------------------------------------------
    def _publish_state(self) -> None:
        loop = self.loop
        msg = OptimizerState()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = self._frame
        msg.phase, msg.reason = loop.phase, loop.reason[:500]
        seeker = loop.seeker
        msg.evaluations = seeker.evaluations if seeker else 0
        msg.budget = seeker.budget if seeker else int(self.get_parameter("budget").value)
        msg.target_velocity = float(self._target())
        msg.objective = self._rule.objective
        if loop.trial is not None:
            msg.trial = loop.trial.number
            msg.candidate = _gait_msg(loop.trial.gait)
        done = [t for t in (seeker.trials if seeker else []) if t.evaluation is not None]
        if done:
            ev = done[-1].evaluation
            msg.measured_energy_cost = _finite(ev.energy_cost)
            msg.measured_supply_energy_cost = _finite(ev.supply_energy_cost)
            msg.measured_velocity = _finite(ev.velocity)
            msg.measurement_counts = ev.valid
        if seeker is not None and seeker.best is not None:
            msg.best = _gait_msg(seeker.best.gait)
            msg.best_energy_cost = _finite(seeker.best.evaluation.energy_cost)
            msg.best_supply_energy_cost = _finite(seeker.best.evaluation.supply_energy_cost)
        self.pub_state.publish(msg)
        status = DiagnosticStatus(level=DiagnosticStatus.OK if loop.phase != PAUSED
                                  else DiagnosticStatus.WARN,
                                  name=f"{self.get_fully_qualified_name().lstrip('/')}: search",
                                  message=f"{loop.phase}: {loop.reason}"[:200],
                                  hardware_id="scalf")
        status.values = [KeyValue(key="evaluations", value=str(msg.evaluations)),
                         KeyValue(key="objective", value=msg.objective),
                         KeyValue(key="best_energy_cost", value=f"{msg.best_energy_cost:.2f}"),
                         KeyValue(key="best_supply_energy_cost",
                                  value=f"{msg.best_supply_energy_cost:.2f}")]
        diag = DiagnosticArray()
        diag.header.stamp = msg.header.stamp
        diag.status = [status]
        self.pub_diag.publish(diag)

    def hold_best(self, executor_factory) -> None:
        """On shutdown: leave the robot on the best measured gait (waits a bounded time)."""
        gait = self.loop.best_gait
        if gait is None or (self.loop.gait_in_force is not None
                            and same_gait(gait, self.loop.gait_in_force)):
            return
        executor = executor_factory()
        executor.add_node(self)
        future = self._client.set_parameters_atomically(self._gait_parameters(gait))
        executor.spin_until_future_complete(future, timeout_sec=SHUTDOWN_COMMAND_TIMEOUT)
        ok = future.done() and future.result() is not None and future.result().result.successful
        print(f"energy_optimizer: {'left the robot on' if ok else 'could not set'} the best "
              f"gait: S={gait.step_length:.4f} T={gait.gait_cycle:.4f} "
              f"H={gait.step_height:.4f} H0={gait.standing_height:.4f} "
              f"beta={gait.duty_cycle:.4f}", flush=True)
        executor.remove_node(self)
        executor.shutdown(timeout_sec=0.5)


def _gait_msg(gait: Gait) -> GaitParameters:
    m = GaitParameters()
    for n in GAIT_PARAMETER_NAMES:
        setattr(m, n, float(getattr(gait, n)))
    return m


def _finite(value) -> float:
    value = float(value)
    return value if math.isfinite(value) else 0.0


def main(args=None) -> int:
    """``ros2 run scalf_energy_ros energy_optimizer``."""
    return spin_nodes([EnergyOptimizer], args=args, before_destroy=_hold_best)


def _hold_best(node) -> None:
    if isinstance(node, EnergyOptimizer):
        from rclpy.executors import SingleThreadedExecutor
        node.hold_best(SingleThreadedExecutor)


if __name__ == "__main__":
    raise SystemExit(main())
