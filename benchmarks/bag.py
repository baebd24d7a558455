"""Bag analysis speed and memory: `analyze` against a bare rosbags read + deserialize loop.

Writes bags of N CylinderState messages (default 300,000; a simulated SCalf at 1 kHz) in MCAP
and in sqlite3 storage, each with the cylinder topic alone and with nav_msgs/Odometry at 100 Hz
interleaved (as the twin and a real robot record them), then, each in a fresh process, times
(a) the baseline: rosbags' Reader and ``deserialize_cdr`` over every message, and (b)
``analyze_bag`` (decoding in bulk, the log-time merge, the sensor path, odometry distances, the
supply chain and the live monitor's accounting, streamed chunk by chunk). Prints msg/s, the
ratio and the peak RSS of each process. Both children tune the allocator as the
``scalf-energy`` command does (scalf_energy_ros/runtime.py).

    .venv/bin/python benchmarks/bag.py [--messages 300000] [--storage mcap,sqlite3]
                                       [--odometry 0,100] [--chunks]

The rates count every message of the bag on both sides. ``--chunks`` instead rewrites one
MCAP bag (with odometry) with the ``mcap`` writer at 4 MiB down to 1 KiB chunks and prints,
for each, the chunk and batch counts, the time per message of ``analyze_bag`` and of
``recover`` against the 4 MiB one, and the merge's work (held batches touched, per batch).
"""
from __future__ import annotations

import argparse
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

ROLE = "--child"
RATE = 1000.0            # cylinder samples per second


def write_bag(path: pathlib.Path, n: int, storage: str, odometry: float = 0.0) -> int:
    """N CylinderState messages; serialized once, stamps and values patched in the bytes."""
    from scalf_energy_ros.monitor.wire import layout_of
    from scalf_energy_ros.bag.typestore import CYLINDER_STATE, typestore
    from scalf_energy_ros.bag.writer import DurableBagWriter
    from scalf_energy_ros.model import load_config
    from scalf_energy_ros.model.sensing.sensors import simulate_sensors
    robot, gait, _ = load_config()
    st = typestore()
    T = st.types
    period = 500                                   # one gait cycle at 1 kHz, repeated
    t = np.arange(period) / RATE
    length, force, _ = simulate_sensors(robot, gait, t)
    msg = T[CYLINDER_STATE](header=T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id="base_link"),
        name=list(robot.actuator_names), length=length[0].ravel(), force=force[0].ravel())
    template = np.frombuffer(bytes(st.serialize_cdr(msg, CYLINDER_STATE)), dtype=np.uint8)
    lay = layout_of(template.tobytes())
    w = DurableBagWriter(path, storage, flush_interval=None)
    w.add_topic("/scalf/cylinder_states", CYLINDER_STATE)
    every = int(round(RATE / odometry)) if odometry else 0      # samples per odometry message
    if every:
        w.add_topic("/scalf/odom", "nav_msgs/msg/Odometry")
    written = 0
    block = 10_000
    for start in range(0, n, block):
        idx = np.arange(start, min(n, start + block))
        rows = np.tile(template, (idx.size, 1))
        stamp_ns = 1_000_000_000_000 + idx * int(1e9 / RATE)
        rows[:, 4:8] = (stamp_ns // 1_000_000_000).astype("<i4").view(np.uint8).reshape(-1, 4)
        rows[:, 8:12] = (stamp_ns % 1_000_000_000).astype("<u4").view(np.uint8).reshape(-1, 4)
        k = idx % period
        width = 8 * lay.count                  # float64 per cylinder: 12 on SCalf
        rows[:, lay.length_at:lay.length_at + width] = \
            length[k].reshape(-1, lay.count).view(np.uint8)
        rows[:, lay.force_at:lay.force_at + width] = \
            force[k].reshape(-1, lay.count).view(np.uint8)
        for j, (i, row) in zip(idx, zip(stamp_ns, rows)):
            w.write("/scalf/cylinder_states", int(i), row.tobytes())
            written += 1
            if every and j % every == 0:
                w.write("/scalf/odom", int(i) + 1, _odometry(st, int(i), float(j) / RATE))
                written += 1
    w.close()
    return written


def _odometry(st, stamp_ns: int, x: float) -> bytes:
    T = st.types
    msg = T["nav_msgs/msg/Odometry"](
        header=T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](
            sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000), frame_id="odom"),
        child_frame_id="base_link",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=x, y=0.0, z=0.0),
            orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)),
            covariance=np.zeros(36)),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=T["geometry_msgs/msg/Twist"](
            linear=T["geometry_msgs/msg/Vector3"](x=1.0, y=0.0, z=0.0),
            angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)),
            covariance=np.zeros(36)))
    return bytes(st.serialize_cdr(msg, "nav_msgs/msg/Odometry"))


def child(kind: str, path: str) -> None:
    """Time one reader (imports excluded) and print messages and seconds."""
    from rosbags.rosbag2 import Reader
    from scalf_energy_ros.analysis.analyze import analyze_bag
    from scalf_energy_ros.bag.typestore import typestore
    from scalf_energy_ros.model import load_config
    from scalf_energy_ros.runtime import tune_allocator
    tune_allocator()                  # as `scalf-energy` does; the same for both, to be fair
    st = typestore()
    robot, _, _ = load_config()
    start = time.perf_counter()
    if kind == "baseline":
        n = 0
        with Reader(path) as r:
            for conn, _, raw in r.messages():
                st.deserialize_cdr(raw, conn.msgtype)
                n += 1
    else:
        s = analyze_bag(path, robot).summary
    seconds = time.perf_counter() - start
    if kind != "baseline":
        with Reader(path) as r:        # every message of the bag, as the baseline counts them
            n = sum(c.msgcount for c in r.connections) if s["samples_used"] else 0
    # peak RSS of this process since exec (ru_maxrss of a child would include the parent's
    # memory at fork time)
    hwm = next(int(line.split()[1]) for line in open("/proc/self/status")
               if line.startswith("VmHWM:"))
    print(n, seconds, hwm / 1024.0)


def run_child(kind: str, path: pathlib.Path):
    proc = subprocess.Popen([sys.executable, __file__, ROLE, kind, str(path)],
                            stdout=subprocess.PIPE, text=True)
    out = proc.stdout.read()
    if proc.wait():
        raise SystemExit(f"{kind} failed")
    n, seconds, rss = out.split()
    return int(n), float(seconds), float(rss)


def chunk_scaling(tmp: pathlib.Path, n: int) -> None:
    """analyze_bag's time per message and the merge's work from 4 MiB down to 1 KiB chunks."""
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests"))
    from bag_helpers import rewrite_mcap
    from scalf_energy_ros.bag import merge
    from scalf_energy_ros.analysis.analyze import analyze_bag
    from scalf_energy_ros.model import load_config
    robot, _, _ = load_config()
    source = tmp / "scaling"
    write_bag(source, n, "mcap", 100.0)
    works = []
    finish = merge.LogTimeMerge.finish

    def counting(self):
        yield from finish(self)
        works.append((self.work, self._arrivals))
    merge.LogTimeMerge.finish = counting
    print(f"chunk scaling: {n:,} cylinder messages with odometry at 100 Hz, rewritten by the "
          "mcap writer")
    base = None
    recovered = None
    for kib in (4096, 64, 4, 2, 1):
        bag = rewrite_mcap(next(source.glob("*.mcap")), tmp / f"chunks_{kib}",
                           chunk_size=kib << 10)
        best = min(_timed(analyze_bag, bag, robot) for _ in range(3))
        seconds, cost = best
        work, batches = works[-1]
        again = min(_timed_recover(bag, tmp / f"recovered_{kib}_{i}") for i in range(5))
        base = base or seconds
        recovered = recovered or again
        print(f"  {kib:>5} KiB chunks: {_chunk_count(bag):>6,} chunks, {batches:>6,} batches, "
              f"analyze {seconds:6.3f} s ({seconds / base:4.2f} x the 4 MiB time per message), "
              f"recover {again:6.3f} s ({again / recovered:4.2f} x), merge work "
              f"{work / max(1, batches):.2f} per batch, energy {cost:.9f} J")


def _chunk_count(bag) -> int:
    """The bag's chunks, counted by the ``mcap`` package's reader."""
    from mcap.reader import make_reader
    with open(next(bag.glob("*.mcap")), "rb") as f:
        return len(make_reader(f).get_summary().chunk_indexes)


def _timed_recover(bag, out) -> float:
    from scalf_energy_ros.bag.recovery import recover
    start = time.perf_counter()
    recover(bag, out)
    return time.perf_counter() - start


def _timed(analyze_bag, bag, robot):
    start = time.perf_counter()
    cost = analyze_bag(bag, robot).summary["energy_j"]
    return time.perf_counter() - start, cost


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1] == ROLE:
        child(sys.argv[2], sys.argv[3])
        return
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--messages", type=int, default=300_000)
    parser.add_argument("--storage", default="mcap,sqlite3")
    parser.add_argument("--odometry", default="0,100", metavar="HZ,...",
                        help="odometry rates to interleave (default 0,100: without and with)")
    parser.add_argument("--chunks", action="store_true",
                        help="time per message against the chunk size instead")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="scalf_bag_bench_") as tmp:
        if args.chunks:
            chunk_scaling(pathlib.Path(tmp), min(args.messages, 30_000))
            return
        for storage in args.storage.split(","):
            for odometry in (float(x) for x in args.odometry.split(",")):
                bag = pathlib.Path(tmp) / f"bench_{storage}_{odometry:g}"
                t0 = time.perf_counter()
                total = write_bag(bag, args.messages, storage, odometry)
                size = sum(f.stat().st_size for f in bag.iterdir()) / 2 ** 20
                print(f"{storage}, odometry {odometry:g} Hz: wrote {args.messages:,} "
                      f"CylinderState messages ({total - args.messages:,} odometry) "
                      f"({size:.0f} MiB) in {time.perf_counter() - t0:.1f} s")
                base = run_child("baseline", bag)
                ours = run_child("analyze", bag)
                for name, (n, s, rss) in (("rosbags read + deserialize_cdr", base),
                                          ("scalf-energy analyze", ours)):
                    print(f"  {name:<32} {n:>9,} msg in {s:6.2f} s = {n / s:>10,.0f} msg/s, "
                          f"peak RSS {rss:6.0f} MiB")
                print(f"  ratio analyze / baseline: "
                      f"{(ours[0] / ours[1]) / (base[0] / base[1]):.1f} x")
                shutil.rmtree(bag)


if __name__ == "__main__":
    main()
