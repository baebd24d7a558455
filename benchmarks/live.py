"""Live monitoring speed: energy_monitor vs a bare rclpy relay, fed from another process.

A publisher process sends CylinderState messages (every cylinder of SCalf's description, twelve,
simulated values,
a sequence number in header.frame_id, stamped at send time) at 1 kHz and then at higher rates.
In this process, first a bare relay node (subscribe, republish) and then the real
energy_monitor node (its own raw subscription, remapped) receive them with the same sensor-data
QoS; for each we print the
messages lost, the latency from the header stamp to the end of the callback (p50/p99) and the
CPU used. Everything stays on loopback on a domain of its own.

    .venv/bin/python benchmarks/live.py [--rates 1000,2000,4000] [--seconds 5] [--repeat 3]

Each node runs ``--repeat`` times per rate, alternating with the relay; the table gives the
medians (messages sent and lost are summed) and the range of the per-run latency ratios.
"""
from __future__ import annotations

import argparse
import os
import signal
import struct
import subprocess
import sys
import time

import numpy as np

ROLE_PUBLISHER = "--publisher"


def publisher(rate: float, seconds: float) -> None:
    """Send CylinderState at ``rate`` for ``seconds``; print how many were sent."""
    import rclpy
    from scalf_energy_msgs.msg import CylinderState

    from scalf_energy_ros.model import load_config
    from scalf_energy_ros.model.sensing.sensors import simulate_sensors
    from scalf_energy_ros import topics
    from scalf_energy_ros.nodes.qos import rclpy_qos
    from scalf_energy_ros.nodes.stamps import to_stamp

    robot, gait, _ = load_config()
    t = np.arange(0.0, gait.gait_cycle, 1.0 / rate)
    length, force, _ = simulate_sensors(robot, gait, t)
    length = [row.ravel().tolist() for row in length]
    force = [row.ravel().tolist() for row in force]
    rclpy.init()
    node = rclpy.create_node("bench_publisher")
    pub = node.create_publisher(CylinderState, "/bench/cylinder_states", rclpy_qos(topics.SENSOR))
    deadline = time.monotonic() + 10.0
    while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    names = list(robot.actuator_names)
    sent = 0
    start = time.perf_counter()
    period = 1.0 / rate
    msg = CylinderState()
    msg.name = names
    while True:
        now = time.perf_counter()
        if now - start >= seconds:
            break
        due = int((now - start) / period) + 1
        while sent < due:
            i = sent % len(length)
            msg.header.stamp = to_stamp(time.time())
            msg.header.frame_id = str(sent)
            msg.length = length[i]
            msg.force = force[i]
            pub.publish(msg)
            sent += 1
        sleep = start + sent * period - time.perf_counter()
        if sleep > 0:
            time.sleep(sleep)
    print(sent, flush=True)
    node.destroy_node()
    rclpy.try_shutdown()


def measure(kind: str, rate: float, seconds: float, env: dict, executor_kind: str = "events") -> dict:
    """Receive one publisher run with ``kind`` ('relay' or 'monitor') on ``executor_kind``
    ('single': rclpy's SingleThreadedExecutor, 'events': its EventsExecutor)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from scalf_energy_msgs.msg import CylinderState

    from scalf_energy_ros.nodes.process import settle_gc
    from scalf_energy_ros import topics
    from scalf_energy_ros.nodes.qos import rclpy_qos
    from scalf_energy_ros.nodes.stamps import to_sec
    from scalf_energy_ros.nodes.energy_monitor import EnergyMonitor

    latencies, seqs, compute = [], [], []
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=int(env["ROS_DOMAIN_ID"]))
    if kind == "relay":
        node = rclpy.create_node("bench_relay", context=ctx)
        out = node.create_publisher(CylinderState, "/bench/relayed", rclpy_qos(topics.SENSOR))

        def callback(msg):
            out.publish(msg)
            latencies.append(time.time() - to_sec(msg.header.stamp))
            seqs.append(int(msg.header.frame_id))
        node.create_subscription(CylinderState, "/bench/cylinder_states", callback,
                                 rclpy_qos(topics.SENSOR))
    else:
        class Instrumented(EnergyMonitor):
            """The real node, its cylinder callback timed (it receives the raw bytes; their
            block goes through the sensor path at the next timer tick, or at 256 samples)."""

            def _on_cylinder_bytes(self, data):
                start = time.perf_counter()
                if kind != "idle":
                    super()._on_cylinder_bytes(data)
                compute.append(time.perf_counter() - start)
                sec, nanosec = struct.unpack_from("<iI", data, 4)   # for the latency only
                latencies.append(time.time() - (sec + 1e-9 * nanosec))
                n, = struct.unpack_from("<I", data, 12)         # header.frame_id: the sequence
                seqs.append(int(data[16:16 + n - 1]))
        # the node's own subscription (raw, sensor-data QoS), remapped to the bench topic
        central = ["-p", "derivative_half_window:=1", "-p", "torque_half_window:=0"]
        node = Instrumented(context=ctx, cli_args=[
            "--ros-args", "-r", "/scalf/cylinder_states:=/bench/cylinder_states",
            *(central if kind == "central" else [])])
    if executor_kind == "events":
        from rclpy.experimental import EventsExecutor
        executor = EventsExecutor(context=ctx)
    else:
        executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    settle_gc()                 # as spin_nodes does for every node (relay and monitor alike)
    proc = subprocess.Popen([sys.executable, __file__, ROLE_PUBLISHER, str(rate), str(seconds)],
                            env=env, stdout=subprocess.PIPE, text=True)
    cpu0, wall0 = time.process_time(), time.monotonic()
    try:
        while proc.poll() is None:          # as the nodes spin (nodes/process.py)
            executor.spin_once(timeout_sec=0.01)
        end = time.monotonic() + 0.5
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
        cpu, wall = time.process_time() - cpu0, time.monotonic() - wall0
        sent = int(proc.stdout.read().strip() or 0)
    finally:
        if proc.poll() is None:
            proc.kill()
        executor.shutdown()
        node.destroy_node()
        ctx.try_shutdown()
    lat = np.array(latencies) * 1e6
    return {"sent": sent, "received": len(set(seqs)), "lost": sent - len(set(seqs)),
            "p50_us": float(np.percentile(lat, 50)) if lat.size else float("nan"),
            "p99_us": float(np.percentile(lat, 99)) if lat.size else float("nan"),
            "cpu_pct": 100.0 * cpu / wall,
            "callback_us": float(np.median(compute) * 1e6) if compute else float("nan")}


def three_nodes(rate: float, seconds: float, env: dict) -> dict:
    """trajectory_publisher, scalf_sim at ``rate`` and energy_monitor as three processes (as
    ``ros2 run`` starts them); over a steady window of ``seconds`` after a 2 s warm-up, the
    monitor's own counters: samples used against the sim's rate x the window, rejected, gaps."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from scalf_energy_msgs.msg import EnergyEstimate

    from scalf_energy_ros import topics
    from scalf_energy_ros.nodes.qos import rclpy_qos
    from scalf_energy_ros.nodes.stamps import to_sec

    import tempfile
    bin_dir = os.path.dirname(sys.executable)
    procs = []
    sim_log = tempfile.TemporaryFile(mode="w+")       # the sim says when it skipped samples
    for name, params in (("energy_monitor", {}), ("scalf_sim", {"rate": rate}),
                         ("trajectory_publisher", {"publish_rate": 100.0})):
        args = [os.path.join(bin_dir, name), "--ros-args"]
        for k, v in params.items():
            args += ["-p", f"{k}:={v}"]
        procs.append(subprocess.Popen(args, env=env, stdout=subprocess.DEVNULL,
                                      stderr=sim_log if name == "scalf_sim" else subprocess.DEVNULL,
                                      stdin=subprocess.DEVNULL))
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=int(env["ROS_DOMAIN_ID"]))
    node = rclpy.create_node("bench_probe", context=ctx)
    got = []
    node.create_subscription(EnergyEstimate, "/" + topics.ENERGY, got.append,
                             rclpy_qos(topics.COMMAND))
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)

    def spin_until(cond, timeout):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and not cond():
            executor.spin_once(timeout_sec=0.05)
        return cond()

    try:
        if not spin_until(lambda: got and got[-1].samples_used > 0, 60):
            return {"error": "no estimate with samples in 60 s"}
        first = got[-1]
        spin_until(lambda: to_sec(got[-1].header.stamp) - to_sec(first.header.stamp) >= 2.0, 30)
        a = got[-1]
        spin_until(lambda: to_sec(got[-1].header.stamp) - to_sec(a.header.stamp) >= seconds,
                   seconds * 10 + 30)
        b = got[-1]
    finally:
        for p in procs:
            p.send_signal(signal.SIGINT)
        for p in procs:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
        executor.shutdown()
        node.destroy_node()
        ctx.try_shutdown()
    sim_log.seek(0)
    skipped = sum(int(line.split("skipped ")[1].split()[0]) for line in sim_log
                  if "sensor samples" in line and "skipped " in line)
    sim_log.close()
    window = to_sec(b.header.stamp) - to_sec(a.header.stamp)
    expected = window * rate
    used = b.samples_used - a.samples_used
    return {"window_s": window, "expected": expected, "used": used,
            # the window's stamps give the samples due to within one: none lost is 0
            "lost_pct": 100.0 * max(0, round(expected) - used) / expected if expected > 0
            else float("nan"),
            "rejected": b.samples_rejected - a.samples_rejected, "gaps": b.gaps - a.gaps,
            "sim_skipped": skipped}


def main() -> None:
    from scalf_energy_ros.model import load_config
    if len(sys.argv) > 1 and sys.argv[1] == ROLE_PUBLISHER:
        publisher(float(sys.argv[2]), float(sys.argv[3]))
        return
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rates", default="1000,2000,4000", help="Hz, comma separated")
    parser.add_argument("--seconds", type=float, default=5.0, help="per run")
    parser.add_argument("--idle-monitor", action="store_true",
                        help="also run the energy_monitor node with its callback emptied "
                             "(separates rclpy's cost from the model's)")
    parser.add_argument("--central", action="store_true",
                        help="also run the energy_monitor with the central difference and each "
                             "sample's own torque (derivative_half_window 1, torque_half_window "
                             "0): what the default line fits cost")
    parser.add_argument("--repeat", type=int, default=3,
                        help="runs of each node per rate, alternating relay and monitor so "
                             "that the machine's drift hits both; medians are compared")
    parser.add_argument("--nodes", action="store_true",
                        help="instead: the three nodes as processes (trajectory_publisher, "
                             "scalf_sim at each rate, energy_monitor), the monitor's counters "
                             "over a steady window")
    parser.add_argument("--executor", choices=("single", "events"), default="events",
                        help="the receiving executor: rclpy's EventsExecutor (the monitor "
                             "node's) or its SingleThreadedExecutor")
    args = parser.parse_args()
    env = dict(os.environ)
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.setdefault("ROS_DOMAIN_ID", str(150 + os.getpid() % 50))
    os.environ.update(env)
    if args.nodes:
        print(f"domain {env['ROS_DOMAIN_ID']}, three processes, {args.seconds:g} s steady window "
              "after 2 s, by the monitor's estimate stamps")
        print(f"{'rate Hz':>8} | {'window s':>8} | {'expected':>8} | {'used':>8} | "
              f"{'lost %':>7} | {'rejected':>8} | {'gaps':>4} | sim skipped (whole run)")
        for rate in (float(r) for r in args.rates.split(",")):
            for _ in range(max(1, args.repeat)):
                r = three_nodes(rate, args.seconds, env)
                if "error" in r:
                    print(f"{rate:8.0f} | {r['error']}", flush=True)
                    continue
                print(f"{rate:8.0f} | {r['window_s']:8.2f} | {r['expected']:8.0f} | "
                      f"{r['used']:8d} | {r['lost_pct']:7.3f} | {r['rejected']:8d} | "
                      f"{r['gaps']:4d} | {r['sim_skipped']}", flush=True)
        return
    kinds = (["relay", "monitor"] + (["central"] if args.central else [])
             + (["idle"] if args.idle_monitor else []))
    print(f"domain {env['ROS_DOMAIN_ID']}, {args.executor} executor, {args.seconds:g} s per run, {args.repeat} runs of each "
          f"node per rate (alternating), {len(load_config()[0].actuator_names)} cylinders per "
          "message; medians over the runs")
    print(f"{'rate Hz':>8} | {'node':<8} | {'sent':>6} | {'lost':>6} | {'p50 us':>8} | "
          f"{'p99 us':>8} | {'CPU %':>6} | latency vs relay (monitor callback median)")
    for rate in (float(r) for r in args.rates.split(",")):
        runs = {k: [] for k in kinds}
        for _ in range(max(1, args.repeat)):
            for kind in kinds:
                runs[kind].append(measure(kind, rate, args.seconds, env, args.executor))
        med = {k: {f: float(np.median([r[f] for r in v])) for f in v[0]} for k, v in runs.items()}
        for k, v in runs.items():
            med[k]["sent"] = sum(r["sent"] for r in v)
            med[k]["lost"] = sum(r["lost"] for r in v)
        relay = med["relay"]
        for name in kinds:
            r = med[name]
            ratio = ""
            if name != "relay":
                pairs = [m["p50_us"] / b["p50_us"] for m, b in zip(runs[name], runs["relay"])]
                ratio = (f"p50 x{r['p50_us'] / relay['p50_us']:.2f} (runs "
                         f"{min(pairs):.2f}-{max(pairs):.2f}), p99 x{r['p99_us'] / relay['p99_us']:.2f}"
                         f" ({r['callback_us']:.0f} us)")
            print(f"{rate:8.0f} | {name:<8} | {int(r['sent']):6d} | {int(r['lost']):6d} | "
                  f"{r['p50_us']:8.0f} | {r['p99_us']:8.0f} | {r['cpu_pct']:6.1f} | {ratio}",
                  flush=True)


if __name__ == "__main__":
    main()
