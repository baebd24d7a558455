"""Speed of the MuJoCo physics twin: MuJoCo alone, the twin with its controller, `simulate`.

    .venv/bin/python benchmarks/physics.py [--seconds 20]

Prints simulated seconds per wall second (real-time factor) of
  * MuJoCo's own step on the SCalf model, no controller (the baseline, same run),
  * the twin: controller + MuJoCo + sensor recording at 1 kHz (``run_twin``),
  * the whole ``scalf-energy simulate`` path: twin, bag writing and the offline analysis,
and the twin's cost as a ratio of the baseline. The goal of the twin alone is >= 20x real time.

With ``--bus S`` (default 20; 0 skips it) it also runs ``scalf-energy demo`` for S s on a
loopback-only domain of its own: the twin node's closing line (simulated against wall seconds,
lag skipped) and the monitor's samples and gaps. The goal on the bus: >= 1x, 0 lost samples.
"""
from __future__ import annotations

import argparse
import pathlib
import sys
import tempfile
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from scalf_energy_ros.model.description.config import gait_from_params, load_params, robot_from_params  # noqa: E402
from scalf_energy_ros.physics.offline import run_twin  # noqa: E402
from scalf_energy_ros.physics.params import physics_from_params  # noqa: E402
from scalf_energy_ros.physics.recording import write_run_bag  # noqa: E402
from scalf_energy_ros.physics.report import summarize  # noqa: E402
from scalf_energy_ros.physics.twin import Twin  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per figure")
    ap.add_argument("--bus", type=float, default=20.0, metavar="S",
                    help="seconds of the demo on the bus (0: skip)")
    args = ap.parse_args()
    params = load_params()
    robot, gait = robot_from_params(params), gait_from_params(params)
    physics = physics_from_params(params)
    twin = Twin(robot, physics)
    n = int(args.seconds * physics.control_rate)
    t0 = time.perf_counter()
    for _ in range(n):
        twin.step()
    base = args.seconds / (time.perf_counter() - t0)
    print(f"MuJoCo step alone ({physics.substeps} x {physics.timestep * 1e3:g} ms per tick): "
          f"{base:7.1f}x real time")
    run = run_twin(robot, physics, gait, "paper", args.seconds)
    twin_rtf = run.duration / run.wall_seconds
    print(f"twin (controller + MuJoCo + sensors, 1 kHz):          {twin_rtf:7.1f}x real time "
          f"({twin_rtf / base:.2f} of the baseline); goal >= 20x")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        run = run_twin(robot, physics, gait, "paper", args.seconds)
        write_run_bag(pathlib.Path(tmp) / "bag", robot, run, 1.7e9)
        s = summarize(robot, run, pathlib.Path(tmp) / "bag")
        whole = args.seconds / (time.perf_counter() - t0)
    print(f"simulate (twin + bag + offline analysis):             {whole:7.1f}x real time")
    print(f"measured/predicted energy cost at the default gait: {s['measured_over_predicted']:.3f} "
          f"({s['measured_energy_cost_j_per_m']:.1f} vs {s['predicted_energy_cost_j_per_m']:.1f} J/m)")
    if args.bus > 0:
        return bus(args.bus)
    return 0


def bus(seconds: float) -> int:
    """The demo (twin node in its own process, publisher, monitor, recorder) for ``seconds``."""
    import json
    import os
    import random
    import re
    import subprocess
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
                   ROS_DOMAIN_ID=str(random.randrange(150, 200)))
        r = subprocess.run([sys.executable, "-m", "scalf_energy_ros.cli", "demo", "--duration",
                            str(seconds), "--out", tmp], env=env, capture_output=True, text=True,
                           timeout=seconds + 300)
        log = pathlib.Path(tmp, "scalf_physics_sim.log")
        closing = [ln for ln in log.read_text().splitlines() if "simulated" in ln] \
            if log.exists() else []
        if r.returncode != 0 or not closing:
            print(f"bus: the demo failed (exit {r.returncode}): {r.stderr.strip()[-300:]}")
            return 1
        f = re.search(r"simulated ([\d.]+) s in ([\d.]+) s .*lag skipped ([\d.]+) s", closing[-1])
        snap = json.loads(pathlib.Path(tmp, "demo_summary.json").read_text())["summary"]
        simulated, wall, lag = (float(v) for v in f.groups())
        print(f"on the bus (scalf-energy demo, {seconds:g} s): twin {simulated:.2f} simulated s in "
              f"{wall:.2f} wall s ({simulated / wall:.3f}x), lag skipped {lag:.3f} s; monitor "
              f"{snap['samples_used']} samples used, {snap['samples_rejected']} rejected, "
              f"{snap['gaps']} gaps; goal >= 1x and 0 lost")
        live = [ln.strip() for ln in r.stdout.splitlines() if "live monitor vs offline" in ln]
        if live:
            print(f"  {live[-1]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
