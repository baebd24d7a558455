"""``scalf-energy analyze``: energy estimates from recorded rosbag2 bags (MCAP, sqlite3)."""
from __future__ import annotations

import pathlib
import sys

from .common import (BAGS_HELP, add_config_option, add_out_option, fail, finite, integer,
                     output_directory)
from .progress import terminal_bar

OWN = ("report.json", "summary.csv", "cycles.csv", "report.md", "fleet.parquet", "*_leg.png",
       "*_cycles.png", "*_energy_flow.png", "fleet_*.png")   # what --overwrite replaces


def register(sub) -> None:
    """Add the sub-command."""
    p = sub.add_parser("analyze", help="energy, power and energy cost from rosbag2 bags",
                       description="Analyse bags with the live monitor's model code; several "
                                   "bags give one comparison table.")
    p.add_argument("bags", nargs="+", metavar="BAG",
                   help=BAGS_HELP)
    p.add_argument("--start", type=finite, default=None, metavar="T",
                   help="analyse from T seconds after the bag's first sample (a window that "
                        "misses the bag's samples is one error line with the bag's span)")
    p.add_argument("--end", type=finite, default=None, metavar="T",
                   help="analyse up to T seconds after the bag's first sample")
    p.add_argument("--topic", default=None, metavar="NAME",
                   help="the sensor topic: a CylinderState topic, or a sensor_msgs/JointState "
                        "one with velocity and effort (an electric robot); default: the bag's "
                        "one CylinderState topic, else its measured JointState topic")
    add_out_option(p, "write report.json, summary.csv, cycles.csv, report.md, fleet.parquet and "
                      "the PNG plots there")
    p.add_argument("--json", action="store_true", help="print the JSON report")
    p.add_argument("--csv", action="store_true", help="print the comparison table as CSV")
    add_config_option(p)
    fleet = p.add_argument_group("fleet (many bags)")
    where = fleet.add_mutually_exclusive_group()
    where.add_argument("--workers", type=integer(1, 512), default=None, metavar="N",
                       help="analyse the bags on a local Dask cluster of N worker processes "
                            "(127.0.0.1)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="analyse on an existing Dask cluster (tcp://host:8786); the bag "
                            "paths must be readable by its workers, and --out writable")
    fleet.add_argument("--group-by", default="robot,date", metavar="KEYS",
                       help="the fleet report's tables: robot, date, gait (default robot,date)")
    fleet.add_argument("--path-pattern", default=None, metavar="PATTERN",
                       help="robot and date from the bags' paths, e.g. '{robot}/{date}/*' "
                            "(default: the topic's namespace and the first sample's UTC day)")
    p.set_defaults(func=run)


def _progress_bar(name: str):
    bar = terminal_bar(total=None, unit="B", unit_scale=True, desc=name)

    def update(done, total):
        if bar.total != total:
            bar.total = total
        bar.n = done
        bar.refresh() if bar.n % 4 == 0 else None

    return update, bar.close


def run(args) -> int:
    """Analyse every bag. Exit 0 when every analysis ran (notes - rejected samples, reordered
    messages, topics of unknown types - are listed, not failures); 2 when a bag or a part of
    one could not be read, or nothing was analysed (after reporting what was readable)."""
    return analyze_and_report(args)[0]


def analyze_and_report(args):
    """Analyse, print and write the reports; returns ``(status, results)``."""
    from ..fleet.inputs import InputError, expand
    from ..fleet.table import GROUP_KEYS, PathPattern
    from ..fleet.task import Window
    from ..model.description.config import load_params, robot_from_params
    robot = robot_from_params(load_params(args.config))
    group_by = [k.strip() for k in (getattr(args, "group_by", None) or "robot,date").split(",")
                if k.strip()]
    if not group_by or set(group_by) - set(GROUP_KEYS):
        return fail(f"--group-by {args.group_by}: keys are {', '.join(GROUP_KEYS)}"), []
    try:
        pattern = PathPattern(args.path_pattern) if getattr(args, "path_pattern", None) else None
        inputs = expand(args.bags)
    except InputError as exc:
        return fail(str(exc)), []
    for note in inputs.notes:
        print(f"scalf-energy: note: {note}", file=sys.stderr)
    out = None
    if args.out:
        out = output_directory(args.out, args.overwrite, OWN)  # before the tasks: they draw
    window = Window(args.topic, args.start, args.end)
    if window.problem():
        return fail(window.problem()), []
    outcomes = _run_tasks(args, inputs.bags, robot, window, str(out) if out else None)
    if outcomes is None:
        return 2, []
    results, status, figures, errors = [], 0, {}, []
    for o in outcomes:                  # in the order given, whatever ran them
        for kind, text in o.lines:
            if kind == "error":
                errors.append(text)     # printed last: on exit 2 the error is the last line
            else:
                print(f"scalf-energy: note: {text}", file=sys.stderr)
        status = 2 if o.failed else status
        if o.result is not None:
            results.append(o.result)
            figures[o.result.path] = o.figures
    if results:
        _report(args, results, outcomes, figures, out, pattern, group_by, robot.joint_names)
    for text in errors:
        fail(text)
    stopped = getattr(args, "interrupted", None)
    if stopped is not None:
        done, total, at = stopped
        print(f"scalf-energy: interrupted during {at}: {done} of {total} bag(s) finished"
              + (", reported above" + (f" and in {out}" if out is not None else "")
                 if results else ", nothing to report"), file=sys.stderr)
        return 130, results
    return (status if results else 2), results


def _report(args, results, outcomes, figures, out, pattern, group_by, joints=()) -> None:
    """Print the bags' results and write the report files."""
    from ..analysis import report
    if args.json:
        print(report.to_json(results))
    elif args.csv:
        sys.stdout.write(report.summary_csv(results))
    else:
        for r in results:
            _print(r)
    if out is not None:
        from ..fleet import report as fleet_report
        from ..fleet.table import fleet_rows, write_parquet
        rows = fleet_rows(outcomes, pattern, joints)
        write_parquet(rows, out / "fleet.parquet", joints)
        fleet_figures = fleet_report.plot_fleet(rows, out)
        (out / "report.json").write_text(report.to_json(results))
        (out / "summary.csv").write_text(report.summary_csv(results))
        (out / "cycles.csv").write_text(report.cycles_csv(results))
        fleet = fleet_report.markdown(rows, group_by, fleet_figures) if len(rows) > 1 else []
        (out / "report.md").write_text(report.markdown(results, figures) + "\n".join(fleet)
                                       + "\n")
        if not (args.json or args.csv):
            n = sum(len(f) for f in figures.values()) + len(fleet_figures)
            print(f"wrote {out}/report.md, report.json, summary.csv, cycles.csv, fleet.parquet "
                  f"and {n} figures")


def _run_tasks(args, bags, robot, window, figures_to):
    """Every bag's outcome, in order: in this process, or on Dask with --workers/--scheduler
    (None when the cluster could not be used: its error line is printed)."""
    from ..fleet.task import analyze_one, figure_stems
    stems = figure_stems(bags)
    if getattr(args, "workers", None) or getattr(args, "scheduler", None):
        from ..fleet.cluster import ClusterError, run_on_dask
        update, close = _fleet_bar(len(bags))
        try:
            return run_on_dask(bags, robot, window, workers=args.workers,
                               scheduler=args.scheduler, figures_to=figures_to, stems=stems,
                               progress=update)
        except ClusterError as exc:
            fail(str(exc))
            return None
        finally:
            close()
    outcomes = []
    for bag, stem in zip(bags, stems):
        update, close = _progress_bar(pathlib.Path(bag.name).name)
        try:
            outcomes.append(analyze_one(bag, robot, window, figures_to=figures_to, stem=stem,
                                        progress=update))
        except KeyboardInterrupt:        # Ctrl-C: report the bags that finished
            args.interrupted = (len(outcomes), len(bags), bag.name)
            break
        finally:
            close()
    return outcomes


def _fleet_bar(total: int):
    """Bags done / total and messages per second across the cluster."""
    import time
    bar = terminal_bar(total=total, unit="bag", desc="fleet")
    t0 = time.monotonic()

    def update(done, _total, messages):
        rate = messages / max(time.monotonic() - t0, 1e-9)
        bar.set_postfix_str(f"{rate:,.0f} msg/s", refresh=False)
        bar.update(done - bar.n)

    return update, bar.close


def _print(r) -> None:
    from ..analysis.report import _f, silent_note
    s, p = r.summary, r.prediction
    print(f"{r.path} ({r.storage}, topic {r.topic}):")
    print(f"  samples {s['samples_used']} used, {s['samples_rejected']} rejected, "
          f"{s['gaps']} gaps, {_f(s['integrated_time_s'])} s integrated")
    if s.get("silent_actuator_names"):
        print(f"  note: {silent_note(s)}")
    print(f"  energy {_f(s['energy_j'], '{:.1f}')} J (stance {_f(s['stance_energy_j'], '{:.1f}')}, "
          f"swing {_f(s['swing_energy_j'], '{:.1f}')}), mean power {_f(s['mean_power_w'], '{:.1f}')} W")
    print(f"  distance {_f(s['distance_m'])} m ({s['distance_source']}), {s['whole_cycles']} "
          f"whole cycles, energy cost {_f(s['energy_cost_j_per_m'])} J/m over all of them, "
          f"cost of transport {_f(s['cost_of_transport'], '{:.3f}')}")
    if s.get("supply_energy_j") is not None:
        print(f"  at the pump ({s['supply_mode']}): supply {_f(s['supply_energy_j'], '{:.0f}')} J, "
              f"energy cost {_f(s['supply_energy_cost_j_per_m'], '{:.0f}')} J/m, hydraulic "
              f"efficiency {_f(100 * s['hydraulic_efficiency'], '{:.1f}')} %")
    if p:
        print(f"  model ({p['support_model']}): {_f(p['energy_cost_j_per_m'])} J/m; "
              f"measured/model {_f(p.get('measured_over_predicted'), '{:.3f}')}")
    if len(r.gaits) > 1:
        print(f"  {len(r.gaits)} gaits in the bag (whole cycles by the gait in force):")
        shown = r.gaits if len(r.gaits) <= 12 else r.gaits[:6] + r.gaits[-6:]
        for g in shown:
            print(f"    S={g['step_length']:.3f} T={g['gait_cycle']:.3f} H={g['step_height']:.3f} "
                  f"H0={g['standing_height']:.3f} beta={g['duty_cycle']:.3f}: "
                  f"{g['whole_cycles']} cycles, {_f(g['energy_cost_j_per_m'])} J/m at "
                  f"{_f(g['velocity_m_s'], '{:.3f}')} m/s, steady "
                  f"{_f(g['steady_energy_cost_j_per_m'])} J/m over {g['steady_cycles']} "
                  f"(model {_f(g['predicted_energy_cost_j_per_m'])})")
    if r.monitor:
        print(f"  live monitor (last of {r.monitor['count']} estimates): energy "
              f"{_f(r.monitor['energy'], '{:.1f}')} J since the monitor started (which may be "
              f"before the recording), energy cost {_f(r.monitor['energy_cost'])} J/m over its "
              "last whole cycles")
