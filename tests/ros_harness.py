"""Real rclpy over real DDS on loopback: node processes, a test-side node, waiting on conditions.

Every test gets its own ROS_DOMAIN_ID (from a per-run base) and DDS bound to 127.0.0.1 by the
Fast DDS profile of config/ (scalf_energy_ros/loopback.py); every process started here is ended
by its PID when
the test ends, even when it fails. No fixed sleeps: everything waits for a condition with a
timeout.
"""
from __future__ import annotations

import atexit
import itertools
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from typing import Callable, List, Optional

import pytest

from scalf_energy_ros import loopback

BIN = pathlib.Path(sys.executable).parent
PACKAGE = "scalf_energy_ros"
COLLECT_DEPTH = 10_000     # messages a probe subscription holds between spins (see collect)
# ROS documents domain ids 0-101 as safe on every platform; 0 is everyone's default
DOMAINS = range(1, 102)
_FIXED = os.environ.get("ROS_DOMAIN_ID")


def _worker_domains() -> range:
    """The domains of this test process: all of 1..101, or, under pytest-xdist, the worker's
    own disjoint block of them (``gw0`` the first of ``PYTEST_XDIST_WORKER_COUNT`` blocks), so
    that tests running at once on different workers never share a domain."""
    worker = os.environ.get("PYTEST_XDIST_WORKER", "")
    count = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1") or 1)
    if not worker.startswith("gw") or count <= 1:
        return DOMAINS
    index = int(worker[2:]) % count
    size = len(DOMAINS) // count
    return DOMAINS[index * size:(index + 1) * size]


_OWN = _worker_domains()
# a per-run start inside the block: two suites on one machine rarely start on the same domain
_BASE = int(os.environ.get("SCALF_TEST_DOMAIN_BASE", str(os.getpid() % len(_OWN))))
_COUNTER = itertools.count()
_LOGS: List[str] = []
atexit.register(lambda: [os.unlink(p) for p in _LOGS if os.path.exists(p)])


def next_domain() -> int:
    """A domain id for one test: ROS_DOMAIN_ID when it is set (every test on it, one after the
    other), else the next of this process's block of 1..101 from a per-run base. In the fast
    lane (``make check``, SCALF_FAST_LANE=1) a test that asks for one fails: it belongs to the
    ``ros`` marker."""
    if os.environ.get("SCALF_FAST_LANE"):
        pytest.fail("a DDS test in the fast lane: mark it 'ros'")
    if _FIXED:
        return int(_FIXED)
    return _OWN[(_BASE + next(_COUNTER)) % len(_OWN)]


def ros_env(domain: int) -> dict:
    """The environment of a node process on ``domain``, loopback only (the Fast DDS profile
    of config/, see scalf_energy_ros/loopback.py)."""
    env = loopback.environment()
    env["ROS_DOMAIN_ID"] = str(domain)
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    env["PYTHONUNBUFFERED"] = "1"
    return env


def executable(name: str) -> List[str]:
    """The console script of a node, where ``ros2 run`` finds it (``lib/<package>/`` of the
    package's prefix in the ament index: a colcon install), else next to this Python (the
    venv of ``make setup``), else on PATH."""
    candidates = []
    try:
        from ament_index_python.packages import get_package_prefix
        candidates.append(pathlib.Path(get_package_prefix(PACKAGE), "lib", PACKAGE, name))
    except Exception:  # noqa: BLE001 - not in the ament index: the other places
        pass
    candidates.append(BIN / name)
    found = shutil.which(name)
    if found:
        candidates.append(pathlib.Path(found))
    for path in candidates:
        if path.is_file() and os.access(path, os.X_OK):
            return [str(path)]
    pytest.fail(f"node {name} not found (looked in {', '.join(map(str, candidates))}): run "
                "'make setup', or source a colcon install")


class NodeProcess:
    """A node in its own process; ended by PID (SIGINT, then SIGKILL) on exit."""

    def __init__(self, name: str, domain: int, params: Optional[dict] = None,
                 namespace: Optional[str] = None, params_file=None) -> None:
        args = executable(name) + ["--ros-args"]
        if params_file is not None:
            args += ["--params-file", str(params_file)]
        if namespace:
            args += ["-r", f"__ns:={namespace}"]
        for key, value in (params or {}).items():
            if isinstance(value, bool):
                value = "true" if value else "false"
            args += ["-p", f"{key}:={value}"]
        self.log = tempfile.NamedTemporaryFile(prefix=f"{name}-", suffix=".log", delete=False)
        _LOGS.append(self.log.name)
        self.proc = subprocess.Popen(args, env=ros_env(domain), stdout=self.log,
                                     stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        self.name = f"{namespace}/{name}" if namespace else name

    def output(self) -> str:
        """What the process printed so far."""
        if not self.log.closed:
            self.log.flush()
        return pathlib.Path(self.log.name).read_text(errors="replace")

    def stop(self) -> None:
        """SIGINT, wait, then SIGKILL: only this PID."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=10)
        self.log.close()

    def __enter__(self) -> "NodeProcess":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


class ProbeNode:
    """An rclpy node of the test itself, in its own context on the test's domain."""

    def __init__(self, domain: int, name: str = "test_probe") -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)
        loopback.apply()
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def collect(self, msg_type, topic: str, qos=None) -> list:
        """Subscribe and return the list that fills with (receive time, message).

        The subscription keeps up to COLLECT_DEPTH messages between two spins (the topic's
        QoS otherwise): this test process, slowed by a busy machine, must not be the one that
        drops a message, or a test would measure the machine instead of the node."""
        import copy
        from scalf_energy_ros.nodes.qos import qos_for
        got: list = []
        profile = copy.copy(qos or qos_for(topic))
        profile.depth = max(profile.depth, COLLECT_DEPTH)
        self.node.create_subscription(msg_type, topic, lambda m: got.append((time.monotonic(), m)),
                                      profile)
        return got

    def wait_for(self, condition: Callable[[], bool], timeout: float, what: str,
                 processes=(), tick: Optional[Callable[[], None]] = None) -> None:
        """Spin until ``condition()`` holds; fail with ``what`` and the processes' output.
        ``tick()``, if given, runs once every spin (the test's own publishing while it waits)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if tick is not None:
                tick()
            self.executor.spin_once(timeout_sec=0.05)
            if condition():
                return
            for p in processes:
                if p.proc.poll() is not None:
                    pytest.fail(f"{p.name} exited with {p.proc.returncode} while waiting for "
                                f"{what}:\n{p.output()[-3000:]}")
        logs = "\n".join(f"--- {p.name}\n{p.output()[-2000:]}" for p in processes)
        pytest.fail(f"timed out after {timeout} s waiting for {what}\n{logs}")

    def spin_for(self, seconds: float) -> None:
        """Keep receiving for an observation window (to check that nothing arrives)."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        """Destroy the node and shut the context down."""
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


class DrivenClock:
    """/clock published by the test, one step at a time: a node on simulation time
    (``use_sim_time``) runs exactly as far as the test lets it, so what it publishes per step
    does not depend on how fast the machine is."""

    def __init__(self, probe: "ProbeNode", start: float = 1.0) -> None:
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock
        self.probe, self._msg = probe, Clock
        self.ns = int(round(start * 1e9))
        self.pub = probe.node.create_publisher(
            Clock, "/clock", QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))

    @property
    def now(self) -> float:
        return self.ns * 1e-9

    def _send(self) -> None:
        msg = self._msg()
        msg.clock.sec, msg.clock.nanosec = divmod(self.ns, 10 ** 9)
        self.pub.publish(msg)

    def step(self, dt: float, until: Callable[[], bool], timeout: float, what: str,
             processes=()) -> None:
        """Advance by ``dt`` and spin until ``until()``, sending the time again every 50 ms
        (a node's clock subscription is best effort: one message lost must not stall it)."""
        self.ns += int(round(dt * 1e9))
        sent = [-1.0]

        def resend() -> None:
            if time.monotonic() - sent[0] >= 0.05:
                self._send()
                sent[0] = time.monotonic()
        self.probe.wait_for(until, timeout, f"{what} (clock at {self.now:.3f} s)", processes,
                            tick=resend)


@pytest.fixture
def domain() -> int:
    return next_domain()


@pytest.fixture
def probe(domain):
    node = ProbeNode(domain)
    yield node
    node.close()
