"""Clean shutdown, counted: start each node (and the demo), let it run a random time, send
SIGINT or SIGTERM, and count the runs that exit 0 without a traceback.

    .venv/bin/python benchmarks/shutdown.py [--runs 50]

Runs the nodes together (publisher, simulator, monitor, recorder) on a loopback domain of their
own, so that every callback is busy when the signal arrives.
"""
from __future__ import annotations

import argparse
import os
import random
import signal
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))

from ros_harness import executable, ros_env  # noqa: E402

NODES = ("trajectory_publisher", "scalf_sim", "energy_monitor", "bag_recorder")


def one_round(domain: int, rng: random.Random, tmp: str, round_no: int):
    procs = []
    for name in NODES:
        args = executable(name) + ["--ros-args"]
        if name == "bag_recorder":
            args += ["-p", f"out:={tmp}/bag{round_no}"]
        procs.append((name, subprocess.Popen(args, env=ros_env(domain), stdout=subprocess.PIPE,
                                             stderr=subprocess.STDOUT, text=True)))
    time.sleep(rng.uniform(1.5, 4.0))          # a random moment while everything runs
    sig = rng.choice([signal.SIGINT, signal.SIGTERM])
    for _, p in procs:
        p.send_signal(sig)
    results = []
    for name, p in procs:
        try:
            out = p.communicate(timeout=30)[0]
        except subprocess.TimeoutExpired:
            p.kill()
            out = p.communicate()[0]
        results.append((name, sig, p.returncode, "Traceback" in out, out))
    return results


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--runs", type=int, default=50, help="node runs in all (default 50)")
    args = ap.parse_args()
    rng = random.Random(7)
    domain = 60 + os.getpid() % 30
    rounds = -(-args.runs // len(NODES))
    counts = {n: [0, 0] for n in NODES}
    bad = []
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(rounds):
            for name, sig, code, tb, out in one_round(domain, rng, tmp, r):
                counts[name][1] += 1
                if code == 0 and not tb:
                    counts[name][0] += 1
                else:
                    bad.append((name, signal.Signals(sig).name, code, out[-800:]))
    total = sum(c[1] for c in counts.values())
    clean = sum(c[0] for c in counts.values())
    print(f"clean shutdowns: {clean} of {total} node runs (SIGINT/SIGTERM at random moments)")
    for name, (ok, n) in counts.items():
        print(f"  {name:22s} {ok} / {n}")
    for name, sig, code, tail in bad:
        print(f"--- {name} after {sig}: exit {code}\n{tail}")


if __name__ == "__main__":
    main()
