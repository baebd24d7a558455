"""The launch files with the real `ros2 launch`, checked with the real `ros2 node`, `ros2 param`
and `ros2 topic`. They run where ros2cli and launch_ros are importable (a Jazzy install, or the
venv after the tool snapshot's installer); otherwise they skip and say why."""
import os
import shutil
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import pytest

pytest.importorskip("rclpy")

from proc_helpers import stop_all  # noqa: E402
from ros_harness import ProbeNode, executable, next_domain, ros_env  # noqa: E402

try:
    import foxglove  # noqa: F401
    FOXGLOVE = True          # the 'foxglove' extra: make setup installs it
except ImportError:
    FOXGLOVE = False

pytestmark = pytest.mark.ros


def _ros2() -> str:
    try:
        import launch_ros  # noqa: F401
        import ros2cli  # noqa: F401
    except ImportError as exc:
        pytest.skip(f"the real ROS 2 tools are not installed ({exc.name} is missing: a Jazzy "
                    "install has them; they are not on PyPI)")
    exe = shutil.which("ros2", path=os.path.dirname(sys.executable)) or shutil.which("ros2")
    if exe is None:
        pytest.skip("launch_ros is importable but no ros2 executable is on PATH")
    return exe


def _env(domain, tmp_path):
    env = ros_env(domain)
    env["ROS_LOG_DIR"] = str(tmp_path / "log")
    env["TMPDIR"] = str(tmp_path)        # launch_ros writes a parameter file per node there
    return env


def _tool(exe, env, *args, ok=lambda code, out: code == 0, within=60.0):
    """Run a ros2 command until ``ok`` (without the daemon, discovery takes a moment on a
    loaded machine): a condition with a timeout; returns the last (exit status, output)."""
    deadline = time.monotonic() + within
    while True:
        r = subprocess.run([exe, *args], capture_output=True, text=True, timeout=60, env=env)
        code, out = r.returncode, r.stdout + r.stderr
        if ok(code, out) or time.monotonic() > deadline:
            return code, out


def test_demo_launch_in_a_namespace_on_simulation_time(tmp_path):
    exe = _ros2()
    domain = next_domain()
    env = _env(domain, tmp_path)
    log = open(tmp_path / "launch.log", "w")
    proc = subprocess.Popen([exe, "launch", "scalf_energy_ros", "demo.launch.py",
                             "namespace:=robot1", "use_sim_time:=true", "dashboard:=0",
                             *(["foxglove:=0"] if FOXGLOVE else []),
                             f"bag_dir:={tmp_path / 'bag'}"], env=env, stdout=log,
                            stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    probe = ProbeNode(domain)
    try:
        from scalf_energy_msgs.msg import EnergyEstimate
        energy = probe.collect(EnergyEstimate, "/robot1/scalf/energy")
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            probe.executor.spin_once(timeout_sec=0.05)
            if energy and energy[-1][1].cycles_completed >= 4:
                break
        assert energy and energy[-1][1].cycles_completed >= 4, \
            (tmp_path / "launch.log").read_text()[-3000:]
        m = energy[-1][1]
        assert m.samples_rejected == 0 and m.gaps == 0 and m.supply_energy > 10 * m.energy
        nodes = ("/robot1/scalf_physics_sim", "/robot1/trajectory_publisher",
                 "/robot1/energy_monitor", "/robot1/bag_recorder", "/robot1/energy_dashboard")
        sim_nodes = ("trajectory_publisher", "energy_monitor", "bag_recorder")
        # the tools run side by side: the launched robot (a 1 kHz twin, its monitor and
        # recorder) keeps two cores busy for as long as they take, one after the other ~15 s
        checks = {
            "nodes": (("node", "list", "--no-daemon", "--spin-time", "2"),
                      lambda code, out: all(n in out for n in nodes)),
            "description": (("topic", "echo", "--no-daemon", "--once", "/robot1/robot_description",
                             "--qos-durability", "transient_local", "--qos-reliability",
                             "reliable", "--field", "data"), lambda code, out: "<robot" in out),
            "topics": (("topic", "list", "--no-daemon", "--spin-time", "2"),
                       lambda code, out: "/clock" in out
                       and "/robot1/scalf/cylinder_states" in out),
            **{node: (("param", "get", "--no-daemon", f"/robot1/{node}", "use_sim_time"),
                      lambda code, out: "Boolean value" in out) for node in sim_nodes}}
        with ThreadPoolExecutor(len(checks)) as pool:
            futures = {name: pool.submit(_tool, exe, env, *args, ok=ok)
                       for name, (args, ok) in checks.items()}
            results = {name: f.result() for name, f in futures.items()}
        code, out = results["nodes"]
        for node in nodes:
            assert node in out, out
        for node in sim_nodes:
            code, out = results[node]
            assert code == 0 and "True" in out, (node, out)
        code, out = results["description"]
        assert code == 0 and "<robot name=\"scalf\">" in out and "rf_knee_pitch" in out, out
        code, out = results["topics"]
        assert "/clock" in out and "/robot1/scalf/cylinder_states" in out, out
        # the dashboard of dashboard:=0 (a free port, in the log) shows robot1's estimates
        import json
        import re
        import urllib.request
        url = re.search(r"the dashboard is at (http://\S+/)", (tmp_path / "launch.log")
                        .read_text()).group(1)
        with urllib.request.urlopen(url + "events", timeout=30) as stream:
            line = next(ln for ln in stream if ln.startswith(b"data: "))
        frame = json.loads(line[6:])
        assert frame["namespace"] == "/robot1" and frame["estimate"]["samples_used"] > 0
        if FOXGLOVE:       # and foxglove:=0 serves robot1's topics to a Foxglove viewer
            from foxglove_client import FoxgloveClient
            ws = re.search(r"Foxglove: open (ws://\S+) ", (tmp_path / "launch.log")
                           .read_text()).group(1)
            with FoxgloveClient(ws, ["/robot1/scalf/energy"]) as viewer:
                viewer.wait_subscribed()
                probe.wait_for(lambda: viewer.count("/robot1/scalf/energy") > 0, 60,
                               "robot1's estimate through Foxglove", [])
    finally:
        probe.close()
        stop_all([proc])
        log.close()
    assert proc.returncode == 0, (tmp_path / "launch.log").read_text()[-3000:]
    text = (tmp_path / "launch.log").read_text()
    assert "process has finished cleanly" in text and "bag_recorder" in text
    from scalf_energy_ros.analysis.analyze import analyze_bag
    from scalf_energy_ros.model import load_config
    res = analyze_bag(tmp_path / "bag", load_config()[0])
    assert res.topic == "/robot1/scalf/cylinder_states" and res.summary["samples_rejected"] == 0
    assert res.summary["whole_cycles"] >= 3 and res.summary["distance_source"] == "odometry"


def test_monitor_launch_remaps_onto_the_robots_own_topics(tmp_path):
    """A robot whose cylinders publish on hydraulics/cylinders (the twin, remapped), watched by
    monitor.launch.py with one remapping and the monitor under ``nice -n 5`` (monitor_prefix;
    a raised priority needs privileges a test should not take): the monitor counts its samples
    at that niceness; every process this test started is gone afterwards."""
    exe = _ros2()
    domain = next_domain()
    env = _env(domain, tmp_path)
    procs, logs = [], []

    def start(*argv):
        log = open(tmp_path / f"{len(procs)}.log", "w")
        logs.append(log)
        procs.append(subprocess.Popen(list(argv), env=env, stdout=log,
                                      stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL))

    # the robot: the nodes' own executables (`ros2 run` does not pass SIGINT on to the node it
    # starts, so stopping it would leave the node running)
    start(*executable("scalf_physics_sim"), "--ros-args", "-r", "__ns:=/r2",
          "-r", "scalf/cylinder_states:=hydraulics/cylinders")
    start(*executable("trajectory_publisher"), "--ros-args", "-r", "__ns:=/r2",
          "-p", "use_sim_time:=true")
    start(exe, "launch", "scalf_energy_ros", "monitor.launch.py", "namespace:=r2",
          "record:=false", "use_sim_time:=true", "cylinder_states:=/r2/hydraulics/cylinders",
          "monitor_prefix:=nice -n 5")
    probe = ProbeNode(domain)
    try:
        from scalf_energy_msgs.msg import EnergyEstimate
        energy = probe.collect(EnergyEstimate, "/r2/scalf/energy")
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and all(p.poll() is None for p in procs):
            probe.executor.spin_once(timeout_sec=0.05)
            if energy and energy[-1][1].cycles_completed >= 2:
                break
        text = "\n".join((tmp_path / f"{i}.log").read_text()[-1500:] for i in range(3))
        assert energy and energy[-1][1].cycles_completed >= 2, text
        assert energy[-1][1].samples_used > 500 and energy[-1][1].samples_rejected == 0
        import psutil
        monitors = [c for c in psutil.Process(procs[2].pid).children(recursive=True)
                    if "energy_monitor" in " ".join(c.cmdline())]
        assert monitors and all(c.nice() == os.nice(0) + 5 for c in monitors), \
            [(c.cmdline(), c.nice()) for c in monitors]
    finally:
        probe.close()
        import psutil
        started = [c for p in procs if p.poll() is None
                   for c in psutil.Process(p.pid).children(recursive=True)]
        stop_all(procs)                      # only what this test started, by PID
        for log in logs:
            log.close()
    _, alive = psutil.wait_procs(started, timeout=20)
    assert not alive, f"left behind: {[c.pid for c in alive]}"


def test_twin_launch_walks_free_under_the_trajectory(tmp_path):
    """`twin.launch.py base:=free` under a trajectory publisher of the same namespace: the free
    trunk walks 3 m on the bus, level, and the node says its base is free."""
    import math

    from nav_msgs.msg import Odometry
    from ros_harness import NodeProcess
    from scalf_energy_ros.nodes.qos import qos_for
    exe = _ros2()
    domain = next_domain()
    env = _env(domain, tmp_path)
    log = open(tmp_path / "launch.log", "w")
    proc = subprocess.Popen([exe, "launch", "scalf_energy_ros", "twin.launch.py",
                             "namespace:=robot2", "base:=free"], env=env, stdout=log,
                            stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    probe = ProbeNode(domain)
    try:
        odom = probe.collect(Odometry, "/robot2/scalf/odom", qos_for("/scalf/odom"))
        with NodeProcess("trajectory_publisher", domain, {"use_sim_time": True},
                         namespace="/robot2") as pub:
            probe.wait_for(lambda: odom and odom[-1][1].pose.pose.position.x > 3.0, 120,
                           "the free twin to walk 3 m", [pub])
            code, out = _tool(exe, env, "param", "get", "--no-daemon",
                              "/robot2/scalf_physics_sim", "physics.base")
            assert code == 0 and "free" in out, out
        assert proc.poll() is None, (tmp_path / "launch.log").read_text()[-3000:]
        for _, m in odom[len(odom) // 2:]:
            q = m.pose.pose.orientation
            roll = math.atan2(2 * (q.w * q.x + q.y * q.z), 1 - 2 * (q.x * q.x + q.y * q.y))
            assert abs(roll) < 0.3 and m.pose.pose.position.z > 0.5
    finally:
        probe.close()
        stop_all([proc])
        log.close()
    # it stood on its feet while the publisher started, and walked without a fall
    assert "the twin fell" not in (tmp_path / "launch.log").read_text()


def test_twin_launch_lays_an_overlay_over_the_config(tmp_path):
    """`twin.launch.py overlay:=config/twins/position_loops.yaml`: the twin's servo loops are
    the overlay's and its other constants the config's (the real `ros2 param get`)."""
    from conftest import REPO
    exe = _ros2()
    domain = next_domain()
    env = _env(domain, tmp_path)
    log = open(tmp_path / "launch.log", "w")
    proc = subprocess.Popen([exe, "launch", "scalf_energy_ros", "twin.launch.py",
                             f"overlay:={REPO / 'config' / 'twins' / 'position_loops.yaml'}"],
                            env=env, stdout=log, stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL)
    try:
        for name, shown in (("physics.feedforward_gain", "0.0"),
                            ("physics.kp", "[3000.0, 6000.0, 6000.0]"),
                            ("physics.foot_friction", "0.8")):
            code, out = _tool(exe, env, "param", "get", "--no-daemon", "/scalf_physics_sim",
                              name)
            assert code == 0 and shown in out, (name, out)
        assert proc.poll() is None, (tmp_path / "launch.log").read_text()[-3000:]
    finally:
        stop_all([proc])
        log.close()
