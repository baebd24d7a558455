"""``scalf-energy demo``: the simulated SCalf on the local bus, monitored live.

Brings up trajectory_publisher, the robot (``--robot physics``: the MuJoCo twin
scalf_physics_sim, the default, in a process of its own so that its 1 kHz loop never waits for the
other nodes; ``--robot kinematic``: scalf_sim, the model's own replay) and energy_monitor (in
this process, one executor) on
loopback discovery, with ROS_DOMAIN_ID if set, else a free domain; prints a line per second and
a summary; with ``--out`` writes the summary as JSON and a plot of power and energy cost.
"""
from __future__ import annotations

import json
import os
import pathlib
import random
import signal
import subprocess
import sys
import time
from typing import List, Optional, Sequence

from .. import topics
from .common import (add_config_option, add_out_option, fail, integer, maybe, number_in,
                     output_directory, seconds)


def register(sub) -> None:
    """Add the sub-command."""
    p = sub.add_parser("demo", help="run the simulated SCalf with the live energy monitor",
                       description="The simulated SCalf on the local bus (loopback DDS), "
                                   "monitored live: the MuJoCo twin, the trajectory publisher, the energy "
                                   "monitor and a recorder; a line a second, a summary, and the "
                                   "offline analysis of the recorded bag.")
    add_config_option(p)
    p.add_argument("--duration", type=seconds(0.0, 86400.0, open_low=True), default=20.0,
                   help="seconds of the robot's time to run: the twin's simulation clock, or the "
                        "wall clock from its first sample for --robot kinematic (default 20)")
    add_out_option(p, "output directory: the bag (bag_<date>_<time>), demo_summary.json, "
                      "demo_power.png, scalf_physics_sim.log and the offline report (report/) "
                      "(default: a new scalf_demo_* in the temporary directory)")
    p.add_argument("--no-record", action="store_true", help="do not record a bag")
    p.add_argument("--optimize", action="store_true",
                   help="also run energy_optimizer: closed-loop energy seeking at 1 m/s "
                        "(docs/seek.md; a trial takes ~6 s, so give --duration 240 for its "
                        "30 evaluations)")
    p.add_argument("--robot", choices=("physics", "kinematic"), default="physics",
                   help="the robot on the bus: the MuJoCo physics twin (default) or the "
                        "kinematic replay of the model (scalf_sim)")
    p.add_argument("--free-base", action="store_true",
                   help="the twin walks free under its balance controller instead of on the "
                        "sagittal rig (docs/physics.md)")
    p.add_argument("--real-time-factor", type=number_in(0.01, 100.0), default=1.0, metavar="X",
                   help="the twin's simulated seconds per wall second (default 1); every node "
                        "follows its /clock, so a busy machine slows it instead of skipping")
    p.add_argument("--dashboard", type=integer(0, 65535), default=None, metavar="PORT",
                   help="also serve the live energy dashboard on http://127.0.0.1:PORT/ "
                        "(docs/dashboard.md; 0: any free port)")
    p.add_argument("--foxglove", type=integer(0, 65535), default=None, metavar="PORT",
                   help="with --dashboard: also serve the Foxglove WebSocket protocol on "
                        "ws://127.0.0.1:PORT (docs/dashboard.md; 0: any free port)")
    p.add_argument("--domain-id", type=integer(0, 232), default=None, metavar="ID",
                   help="ROS domain (default: $ROS_DOMAIN_ID, else a free one)")
    p.set_defaults(func=run)


OUTPUT_FILES = ("demo_summary.json", "demo_power.png", "scalf_physics_sim.log")


def remove_previous_output(out: pathlib.Path) -> int:
    """Remove what an earlier demo wrote into ``out`` (its bags, report and files; nothing
    else): a second run must not leave a stale bag or figure beside the new report."""
    import shutil
    removed = 0
    for name in OUTPUT_FILES:
        if (out / name).is_file():
            (out / name).unlink()
            removed += 1
    for path in list(out.glob("bag_*")) + [out / "report"]:
        if path.is_dir() and (path.name == "report" or (path / "metadata.yaml").exists()
                              or any(path.glob("*.mcap")) or any(path.glob("*.db3"))):
            shutil.rmtree(path)
            removed += 1
    return removed


def free_domain(candidates: List[int], listen: float = 0.6) -> int:
    """The first candidate domain on which no other participant shows up within ``listen`` s."""
    import rclpy
    for domain in candidates:
        ctx = rclpy.Context()
        rclpy.init(context=ctx, domain_id=domain)
        try:
            node = rclpy.create_node("scalf_demo_probe", context=ctx)
            deadline = time.monotonic() + listen
            busy = False
            while time.monotonic() < deadline and not busy:
                time.sleep(0.05)
                busy = len(node.get_node_names()) > 1
            node.destroy_node()
        finally:
            ctx.try_shutdown()
        if not busy:
            return domain
    return candidates[-1]


def _end_with_parent() -> None:
    """In the child: SIGTERM when the demo dies, even by SIGKILL (Linux prctl PR_SET_PDEATHSIG)."""
    try:
        import ctypes
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)
    except (OSError, AttributeError):   # not Linux: the demo's stop() still ends it by PID
        pass


class TwinProcess:
    """scalf_physics_sim as a child process on the demo's domain, its output in ``log``; ended
    by its PID (SIGINT, then SIGKILL after 10 s). ``params_files``: the robot's config and its
    overlays, in order, given as ``ros2 run`` gives them (one ``--params-file`` each)."""

    def __init__(self, domain: int, log: pathlib.Path, real_time_factor: float = 1.0,
                 params_files: Sequence[pathlib.Path] = (), free_base: bool = False) -> None:
        self.log = log
        self._file = open(log, "w")
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
        ros_args = ["--ros-args", "-p", f"real_time_factor:={real_time_factor!r}"]
        for params_file in params_files:
            ros_args += ["--params-file", str(params_file)]
        if free_base:                      # after the file: the command line's value wins
            ros_args += ["-p", "physics.base:=free"]
        self.proc = subprocess.Popen([sys.executable, "-m", "scalf_energy_ros.nodes.physics_sim",
                                      *ros_args],
                                     env=env, stdout=self._file, stderr=subprocess.STDOUT,
                                     preexec_fn=_end_with_parent)
        print(f"scalf_physics_sim: PID {self.proc.pid}, log {log}")

    def exited(self) -> bool:
        """Whether the twin has stopped on its own."""
        return self.proc.poll() is not None

    def stop(self) -> str:
        """End the twin; its last output line if it had ended on its own with an error."""
        early = self.proc.poll()
        if early is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self._file.close()
        if early:
            lines = self.log.read_text(errors="replace").strip().splitlines()
            return lines[-1] if lines else f"exit status {early}"
        return ""


class DemoNodes:
    """The demo's robot on the bus: the nodes of this process (each kept by its role) and the
    twin's process; a context manager that ends them all, the recorder's bag finished first."""

    def __init__(self, args, domain: int, out: pathlib.Path, bag_dir: pathlib.Path) -> None:
        import rclpy
        from rclpy.parameter import Parameter
        from ..model.description.config import load_params
        from ..nodes.energy_monitor import EnergyMonitor
        from ..nodes.scalf_sim import ScalfSim
        from ..nodes.trajectory_publisher import TrajectoryPublisher
        config = load_params(args.config)          # the robot, as the tools load it
        # on the twin every node follows its /clock (a busy machine slows it, never skips)
        kw = ({"parameter_overrides": [Parameter("use_sim_time", value=True)]}
              if args.robot == "physics" else {})
        self.recorder = self.optimizer = self.twin = self.dashboard = None
        self.nodes = []
        if args.dashboard is not None:    # first: a port in use fails before anything starts
            from ..nodes.energy_dashboard import EnergyDashboard
            foxglove = -1 if args.foxglove is None else args.foxglove
            self.dashboard = EnergyDashboard(parameter_overrides=[
                *kw.get("parameter_overrides", []), Parameter("port", value=args.dashboard),
                Parameter("foxglove_port", value=foxglove)])
            self.nodes.append(self.dashboard)
        self.monitor = EnergyMonitor(config=config, **kw)
        self.nodes += [self.monitor, TrajectoryPublisher(config=config, **kw)]
        if args.robot == "physics":
            self.twin = TwinProcess(domain, out / "scalf_physics_sim.log", args.real_time_factor,
                                    [pathlib.Path(c).resolve() for c in args.config or ()],
                                    free_base=args.free_base)
        else:
            self.nodes.append(ScalfSim(config=config))
        if not args.no_record:
            from ..nodes.bag_recorder import BagRecorder
            self.recorder = BagRecorder(out=str(bag_dir), **kw)
            self.nodes.append(self.recorder)
        if args.optimize:
            from ..nodes.energy_optimizer import EnergyOptimizer
            self.optimizer = EnergyOptimizer(config=config, **kw)
            self.nodes.append(self.optimizer)
        self.viewer = rclpy.create_node("scalf_demo_viewer", **kw)   # on the robot's clock
        self.nodes.append(self.viewer)

    def __enter__(self) -> "DemoNodes":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Stop the twin, finish the bag, destroy the nodes (once)."""
        import rclpy
        if self.twin is not None:
            failed = self.twin.stop()
            if failed:
                print(f"scalf_physics_sim ended early: {failed}")
        if self.recorder is not None:
            self.recorder.close()
        for node in self.nodes:
            node.destroy_node()
        self.nodes = []
        rclpy.try_shutdown()

    def recorded_samples(self) -> Optional[int]:
        """Cylinder samples in the bag (None: no recorder)."""
        if self.recorder is None:
            return None
        return sum(n for t, n in self.recorder.writer.counts.items()
                   if t.endswith("/" + topics.CYLINDER_STATES))


class Viewer:
    """What the demo prints and plots: the latest estimate and gait, a trace of the estimates,
    and a row per second of the robot's clock."""

    def __init__(self, node) -> None:
        from scalf_energy_msgs.msg import EnergyEstimate, GaitParameters
        from ..nodes.qos import qos_for
        self.latest: dict = {}
        self.history: list = []
        self.trace: list = []
        node.create_subscription(EnergyEstimate, topics.ENERGY, self._on_energy,
                                 qos_for(topics.ENERGY))
        node.create_subscription(GaitParameters, topics.GAIT_PARAMETERS,
                                 lambda m: self.latest.__setitem__("gait", m),
                                 qos_for(topics.GAIT_PARAMETERS))

    def _on_energy(self, m) -> None:
        self.latest["energy"] = m
        self.trace.append((m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec, m.total_power,
                           list(m.leg_total_power), m.energy_cost if m.cycles_completed else None,
                           m.predicted_energy_cost,
                           m.supply_energy_cost if m.cycles_completed else None,
                           m.predicted_supply_energy_cost))

    @staticmethod
    def header(simulated: bool) -> None:
        print("t: the robot's clock, s (" + ("the twin's simulation time" if simulated
                                               else "the wall clock") + "); power and pump: "
              "the mean over the row's second; E_cost: over the last whole cycles", flush=True)
        print(f"{'t (s)':>6} | {'gait S/T/H/H0/beta':<26} | {'power W':>8} | {'energy J':>9} | "
              f"{'E_cost J/m':>10} | {'predicted':>9} | {'pump kW':>7} | {'pump J/m':>8} | "
              f"{'hydr. eff.':>10}", flush=True)

    def row(self, t: float) -> None:
        row = _line(t, self.latest)
        if row:
            self.history.append(row)


def _domain(args) -> int:
    """--domain-id, else $ROS_DOMAIN_ID, else a free domain of three near a random start."""
    if args.domain_id is not None:
        return args.domain_id
    if os.environ.get("ROS_DOMAIN_ID"):
        return int(os.environ["ROS_DOMAIN_ID"])
    start = random.Random(os.getpid()).randrange(100, 200)
    return free_domain([start, start + 1, start + 2])


def _watch(executor, clock, stop, robot: DemoNodes, viewer: Viewer, duration: float) -> None:
    """Spin until the robot's clock reaches ``duration`` (or a signal, the twin's end, a
    stalled clock), a row each second of it."""
    next_print = 1.0
    while clock() < duration and not stop.stopped:
        executor.spin_once(timeout_sec=0.01)
        if robot.twin is not None and robot.twin.exited():
            break
        if clock.stalled():
            print(f"the robot's clock stood still for {STALL_S:g} s of wall time: ending "
                  "the demo", flush=True)
            break
        if clock() >= next_print:
            next_print += 1.0
            viewer.row(clock())


def run(args) -> int:
    """Run the demo; returns 0 when energy was measured (and the offline analysis of its bag
    ran, or the run was stopped by a signal before the recorder wrote a cylinder sample), 1
    when no cylinder sample arrived, 2 when the bag could not be analysed. Closeness to
    the model is reported (measured/model), not a condition: the model is what is checked."""
    if args.free_base and args.robot != "physics":
        return fail("--free-base is the physics twin's: the kinematic robot replays the model "
                    "and has no base to balance")
    if args.foxglove is not None and args.dashboard is None:
        return fail("--foxglove serves beside the dashboard: give --dashboard PORT too")
    from ..nodes.process import ensure_ament_prefix
    ensure_ament_prefix()
    from .. import loopback
    loopback.apply()                     # DDS on 127.0.0.1 only (config/fastdds_loopback.xml)
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.signals import SignalHandlerOptions
    from ..nodes.process import StopSignals, settle_gc

    import tempfile
    if args.out:
        out = output_directory(args.out, args.overwrite, remove=remove_previous_output)
    else:
        out = pathlib.Path(tempfile.mkdtemp(prefix="scalf_demo_"))
    args.out = str(out)
    bag_dir = out / time.strftime("bag_%Y%m%d_%H%M%S")
    domain = _domain(args)
    robot_name = ("physics twin (MuJoCo, scalf_physics_sim)" if args.robot == "physics"
                  else "kinematic replay of the model (scalf_sim)")
    print(f"scalf-energy demo: SCalf as a {robot_name} on ROS domain {domain} (loopback only), "
          f"{args.duration:g} s")
    t0 = time.monotonic()
    with StopSignals() as stop:          # SIGINT/SIGTERM end the run; the summary follows
        rclpy.init(domain_id=domain, signal_handler_options=SignalHandlerOptions.NO)
        robot = None
        try:
            robot = DemoNodes(args, domain, out, bag_dir)
            if robot.dashboard is not None:
                print(f"the energy dashboard: open {robot.dashboard.url} in a browser "
                      "(read-only; it ends with the demo)", flush=True)
                if robot.dashboard.foxglove_url:
                    print(f"Foxglove: open {robot.dashboard.foxglove_url} in the Foxglove app "
                          "(Foxglove WebSocket)", flush=True)
            viewer = Viewer(robot.viewer)
            executor = EventsExecutor()  # dispatches every queued message: 1 kHz on a busy machine
            for node in robot.nodes:
                executor.add_node(node)
            settle_gc()
            t0 = time.monotonic()
            clock = RobotTime(robot.viewer, simulated=robot.twin is not None,
                              walking=lambda: robot.monitor.core.path.samples_used > 0)
            Viewer.header(robot.twin is not None)
            _watch(executor, clock, stop, robot, viewer, args.duration)
        finally:
            summary = robot.monitor.core.snapshot() if robot is not None else {}
            seeker = robot.optimizer.loop.seeker if robot and robot.optimizer else None
            recorded = robot.recorded_samples() if robot is not None else None
            if robot is not None:
                robot.close()
            else:
                rclpy.try_shutdown()
    if stop.stopped:
        print(f"stopped by signal {stop.signal} after {time.monotonic() - t0:.1f} s")
    status = _summary(summary, viewer.history, viewer.trace, args)
    if args.optimize:
        _search_summary(seeker)
    if status == 0 and recorded == 0 and stop.stopped:
        # stopped before the recorder had subscribed (it finds topics by discovery, up to a
        # second or two after the monitor on a busy machine): nothing to analyse, not a fault
        print("\nno offline analysis: stopped before the recorder wrote a cylinder sample "
              f"(the bag {bag_dir} has the other topics)")
    elif status == 0 and not args.no_record and bag_dir.exists():
        status = _offline(bag_dir, out, args)
    if status == 0 and stop.stopped and stop.signal == signal.SIGINT:
        # Ctrl-C before --duration: what finished is reported and written, and the status
        # says it was interrupted, as every command's (SIGTERM, a supervisor's stop: 0)
        print(f"scalf-energy: note: interrupted before the robot's {args.duration:g} s: what "
              "finished is reported above", file=sys.stderr)
        return 130
    return status


STALL_S = 60.0     # wall seconds without the robot's clock moving that end the demo


class RobotTime:
    """Seconds of the robot's time since the demo began: the twin's simulation clock (/clock;
    on a slow machine it runs slower than the wall, and ``--duration`` counts its seconds, so
    a run walks as far on any machine), or for the in-process robot the wall clock since the
    monitor's first sample (``walking()``: a slow start-up does not eat the walk)."""

    def __init__(self, node, simulated: bool, walking=lambda: True) -> None:
        self.node, self.simulated, self.walking = node, simulated, walking
        self.t0 = time.monotonic()
        self.start: "float | None" = None        # the first /clock time seen
        self.last, self.moved = 0.0, self.t0
        self.walk_start: "float | None" = None    # the in-process robot's first sample, wall

    def __call__(self) -> float:
        if not self.simulated:
            if self.walk_start is None:
                if not self.walking():
                    return 0.0
                self.walk_start = time.monotonic()
            return time.monotonic() - self.walk_start
        now = self.node.get_clock().now().nanoseconds * 1e-9
        if now <= 0.0:                           # no /clock yet
            return 0.0
        if self.start is None:
            self.start = now
        elapsed = now - self.start
        if elapsed > self.last:
            self.last, self.moved = elapsed, time.monotonic()
        return elapsed

    def stalled(self) -> bool:
        """No progress of the robot's clock for STALL_S of wall time (start-up included)."""
        if not self.simulated:
            return self.walk_start is None and time.monotonic() - self.t0 > STALL_S
        return time.monotonic() - self.moved > STALL_S


def _search_summary(seeker) -> None:
    """What energy_optimizer found in the run."""
    if seeker is None or seeker.evaluations == 0:
        print("energy_optimizer: no gait measured yet (a trial takes ~6 s: give a longer "
              "--duration)")
        return
    best = seeker.best
    line = f"energy_optimizer: {seeker.evaluations} of {seeker.budget} gaits measured"
    if best is None:
        print(line + ", none counted")
        return
    g = best.gait
    print(f"{line}; best {best.evaluation.energy_cost:.1f} J/m at "
          f"{best.evaluation.velocity:.3f} m/s (trial {best.number}, {best.source}): "
          f"S={g.step_length:.3f} T={g.gait_cycle:.3f} H={g.step_height:.3f} "
          f"H0={g.standing_height:.3f} beta={g.duty_cycle:.3f}")


def _offline(bag_dir: pathlib.Path, out: pathlib.Path, args) -> int:
    """Analyse the recorded bag with the offline tool and compare with the live monitor."""
    import argparse
    from . import analyze
    print(f"\noffline analysis of the recorded bag {bag_dir}")
    ns = argparse.Namespace(bags=[str(bag_dir)], start=None, end=None, topic=None,
                            out=str(out / "report"), overwrite=False, json=False, csv=False,
                            config=args.config)
    status, results = analyze.analyze_and_report(ns)
    res = results[0] if results else None
    m = res.monitor if res is not None else {}
    base = m.get("base") or {}
    if m.get("offline_energy") is not None and base.get("offline_energy") is not None:
        # the recorder subscribes up to a discovery period after the monitor: compare the
        # energy both integrated between the monitor's first estimate inside the bag and its last
        live = m["energy"] - base["energy"]
        offline = m["offline_energy"] - base["offline_energy"]
        if m["stamp"] > base["stamp"] and live > 0:
            print(f"  live monitor vs offline, the same samples ({m['stamp'] - base['stamp']:.1f} "
                  f"s between two of its estimates): energy {live:.2f} J vs {offline:.2f} J "
                  f"({100 * (offline / live - 1):+.3f} %)")
            s = res.summary
            if s.get("supply_energy_j") is not None:
                print(f"  offline at the pump ({s['supply_mode']}): "
                      f"{maybe(s['supply_energy_cost_j_per_m'], '{:.0f}')} J/m over "
                      f"{s['whole_cycles']} whole cycles, hydraulic efficiency "
                      f"{100 * s['hydraulic_efficiency']:.1f} %, valve throttling "
                      f"{100 * s['valve_loss_j'] / s['supply_energy_j']:.0f} % of the supply")
        else:
            print("  live monitor vs offline: the bag is too short to compare the same samples")
    elif m:                               # estimates, but none far enough into the bag
        print("  live monitor vs offline: the bag is too short to compare the same samples")
    return status


def _line(elapsed: float, latest: dict):
    m = latest.get("energy")
    g = latest.get("gait")
    if m is None or g is None:
        print(f"{elapsed:6.1f} | waiting for scalf/energy ...", flush=True)
        return None
    gait = (f"{g.step_length:g}/{g.gait_cycle:g}/{g.step_height:g}/{g.standing_height:g}/"
            f"{g.duty_cycle:g}")
    cost = m.energy_cost if m.cycles_completed else float("nan")
    prev = latest.get("printed")
    span = elapsed - prev[0] if prev else 0.0
    power = (m.energy - prev[1]) / span if span > 0 else m.mean_power
    pump = ((m.supply_energy - prev[2]) / span if span > 0
            else (m.supply_energy / elapsed if elapsed > 0 else m.supply_power))
    latest["printed"] = (elapsed, m.energy, m.supply_energy)
    supply_cost = m.supply_energy_cost if m.cycles_completed else float("nan")
    print(f"{elapsed:6.1f} | {gait:<26} | {power:8.1f} | {m.energy:9.1f} | "
          f"{maybe(cost):>10} | {maybe(m.predicted_energy_cost):>9} | "
          f"{pump / 1e3:7.2f} | {maybe(supply_cost, '{:.0f}'):>8} | "
          f"{100 * m.hydraulic_efficiency:9.1f}%", flush=True)
    return {"t": elapsed, "total_power": m.total_power, "power_last_second": power, "energy": m.energy,
            "energy_cost": m.energy_cost, "predicted_energy_cost": m.predicted_energy_cost,
            "mean_power": m.mean_power, "supply_power": m.supply_power,
            "supply_power_last_second": pump,
            "supply_energy": m.supply_energy, "supply_energy_cost": m.supply_energy_cost,
            "hydraulic_efficiency": m.hydraulic_efficiency}


def _summary(snap: dict, history: list, trace: list, args) -> int:
    if not snap or snap.get("samples_used", 0) == 0:
        print("no cylinder samples were received: nothing measured")
        return 1
    print("\nsummary")
    print(f"  samples used / rejected / gaps: {snap['samples_used']} / "
          f"{snap['samples_rejected']} / {snap['gaps']}")
    print(f"  energy {snap['energy']:.1f} J over {snap['distance']:.2f} m "
          f"({snap['distance_source']}), mean power {snap['mean_power']:.1f} W")
    print(f"  whole cycles: {snap['cycles_completed']}; last cycle: stance "
          f"{snap['cycle_stance_energy']:.1f} J, swing {snap['cycle_swing_energy']:.1f} J, total "
          f"{snap['cycle_total_energy']:.1f} J")
    print(f"  energy cost {snap['energy_cost']:.1f} J/m (last whole cycles), "
          f"{snap['energy_cost_since_start']:.1f} J/m since start; model "
          f"{snap['predicted_energy_cost']:.1f} J/m; measured/model "
          f"{snap['energy_cost_ratio']:.3f}; cost of transport {snap['cost_of_transport']:.3f}")
    print("  (last whole cycles: the energy of the monitor's last whole gait cycles "
          "(cost_window_cycles, 4) over their odometry distance; since start: every sample, the start-up and the cycle under way included, "
          "over the distance since start; the offline figure below: every whole cycle in the "
          "bag, which starts a moment after the monitor)")
    print(f"  at the pump ({snap['supply_mode']}): supply {snap['supply_energy'] / 1e3:.1f} kJ, "
          f"of which valve throttling {snap['valve_loss_energy'] / 1e3:.1f} kJ and leakage "
          f"{snap['leakage_energy'] / 1e3:.1f} kJ; shaft {snap['shaft_energy'] / 1e3:.1f} kJ; "
          f"hydraulic efficiency {100 * snap['hydraulic_efficiency']:.1f} %")
    print(f"  supply energy cost {snap['supply_energy_cost']:.0f} J/m (last whole cycles); "
          f"model {snap['predicted_supply_energy_cost']:.0f} J/m; measured/model "
          f"{snap['supply_energy_cost_ratio']:.3f}; {snap['samples_beyond_supply']} sample(s) "
          "with a force beyond supply")
    if args.out:
        out = pathlib.Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "demo_summary.json").write_text(json.dumps(
            {"summary": snap, "history": history}, indent=2))
        if trace:
            from ..plots.live import plot_demo_trace
            plot_demo_trace(trace, out / "demo_power.png",
                            snap["leg_name"])
        print(f"  wrote {out / 'demo_summary.json'}" + (f" and {out / 'demo_power.png'}"
                                                       if trace else ""))
    return 0
