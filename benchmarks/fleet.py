"""Fleet analysis: serial against a local Dask cluster, and the scheduler's cost per task.

    .venv/bin/python benchmarks/fleet.py [--bags 16] [--messages 250000] [--workers 2]

Writes BAGS bags of MESSAGES CylinderState messages each (a simulated SCalf at 1 kHz, MCAP),
then times ``scalf-energy analyze DIR --csv`` serially and with ``--workers N`` (each in a
fresh process, the cluster's start included), checks that both print the same bytes, and
prints the speed-up (goal on this 2-core machine: >= 1.7x with 2 workers). The per-task cost of
the scheduler is measured on the same kind of cluster: 1,000 tasks that do nothing, and 64
analyses of a 10-message bag against the same analyses in one process.
"""
from __future__ import annotations

import argparse
import os
import pathlib
import subprocess
import sys
import tempfile
import time

REPO = pathlib.Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO), str(REPO / "tests")]


def timed_cli(*args) -> tuple:
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "scalf_energy_ros.cli", *args],
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"analyze failed: {r.stderr.strip()[-500:]}")
    return time.perf_counter() - t0, r.stdout


def noop(x):
    return x


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bags", type=int, default=16)
    ap.add_argument("--messages", type=int, default=250_000)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    from bag_helpers import make_long_bag
    from scalf_energy_ros.model import load_config
    robot, gait, _ = load_config()
    with tempfile.TemporaryDirectory(prefix="scalf-fleet-") as tmp:
        root = pathlib.Path(tmp)
        t0 = time.perf_counter()
        for k in range(args.bags):
            change = {"duty_cycle": (0.4, 0.5, 0.6)[k % 3]}
            make_long_bag(root / "fleet" / f"robot{k % 4}" / f"bag_{k:03d}", robot,
                          gait.replace(**change), args.messages, start=1.7e9 + 3600 * k,
                          namespace=f"/robot{k % 4}")
        size = sum(f.stat().st_size for f in (root / "fleet").rglob("*") if f.is_file())
        total = args.bags * args.messages
        print(f"{args.bags} bags x {args.messages:,} messages ({size / 1e9:.2f} GB) written in "
              f"{time.perf_counter() - t0:.1f} s; {os.cpu_count()} cores")
        serial, out_s = timed_cli("analyze", str(root / "fleet"), "--csv")
        dask, out_d = timed_cli("analyze", str(root / "fleet"), "--csv", "--workers",
                                str(args.workers))
        assert out_s == out_d, "the Dask run printed other bytes than the serial run"
        print(f"serial:            {serial:6.2f} s  {total / serial:>10,.0f} msg/s  "
              f"{serial / args.bags:.3f} s a bag")
        print(f"--workers {args.workers}:       {dask:6.2f} s  {total / dask:>10,.0f} msg/s  "
              f"speed-up {serial / dask:.2f}x, the cluster's start included; same CSV bytes")
        import logging
        from dask.distributed import Client, LocalCluster
        with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                          host="127.0.0.1", dashboard_address=None,
                          silence_logs=logging.CRITICAL) as cluster, Client(cluster) as client:
            client.run(lambda: __import__("scalf_energy_ros.fleet.task"))   # workers warm
            running, out_r = timed_cli("analyze", str(root / "fleet"), "--csv", "--scheduler",
                                       cluster.scheduler_address)
            assert out_s == out_r, "the --scheduler run printed other bytes than the serial run"
            print(f"--scheduler (a running {args.workers}-worker cluster): {running:6.2f} s  "
                  f"{total / running:>10,.0f} msg/s  speed-up {serial / running:.2f}x "
                  f"(goal >= 1.7x); same CSV bytes")
            overhead(root, robot, gait, client)
    return 0


def overhead(root: pathlib.Path, robot, gait, client) -> None:
    """The scheduler's cost per task on a running local cluster."""
    from bag_helpers import make_long_bag
    from dask.distributed import wait
    from scalf_energy_ros.fleet.inputs import expand
    from scalf_energy_ros.fleet.task import analyze_one
    workers = len(client.scheduler_info()["workers"])
    tiny = [root / "tiny" / f"t{k:02d}" for k in range(64)]
    for path in tiny:
        make_long_bag(path, robot, gait, 10)
    bags = expand([str(root / "tiny")]).bags
    t0 = time.perf_counter()
    for bag in bags:
        analyze_one(bag, robot)
    in_process = (time.perf_counter() - t0) / len(bags)
    client.submit(noop, 0).result()
    futures = client.map(analyze_one, bags, robot=robot, pure=False)   # warm the workers
    wait(futures)
    del futures
    t0 = time.perf_counter()
    wait(client.map(noop, range(1000), pure=False))
    per_noop = (time.perf_counter() - t0) / 1000
    t0 = time.perf_counter()
    wait(client.map(analyze_one, bags, robot=robot, pure=False))
    on_cluster = (time.perf_counter() - t0) / len(bags)
    print(f"per task: a no-op task {per_noop * 1e3:.2f} ms through the scheduler; a 10-message "
          f"bag {in_process * 1e3:.1f} ms in one process, {on_cluster * 1e3:.1f} ms a bag on "
          f"{workers} workers (wall time / bags)")


if __name__ == "__main__":
    raise SystemExit(main())
