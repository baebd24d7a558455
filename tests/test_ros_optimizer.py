"""energy_optimizer over real DDS: the publisher, the MuJoCo twin, the monitor and the optimizer
as processes of their own. Every gait the publisher is given is feasible; a monitor killed
mid-search leads to the pause on the best gait; a new target_velocity restarts the search;
stopping the optimizer leaves the best gait in force."""
import contextlib

import pytest

pytest.importorskip("rclpy")
pytest.importorskip("optuna")

from rcl_interfaces.srv import GetParameters, SetParameters  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from scalf_energy_msgs.msg import GaitParameters, OptimizerState  # noqa: E402

from ros_harness import NodeProcess  # noqa: E402
from scalf_energy_ros.model.prediction.feasibility import check_feasible  # noqa: E402
from scalf_energy_ros.model.description.params import GAIT_PARAMETER_NAMES, Gait  # noqa: E402
from scalf_energy_ros.nodes.qos import qos_for  # noqa: E402

pytestmark = pytest.mark.ros

FAST = {"budget": 4, "settle_cycles": 1, "eval_cycles": 2, "model_prior": False,
        "use_sim_time": True,
        "monitor_timeout": 1.5}


def robot_nodes(domain):
    """The twin and, on its /clock, the publisher and the monitor."""
    return [NodeProcess("scalf_physics_sim", domain),
            NodeProcess("trajectory_publisher", domain, {"support_model": "physical",
                                                         "use_sim_time": True}),
            NodeProcess("energy_monitor", domain, {"use_sim_time": True})]


def _gait(msg) -> Gait:
    return Gait(*(float(getattr(msg, n)) for n in GAIT_PARAMETER_NAMES))


def publisher_gait(probe) -> Gait:
    """The trajectory publisher's gait parameters, asked over its parameter service."""
    client = probe.node.create_client(GetParameters, "/trajectory_publisher/get_parameters")
    probe.wait_for(lambda: client.service_is_ready(), 30, "the publisher's parameter service")
    future = client.call_async(GetParameters.Request(names=list(GAIT_PARAMETER_NAMES)))
    probe.wait_for(future.done, 30, "the publisher's parameters")
    return Gait(*(v.double_value for v in future.result().values))


def set_param(probe, node: str, name: str, value) -> None:
    client = probe.node.create_client(SetParameters, f"/{node}/set_parameters")
    probe.wait_for(lambda: client.service_is_ready(), 30, f"{node}'s parameter service")
    future = client.call_async(SetParameters.Request(
        parameters=[Parameter(name, value=value).to_parameter_msg()]))
    probe.wait_for(future.done, 30, f"setting {name}")
    assert future.result().results[0].successful, future.result().results[0].reason


@contextlib.contextmanager
def searching(domain, **params):
    """The robot's nodes and a running optimizer (FAST, overridden by ``params``); every
    process is stopped by its PID at the end, even when the test fails."""
    procs = robot_nodes(domain)
    opt = NodeProcess("energy_optimizer", domain, {**FAST, **params})
    try:
        yield procs, opt
    finally:
        for p in [opt] + procs:
            p.stop()


def close(a: Gait, b: Gait) -> bool:
    return all(abs(getattr(a, n) - getattr(b, n)) <= 1e-9 * max(1.0, abs(getattr(b, n)))
               for n in GAIT_PARAMETER_NAMES)


def test_the_search_runs_to_its_budget_on_feasible_gaits_and_holds_the_best(
        domain, probe, robot):
    gaits = probe.collect(GaitParameters, "/scalf/gait_parameters", qos_for("/scalf/gait_parameters"))
    states = probe.collect(OptimizerState, "/scalf/optimizer_state", qos_for("/scalf/optimizer_state"))
    with searching(domain) as (procs, opt):
        probe.wait_for(lambda: states and states[-1][1].phase == "done", 120,
                       "the search to spend its budget", procs + [opt])
        final = states[-1][1]
        assert final.evaluations == 4 and final.best_energy_cost > 0
        # every gait the publisher was given passed the one feasibility rule
        assert len(gaits) >= 4
        for _, msg in gaits:
            check_feasible(robot, _gait(msg), msg.support_model)
        # `done` is published as the best gait is sent: the publisher's answer may come later
        probe.wait_for(lambda: close(publisher_gait(probe), _gait(final.best)), 30,
                       "the publisher on the best gait", procs + [opt])
        phases = {m.phase for _, m in states}
        assert {"settling", "measuring", "done"} <= phases


def test_the_search_at_the_pump_holds_the_gait_the_pump_paid_least_for(domain, probe):
    """`objective: supply`: each measurement carries both costs from the monitor's cycles,
    and the best is the cheapest at the pump among those that counted."""
    states = probe.collect(OptimizerState, "/scalf/optimizer_state", qos_for("/scalf/optimizer_state"))
    with searching(domain, objective="supply") as (procs, opt):
        probe.wait_for(lambda: states and states[-1][1].phase == "done", 120,
                       "the search to spend its budget", procs + [opt])
        final = states[-1][1]
        assert final.objective == "supply" and final.evaluations == 4
        counted = {(m.measured_energy_cost, m.measured_supply_energy_cost)
                   for _, m in states if m.measurement_counts}
        assert counted and all(joint > 0 and pump > joint for joint, pump in counted)
        assert final.best_supply_energy_cost == min(pump for _, pump in counted)
        # `done` is published as the best gait is sent: the publisher's answer may come later
        # (a fresh clone's run once read the last trial's gait here)
        probe.wait_for(lambda: close(publisher_gait(probe), _gait(final.best)), 30,
                       "the publisher on the best gait", procs + [opt])


def test_a_monitor_killed_mid_search_pauses_on_the_best_gait(domain, probe):
    states = probe.collect(OptimizerState, "/scalf/optimizer_state", qos_for("/scalf/optimizer_state"))
    with searching(domain, budget=20) as (procs, opt):
        monitor = procs[2]
        probe.wait_for(lambda: states and states[-1][1].evaluations >= 2
                       and states[-1][1].phase in ("settling", "measuring", "commanding"), 120,
                       "two measured gaits and a third under way", procs + [opt])
        monitor.stop()
        probe.wait_for(lambda: states[-1][1].phase == "paused", 30, "the pause", [opt])
        paused = states[-1][1]
        assert "monitor" in paused.reason and paused.best_energy_cost > 0
        probe.wait_for(lambda: close(publisher_gait(probe), _gait(paused.best)), 30,
                       "the publisher back on the best gait", [opt])


def test_a_new_target_velocity_restarts_the_search(domain, probe):
    states = probe.collect(OptimizerState, "/scalf/optimizer_state", qos_for("/scalf/optimizer_state"))
    with searching(domain, budget=20) as (procs, opt):
        probe.wait_for(lambda: states and states[-1][1].evaluations >= 1, 120,
                       "a first measurement", procs + [opt])
        set_param(probe, "energy_optimizer", "target_velocity", 0.8)
        probe.wait_for(lambda: states[-1][1].target_velocity == pytest.approx(0.8)
                       and states[-1][1].evaluations == 0, 30, "the restart", [opt])
        probe.wait_for(lambda: states[-1][1].evaluations >= 1, 120,
                       "a measurement at the new speed", procs + [opt])
        assert states[-1][1].target_velocity == pytest.approx(0.8)


def test_stopping_the_optimizer_leaves_the_best_gait_in_force(domain, probe):
    states = probe.collect(OptimizerState, "/scalf/optimizer_state", qos_for("/scalf/optimizer_state"))
    with searching(domain, budget=20) as (procs, opt):
        probe.wait_for(lambda: states and states[-1][1].evaluations >= 2
                       and states[-1][1].phase in ("settling", "measuring"), 120,
                       "a candidate under way after two measurements", procs + [opt])
        best = _gait(states[-1][1].best)
        opt.stop()
        assert opt.proc.returncode == 0, opt.output()[-2000:]
        assert "left the robot on the best gait" in opt.output()
        assert close(publisher_gait(probe), best)


def test_its_robots_fall_on_the_diagnostics_pauses_the_search_another_robots_does_not(
        domain, probe):
    """The optimizer of /r3 reads falls from /diagnostics: a status of a node in its own
    namespace whose ``falls`` count grows holds the best gait (a paused search, the reason
    said); the same from another robot's node on the shared topic changes nothing."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    states = probe.collect(OptimizerState, "/r3/scalf/optimizer_state",
                           qos_for("/scalf/optimizer_state"))
    pub = probe.node.create_publisher(DiagnosticArray, "/diagnostics", qos_for("/diagnostics"))

    def report(node: str, falls: int) -> None:
        status = DiagnosticStatus(name=f"{node}: setpoints", level=DiagnosticStatus.WARN,
                                  message=f"fell {falls} time(s), last: trunk tilted",
                                  values=[KeyValue(key="falls", value=str(falls))])
        pub.publish(DiagnosticArray(status=[status]))

    with NodeProcess("energy_optimizer", domain, {**FAST, "use_sim_time": False},
                     namespace="/r3") as opt:
        probe.wait_for(lambda: states and pub.get_subscription_count() > 0, 60,
                       "the optimizer's state and its diagnostics subscription", [opt])
        for falls in (0, 3, 4, 9):                     # another robot falling, again and again
            report("r4/scalf_physics_sim", falls)
            probe.spin_for(0.2)
        report("r3/scalf_physics_sim", 0)              # its own robot, standing
        probe.spin_for(0.5)
        assert all("fell" not in m.reason for _, m in states), [m.reason for _, m in states]
        probe.wait_for(lambda: "the robot fell: fell 1 time(s)" in states[-1][1].reason, 20,
                       "the optimizer to hold on its robot's fall", [opt],
                       tick=lambda: report("r3/scalf_physics_sim", 1))
        assert states[-1][1].phase == "paused"
        assert "the robot fell" in opt.output()
