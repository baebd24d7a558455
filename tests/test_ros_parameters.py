"""Parameters over DDS mean what they say: live ones take effect when set, read-only ones are
refused with a reason, invalid start-up values are one line and exit 2; SIGINT and SIGTERM stop
every node and the demo cleanly."""
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

pytest.importorskip("rclpy")

from rcl_interfaces.msg import Parameter as ParameterMsg  # noqa: E402
from rcl_interfaces.msg import ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from scalf_energy_msgs.msg import CylinderState, EnergyEstimate, GaitParameters  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from ros_harness import NodeProcess, ros_env  # noqa: E402
from scalf_energy_ros.nodes.qos import qos_for  # noqa: E402

pytestmark = pytest.mark.ros


def set_param(probe, node, name, value):
    cli = probe.node.create_client(SetParameters, f"/{node}/set_parameters")
    assert cli.wait_for_service(timeout_sec=30), f"/{node}/set_parameters"
    pv = ParameterValue()
    if isinstance(value, bool):
        pv.type, pv.bool_value = ParameterType.PARAMETER_BOOL, value
    elif isinstance(value, int):
        pv.type, pv.integer_value = ParameterType.PARAMETER_INTEGER, value
    elif isinstance(value, float):
        pv.type, pv.double_value = ParameterType.PARAMETER_DOUBLE, value
    else:
        pv.type, pv.string_value = ParameterType.PARAMETER_STRING, value
    req = SetParameters.Request(parameters=[ParameterMsg(name=name, value=pv)])
    fut = cli.call_async(req)
    probe.wait_for(fut.done, 30, f"set {node} {name}")
    return fut.result().results[0]


def rate_of(probe, got, seconds=2.0):
    """The publisher's rate, Hz: the median step of the header stamps of the messages received
    over an observation window. Counting receive times measured the machine: a probe or a
    sensor process that stalled and then caught up delivered a burst into the window (one suite
    run read 282 Hz for scalf_sim's 200); the stamps keep the publisher's own grid."""
    n0 = len(got)
    probe.spin_for(seconds)
    stamps = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
                       for _, m in got[n0:]])
    assert stamps.size >= 3, f"{stamps.size} messages in {seconds} s"
    return 1.0 / float(np.median(np.diff(stamps)))


def test_live_parameters_take_effect(domain, probe):
    energy = probe.collect(EnergyEstimate, "scalf/energy")
    cyl = probe.collect(CylinderState, "scalf/cylinder_states", qos_for("scalf/cylinder_states"))
    with NodeProcess("trajectory_publisher", domain) as pub, \
            NodeProcess("scalf_sim", domain, {"rate": 200.0}) as sim, \
            NodeProcess("energy_monitor", domain) as mon:
        probe.wait_for(lambda: len(energy) > 20 and len(cyl) > 100, 60, "the three nodes",
                       [pub, sim, mon])
        # 50 Hz at most (a starved process's timer fires late: a suite run beside two busy
        # loops read 28.6 Hz), then the 5 Hz asked for, which any machine keeps
        before = rate_of(probe, energy)
        assert before <= 50.0 * 1.3
        assert set_param(probe, "energy_monitor", "publish_rate", 5.0).successful
        probe.spin_for(0.5)
        after = rate_of(probe, energy, 3.0)
        assert after == pytest.approx(5.0, rel=0.3) and before > 3 * after
        assert rate_of(probe, cyl) == pytest.approx(200.0, rel=0.3)
        assert set_param(probe, "scalf_sim", "rate", 80.0).successful     # the paper's rig
        probe.spin_for(0.5)
        assert rate_of(probe, cyl) == pytest.approx(80.0, rel=0.3)
        # a JointState topic set at run time is subscribed to
        joints = probe.node.create_publisher(JointState, "robot_joint_states", qos_for("robot_joint_states"))
        assert joints.get_subscription_count() == 0
        assert set_param(probe, "energy_monitor", "joint_state_topic",
                         "robot_joint_states").successful
        probe.wait_for(lambda: joints.get_subscription_count() > 0, 20,
                       "the monitor to subscribe to the new JointState topic", [mon])
        # read-only: refused with its reason, the value stays
        res = set_param(probe, "energy_monitor", "derivative_half_window", 3)
        assert not res.successful and "read-only" in res.reason
        res = set_param(probe, "energy_monitor", "publish_rate", 1e6)
        assert not res.successful and "1000" in res.reason
        res = set_param(probe, "trajectory_publisher", "support_model", "moon")
        assert not res.successful and "paper, physical" in res.reason


def test_an_invalid_ros_argument_is_an_error_not_a_traceback(domain):
    """A namespace without its leading slash: rcl refuses the command line; exit 2, no
    traceback (it used to be rclpy.init's)."""
    with NodeProcess("trajectory_publisher", domain, namespace="robot1") as p:
        p.proc.wait(timeout=60)
        out = p.output()
    assert p.proc.returncode == 2 and "Traceback" not in out, out
    assert "trajectory_publisher: error: invalid ROS arguments" in out, out


@pytest.mark.parametrize("node, params, words", [
    ("trajectory_publisher", {"step_length": 5.0}, "step_length"),
    ("energy_monitor", {"derivative_half_window": 0}, "derivative_half_window"),
    ("energy_monitor", {"cost_window_cycles": 0}, "cost_window_cycles"),
    ("scalf_sim", {"rate": "fast"}, "rate"),
    ("bag_recorder", {"storage": "tape"}, "storage"),
])
def test_invalid_start_up_parameter_is_one_line(domain, node, params, words):
    with NodeProcess(node, domain, params) as p:
        p.proc.wait(timeout=60)
        out = p.output()
    assert p.proc.returncode == 2, out
    errors = [line for line in out.splitlines() if ": error: " in line]
    assert len(errors) == 1 and words in errors[0] and "Traceback" not in out, out


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_every_node_stops_cleanly(tmp_path, domain, probe, sig):
    gaits = probe.collect(GaitParameters, "scalf/gait_parameters", qos_for("scalf/gait_parameters"))
    energy = probe.collect(EnergyEstimate, "scalf/energy")
    nodes = [NodeProcess("trajectory_publisher", domain), NodeProcess("scalf_sim", domain),
             NodeProcess("energy_monitor", domain, {"publish_rate": 200.0}),
             NodeProcess("bag_recorder", domain, {"out": str(tmp_path / "bag")})]
    try:
        # four node processes starting at once: a suite run beside two busy loops took > 60 s
        probe.wait_for(lambda: gaits and len(energy) > 50, 180, "the nodes to run", nodes)
        for n in nodes:                           # mid-flight: timers and callbacks running
            n.proc.send_signal(sig)
        for n in nodes:
            n.proc.wait(timeout=30)
    finally:
        for n in nodes:
            n.stop()
    for n in nodes:
        out = n.output()
        assert n.proc.returncode == 0 and "Traceback" not in out, (n.name, out[-2000:])


STUCK_NODE = """
import sys, time
from rclpy.node import Node
from scalf_energy_ros.nodes import process

class Stuck(Node):
    NODE_NAME = "stuck"
    def __init__(self):
        super().__init__("stuck")
        self.create_timer(0.05, lambda: print("running", flush=True))
    def destroy_node(self):
        time.sleep(120)                   # a teardown that never returns

process.STOP_DEADLINE = 2.0
sys.exit(process.spin_nodes([Stuck]))
"""


def test_a_stuck_teardown_is_ended_with_its_stacks(domain):
    """A node whose teardown hangs after SIGTERM is ended by the stop watchdog (STOP_DEADLINE
    after the signal): exit status 1 and the stack of every thread, not a hang."""
    proc = subprocess.Popen([sys.executable, "-c", STUCK_NODE], env=ros_env(domain),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "running", proc.stderr.read()
        proc.send_signal(signal.SIGTERM)
        t0 = time.monotonic()
        _, err = proc.communicate(timeout=60)
        took = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 1, err
    assert took < 60 and "Timeout (0:00:02)!" in err, err
    assert "in destroy_node" in err and "in spin_nodes" in err, err      # where it was stuck


def test_demo_stops_cleanly_on_sigterm(tmp_path, domain):
    cmd = [sys.executable, "-m", "scalf_energy_ros.cli", "demo", "--duration", "60",
           "--out", str(tmp_path), "--domain-id", str(domain)]
    proc = subprocess.Popen(cmd, env=ros_env(domain), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        lines = []
        deadline = time.monotonic() + 60
        measured = False
        while time.monotonic() < deadline and not measured:   # until a measured line
            line = proc.stdout.readline()
            lines.append(line)
            cols = [c.strip() for c in line.split("|")]
            # "   1.0 | 0.25/0.5/... |  646.3 |  646.3 | ..." with the energy above zero
            measured = len(cols) >= 6 and cols[0][:1].isdigit() and _positive(cols[3])
        assert measured, "".join(lines)[-3000:]    # the signal must reach a running demo
        proc.send_signal(signal.SIGTERM)
        out = "".join(lines) + proc.communicate(timeout=60)[0]
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert "Traceback" not in out and "stopped by signal" in out, out[-3000:]
    assert proc.returncode == 0, out[-3000:]
    assert not alive(twin_pid(out)), "the demo left its physics twin running"


def _positive(text: str) -> bool:
    """A number above zero (the demo's energy column once samples have arrived: a loaded
    machine can start the twin a second after the monitor, whose first lines read 0.0)."""
    try:
        return float(text) > 0.0
    except ValueError:
        return False


def twin_pid(out: str) -> int:
    """The PID of the twin the demo started ("scalf_physics_sim: PID n, log ...")."""
    import re
    return int(re.search(r"scalf_physics_sim: PID (\d+)", out).group(1))


def alive(pid: int, wait: float = 0.0) -> bool:
    """Whether ``pid`` still runs after up to ``wait`` s (a zombie counts as ended)."""
    deadline = time.monotonic() + wait
    while True:
        try:
            with open(f"/proc/{pid}/stat") as f:
                if f.read().split(")")[-1].split()[0] == "Z":
                    return False
        except FileNotFoundError:
            return False
        if time.monotonic() >= deadline:
            return True
        time.sleep(0.1)


def test_killed_demo_takes_its_twin_with_it(tmp_path, domain):
    """SIGKILL gives the demo no chance to stop the twin: the kernel's parent-death signal does."""
    cmd = [sys.executable, "-m", "scalf_energy_ros.cli", "demo", "--duration", "60",
           "--out", str(tmp_path), "--domain-id", str(domain)]
    proc = subprocess.Popen(cmd, env=ros_env(domain), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    pid = None
    try:
        deadline = time.monotonic() + 60
        while pid is None and time.monotonic() < deadline:
            line = proc.stdout.readline()
            if "scalf_physics_sim: PID" in line:
                pid = twin_pid(line)
        assert pid is not None and alive(pid)
        proc.kill()
        proc.wait()
        assert not alive(pid, wait=20.0), "the twin outlived the killed demo"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        if pid is not None and alive(pid):
            os.kill(pid, signal.SIGKILL)
