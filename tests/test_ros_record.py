"""Recording real DDS traffic: no message lost on SIGINT/SIGTERM, recoverable after SIGKILL,
and the demo's bag analyses to what the live monitor published."""
import json
import os
import pathlib
import signal
import subprocess
import sys
import threading
import time

import pytest

pytest.importorskip("rclpy")

from rosbags.rosbag2 import Reader  # noqa: E402
from scalf_energy_msgs.msg import CylinderState  # noqa: E402

from ros_harness import ros_env  # noqa: E402
from scalf_energy_ros.analysis.analyze import analyze_bag  # noqa: E402
from scalf_energy_ros.model.description.config import load_params, robot_from_params  # noqa: E402
from scalf_energy_ros.nodes.qos import qos_for  # noqa: E402
from scalf_energy_ros.nodes.stamps import to_stamp  # noqa: E402

pytestmark = pytest.mark.ros


def start_recorder(domain, out, *extra):
    cmd = [sys.executable, "-m", "scalf_energy_ros.cli", "record", "--out", str(out),
           "--topics", "/scalf/cylinder_states", *extra]
    return subprocess.Popen(cmd, env=ros_env(domain), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def mid_stroke(robot):
    """Every cylinder at the middle of its stroke, in actuator order."""
    act = robot.actuator
    return [(lo + hi) / 2 for lo, hi in zip(act.stroke_min, act.stroke_max)] * len(robot.leg_names)


def publish(probe, robot, pub, n, rate=400.0, first=0):
    period = 1.0 / rate
    start = time.monotonic()
    for i in range(first, first + n):
        m = CylinderState()
        m.header.stamp = to_stamp(1000.0 + i * period)
        m.header.frame_id = str(i)
        m.name = list(robot.actuator_names)
        m.length = mid_stroke(robot)
        m.force = [float(i)] * len(m.name)
        pub.publish(m)
        probe.executor.spin_once(timeout_sec=0)
        delay = start + (i - first + 1) * period - time.monotonic()
        if delay > 0:
            time.sleep(delay)   # pacing the publisher, not waiting for a result


def _on_disk(bag) -> int:
    """Cylinder messages readable from what the recorder has flushed so far."""
    if not any(bag.glob("*.mcap")):
        return 0
    from scalf_energy_ros.bag import reader
    with reader.BagReader(bag) as opened:
        return sum(len(b) for b in opened.batches())


def count(bag):
    with Reader(bag) as r:
        return sum(c.msgcount for c in r.connections)


@pytest.mark.parametrize("sig, storage", [(signal.SIGINT, "mcap"), (signal.SIGTERM, "sqlite3")])
def test_no_message_lost_on_signal(tmp_path, robot, domain, probe, sig, storage):
    out = tmp_path / "bag"
    rec = start_recorder(domain, out, "--storage", storage)
    try:
        pub = probe.node.create_publisher(CylinderState, "/scalf/cylinder_states", qos_for("/scalf/cylinder_states"))
        probe.wait_for(lambda: pub.get_subscription_count() > 0, 60, "the recorder to subscribe")
        publish(probe, robot, pub, 600)
        rec.send_signal(sig)
        output, _ = rec.communicate(timeout=60)
    finally:
        if rec.poll() is None:
            rec.kill()
            rec.wait()
    assert rec.returncode == 0, output
    assert "recorded 600 messages" in output
    assert count(out) == 600
    with Reader(out) as r:
        conn = r.connections[0]
        assert conn.msgtype == "scalf_energy_msgs/msg/CylinderState" and conn.digest.startswith("RIHS01_")


def test_hard_kill_is_recoverable(tmp_path, robot, domain, probe):
    out = tmp_path / "bag"
    rec = start_recorder(domain, out, "--flush-interval", "0.2")
    try:
        pub = probe.node.create_publisher(CylinderState, "/scalf/cylinder_states", qos_for("/scalf/cylinder_states"))
        probe.wait_for(lambda: pub.get_subscription_count() > 0, 60, "the recorder to subscribe")
        publish(probe, robot, pub, 800)           # 2 s
        # kill once all 800 are durable on disk (a flush every 0.2 s), as read from the file
        probe.wait_for(lambda: _on_disk(out) >= 800, 20, "800 messages durable on disk")
        rec.send_signal(signal.SIGKILL)
        rec.wait(timeout=30)
    finally:
        if rec.poll() is None:
            rec.kill()
            rec.wait()
    assert not (out / "metadata.yaml").exists()
    res = analyze_bag(out, robot)
    assert any("metadata.yaml is missing" in p.problem for p in res.problems)
    assert res.summary["samples_used"] == 800     # everything up to the last durability point
    fixed = tmp_path / "fixed"
    r = subprocess.run([sys.executable, "-m", "scalf_energy_ros.cli", "recover", str(out),
                        "--out", str(fixed)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert count(fixed) == 800
    assert analyze_bag(fixed, robot).ok


def monitor_estimates(bag):
    """(stamp s, energy J) of every scalf/energy message in the bag."""
    from rosbags.highlevel import AnyReader
    from scalf_energy_ros.bag.typestore import typestore
    out = []
    with AnyReader([bag], default_typestore=typestore()) as reader:
        conns = [c for c in reader.connections if c.topic == "/scalf/energy"]
        for conn, _, raw in reader.messages(connections=conns):
            m = reader.deserialize(raw, conn.msgtype)
            out.append((m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec, m.energy))
    return out


def cylinder_messages(bag) -> int:
    """How many /scalf/cylinder_states messages the bag holds (its own index's count)."""
    from rosbags.highlevel import AnyReader
    from scalf_energy_ros.bag.typestore import typestore
    with AnyReader([bag], default_typestore=typestore()) as reader:
        return sum(c.msgcount for c in reader.connections if c.topic == "/scalf/cylinder_states")


def _demo_stalled_mid_run(exe, env, stall=0.5):
    """Run the demo ``exe``; once it has printed its row for t >= 3 s, stop its process for
    ``stall`` s (SIGSTOP, SIGCONT): robot, monitor and recorder stall together, as on a machine
    that starves them. Returns (exit status, output, the row's robot time at the stall or None)."""
    proc = subprocess.Popen(exe, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env=env)
    watchdog = threading.Timer(180, proc.kill)
    watchdog.start()
    try:
        lines, stalled_at = [], None
        for line in proc.stdout:
            lines.append(line)
            head = line.split("|", 1)[0].strip()
            if "|" in line and "waiting" not in line and head.replace(".", "", 1).isdigit() \
                    and float(head) >= 3.0:
                stalled_at = float(head)
                break
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGSTOP)
            time.sleep(stall)                  # the stall itself, not a wait for a condition
            os.kill(proc.pid, signal.SIGCONT)
        lines.append(proc.stdout.read())
        return proc.wait(), "".join(lines), stalled_at
    finally:
        watchdog.cancel()
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdout.close()


@pytest.mark.parametrize("kind", ["kinematic", "physics", "variant", "free"])
def test_demo_bag_analyses_to_what_the_monitor_published(tmp_path, robot, domain, kind):
    """The demo records a bag whose offline analysis equals what the live monitor published,
    on the kinematic robot (500 Hz, its process stalled 0.5 s mid-run: the gap is the same on
    both sides), on the physics twin (1 kHz, a process of its own), and on the twin of the
    second robot (config/variant.yaml: fl/fr/hl/hr, hind knees backward), and on the twin
    walking free under its balance controller (`demo --free-base` with
    config/twins/free_base.yaml: from the start ramp, which the bag announces and both sides
    follow), twelve cylinders each.

    The demo spins rclpy's EventsExecutor: with the wait-set executor a busy machine (two busy
    loops beside it) made the demo process fall behind the twin's 1 kHz, and the monitor's and
    the recorder's queues overflowed at different moments (5 of 5 such runs differed by
    0.1-2.6 %); the same samples on both sides is what this test compares."""
    exe = [sys.executable, "-m", "scalf_energy_ros.cli", "demo", "--duration", "8",
           "--robot", "kinematic" if kind == "kinematic" else "physics", "--out", str(tmp_path)]
    if kind == "variant":
        config = pathlib.Path(__file__).resolve().parents[1] / "config" / "variant.yaml"
        exe += ["--config", str(config)]
        robot = robot_from_params(load_params(config))
    if kind == "free":
        configs = pathlib.Path(__file__).resolve().parents[1] / "config"
        exe += ["--free-base", "--config", str(configs / "scalf.yaml"),
                "--config", str(configs / "twins" / "free_base.yaml")]
    if kind == "kinematic":
        returncode, stdout, stalled_at = _demo_stalled_mid_run(exe, ros_env(domain))
    else:
        r = subprocess.run(exe, capture_output=True, text=True, timeout=180, env=ros_env(domain))
        returncode, stdout, stalled_at = r.returncode, r.stdout + r.stderr, None
    assert returncode == 0, stdout
    assert "offline analysis of the recorded bag" in stdout
    if kind != "kinematic":          # standing for its first setpoint included (--free-base)
        log = (tmp_path / "scalf_physics_sim.log").read_text()
        assert "the twin fell" not in log, log
    bag = next(tmp_path.glob("bag_*"))
    res = analyze_bag(bag, robot)
    assert res.ok, res.problems
    live = res.monitor
    # what the comparisons below need, not a rate: a slow machine publishes fewer estimates in
    # the run (a CI run's 8 s gave 75 at 20 Hz) and they compare as well
    estimates = monitor_estimates(bag)
    assert live and live["count"] == len(estimates) >= 10, live
    # the monitor and the recorder must have heard the same samples: a burst one of them drops
    # (a best-effort queue overflowing while the shared executor is busy) is a gap in it only.
    # A gap both hear is the robot's: scalf_sim catches up at most 0.2 s of samples after its
    # process stalled, then skips ahead. The kinematic run is stalled on purpose (a suite run
    # once stalled it 0.33 s by load alone: a 0.234 s step in the stamps, heard by both); the
    # energy comparisons below hold across such a gap, and would not across a burst one lost
    # Gaps heard after the monitor's last estimate are the bag's only (a suite run beside two
    # busy loops: 13 live, 14 in the bag, whose tail ran on after the last estimate): the bag's
    # gaps up to that estimate are the monitor's, give or take the one its derivative window
    # had heard and not yet emitted. A burst lost by one side inside the window would show in
    # the energies compared below.
    upto = analyze_bag(bag, robot, end=live["stamp"] - res.summary["first_time"]).summary["gaps"]
    assert upto <= live["gaps"] <= min(upto + 1, res.summary["gaps"]), (
        f"gaps: {live['gaps']} live, {upto} in the bag up to its last estimate, "
        f"{res.summary['gaps']} in all of it")
    # (one run beside two busy loops and the whole suite heard no gap on either side: the
    # stall's time and the demo's rows say when it came)
    skipped = "sensor samples (a gap" in stdout        # scalf_sim's warning when it skips
    assert kind != "kinematic" or live["gaps"] >= 1, (
        f"the 0.5 s stall (at the row of t = {stalled_at} s) left no gap; {res.summary['gaps']} "
        f"in the whole bag; the sim warned of skipped samples: {skipped}; the demo's "
        f"output:\n{stdout[-3000:]}")
    # the sim says that it skipped ahead (it used to be silent, and a gap was then read as a
    # loss of the monitor's)
    assert kind != "kinematic" or skipped, stdout[-3000:]
    # The recorder subscribes when discovery shows it the topic, up to a discovery period after
    # the monitor: the bag may lack the first samples the monitor integrated (two runs under load
    # lost 13 and 21 J of ~2550 that way). So compare the energy both integrated between two of
    # the monitor's own estimates that lie inside the bag: the same samples on both sides.
    t_first = res.summary["first_time"]
    start_stamp, start_energy = next((t, e) for t, e in estimates if t > t_first + 0.5)
    before = analyze_bag(bag, robot, end=start_stamp - t_first).summary["energy_j"]
    live_delta = live["energy"] - start_energy
    offline_delta = live["offline_energy"] - before
    assert live_delta > 0.5 * live["energy"]
    assert offline_delta == pytest.approx(live_delta, rel=1e-3)
    # the analysis makes the same comparison itself (its base: the first estimate in the bag)
    base = live["base"]
    assert base["offline_energy"] is not None and base["stamp"] <= start_stamp
    assert live["offline_energy"] - base["offline_energy"] == pytest.approx(
        live["energy"] - base["energy"], rel=1e-3)
    # energy cost over the same last whole cycles the monitor used (kinematic robot). On the
    # twin a cycle's distance comes from scalf/odom, published in the tick of a cylinder sample:
    # monitor and recorder can receive the two in either order, so a cycle's end sees one
    # odometry message more or less live than offline (measured: 0.16 % idle, 1.0 % with two
    # busy loops); the twin's energies above are compared exactly, its cost is not
    if kind == "kinematic":
        done = [c for c in res.cycles if c["end"] <= live["cycle_end"] + 1e-9][-4:]
        offline_cost = (sum(c["total_energy_j"] for c in done)
                        / sum(c["distance_m"] for c in done))
        assert offline_cost == pytest.approx(live["energy_cost"], rel=1e-3)
    report = json.loads((tmp_path / "report" / "report.json").read_text())
    # the demo's report covers every cylinder sample recorded (how many a slow machine gave in
    # 8 s is its own business: a CI run's twin gave 2124 of 8000), none rejected
    recorded = cylinder_messages(bag)
    assert report["summary"]["samples_used"] == recorded > 0
    assert report["summary"]["samples_rejected"] == 0
    assert len(report["hydraulics"]["actuators"]) == len(robot.actuator_names)
    if kind == "free":             # it walked: the rolling hips' work was counted. How much of
        # the whole it is depends on when the setpoints arrived, so the share on the twin is
        # asked offline (test_physics.py); here it must stand clear of what sensor noise alone
        # reads on a held hip: 0.03 % on the rig, 0.5 J a hip in 8 s (offline the free walk's
        # hips do 2-5 % of the energy, 40-70 J each in 12 s)
        roll = [v["energy_j"] for k, v in report["joints"].items() if k.endswith("hip_roll")]
        assert len(roll) == 4 and min(roll) > 2.0, report["joints"]
        assert sum(roll) > 0.003 * report["summary"]["energy_j"], report["joints"]
        assert "fell" not in stdout
        from rosbags.highlevel import AnyReader
        from scalf_energy_ros.bag.typestore import typestore
        with AnyReader([bag], default_typestore=typestore()) as reader:
            gaits = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(
                [c for c in reader.connections if c.topic.endswith("gait_parameters")])]
        assert gaits and gaits[0].blend_duration == pytest.approx(3 * gaits[0].gait_cycle)
    if kind != "kinematic":        # the recorder's own bag calibrates to the twin's trunk (the
        # kinematic robot replays the model, whose feet carry the trunk alone: no twin to find)
        from scalf_energy_ros.cli.main import main
        argv = ["calibrate", str(bag), "--out", str(tmp_path / "cal"), "--json"]
        if kind == "variant":
            argv += ["--config", str(config)]
        assert main(argv) == 0
        fitted = json.loads((tmp_path / "cal" / "calibration.json").read_text())
        mass = fitted["parameters"]["robot.body_mass"]["fitted"]
        # the free trunk heaves and rolls: its cycles scatter more (200.2 +- 1.6 kg in 12)
        assert mass == pytest.approx(robot.body_mass, rel=0.03 if kind == "free" else 0.005)


def test_full_disk_while_recording_is_one_error_line(tmp_path, robot, domain, probe):
    """The disk fills up mid-recording (RLIMIT_FSIZE of 64 kB: writes fail with EFBIG): the
    recorder says so in one line, keeps what was written and exits 2, no traceback."""
    import resource

    def small_disk():
        resource.setrlimit(resource.RLIMIT_FSIZE, (64_000, 64_000))
    out = tmp_path / "full"
    cmd = [sys.executable, "-m", "scalf_energy_ros.cli", "record", "--out", str(out),
           "--topics", "/scalf/cylinder_states", "--flush-interval", "0.05"]
    rec = subprocess.Popen(cmd, env=ros_env(domain), stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True, preexec_fn=small_disk)
    try:
        pub = probe.node.create_publisher(CylinderState, "/scalf/cylinder_states", qos_for("/scalf/cylinder_states"))
        probe.wait_for(lambda: pub.get_subscription_count() > 0, 60, "the recorder to subscribe")
        first = 0
        while rec.poll() is None and first < 4000:     # ~600 bytes a message: 64 kB is ~100
            publish(probe, robot, pub, 100, rate=2000.0, first=first)
            first += 100
        stdout, stderr = rec.communicate(timeout=30)
    finally:
        if rec.poll() is None:
            rec.kill()
            rec.wait()
    errors = [line for line in stderr.splitlines() if line.startswith("scalf-energy: error:")]
    assert rec.returncode == 2, stdout + stderr
    assert "Traceback" not in stderr and len(errors) == 1, stderr
    assert "File too large" in errors[0] and str(out) in errors[0]
    res = analyze_bag(out, robot)                      # what reached the disk is readable
    assert res.summary["samples_used"] > 20


def test_recorder_reports_requested_topics_it_has_not_seen(tmp_path, robot, domain, probe):
    """After its discovery period the recorder says which requested topics no one publishes
    (it used to miss them silently), and records them once they appear."""
    out = tmp_path / "late"
    cmd = [sys.executable, "-m", "scalf_energy_ros.cli", "record", "--out", str(out),
           "--topics", "scalf/cylinder_states", "scalf/odom", "--duration", "30"]
    rec = subprocess.Popen(cmd, env=ros_env(domain), stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, text=True)
    try:
        lines = []
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            line = rec.stdout.readline()
            lines.append(line)
            if "not recording yet" in line:
                break
        report = [line for line in lines if "not recording yet" in line]
        assert report, "".join(lines)
        assert "/scalf/cylinder_states" in report[0] and "/scalf/odom" in report[0]
        pub = probe.node.create_publisher(CylinderState, "/scalf/cylinder_states", qos_for("/scalf/cylinder_states"))
        probe.wait_for(lambda: pub.get_subscription_count() > 0, 30,
                       "the recorder to pick up the late topic")
        publish(probe, robot, pub, 50)
        rec.send_signal(signal.SIGINT)                # the recorder drains what DDS delivered
        rec.communicate(timeout=60)
    finally:
        if rec.poll() is None:
            rec.kill()
            rec.wait()
    assert rec.returncode == 0
    assert count(out) == 50
