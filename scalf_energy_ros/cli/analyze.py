"""``scalf-energy analyze``: energy estimates from recorded rosbag2 bags (MCAP, sqlite3)."""
from __future__ import annotations

import pathlib
import sys

from .common import add_config_option, fail, finite


def register(sub) -> None:
    """Add the sub-command."""
    p = sub.add_parser("analyze", help="energy, power and energy cost from rosbag2 bags",
                       description="Analyse bags with the live monitor's model code; several "
                                   "bags give one comparison table.")
    p.add_argument("bags", nargs="+", metavar="BAG", help="bag directory, .mcap or .db3 file")
    p.add_argument("--start", type=finite, default=None, metavar="T",
                   help="seconds after the first cylinder sample")
    p.add_argument("--end", type=finite, default=None, metavar="T",
                   help="seconds after the first cylinder sample")
    p.add_argument("--topic", default=None, metavar="NAME", help="the CylinderState topic")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="write report.json, summary.csv, cycles.csv, report.md and PNG plots")
    p.add_argument("--json", action="store_true", help="print the JSON report")
    p.add_argument("--csv", action="store_true", help="print the comparison table as CSV")
    add_config_option(p)
    p.set_defaults(func=run)


def _progress_bar(name: str):
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is a dependency
        return None, lambda: None
    bar = tqdm(total=None, unit="B", unit_scale=True, desc=name, disable=None, leave=False,
               file=sys.stderr)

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
    from ..bag.analysis import analyze_bag
    from ..bag.errors import BagError
    from ..bag import report
    from ..model.config import load_params, robot_from_params
    from ..model.errors import ModelError
    robot = robot_from_params(load_params(args.config))
    results, status = [], 0
    for bag in args.bags:
        update, close = _progress_bar(pathlib.Path(bag).name)
        try:
            res = analyze_bag(bag, robot, topic=args.topic, start=args.start, end=args.end,
                              progress=update)
        except BagError as exc:
            fail(str(exc))
            status = 2
            continue
        except (ModelError, ValueError) as exc:
            fail(f"{bag}: {exc}")
            status = 2
            continue
        finally:
            close()
        for problem in res.problems:
            if problem.fatal:
                fail(str(problem))
            else:
                print(f"scalf-energy: note: {problem}", file=sys.stderr)
        if not res.complete:
            status = 2
        if not res.analysed:
            if res.complete:
                fail(f"{bag}: no sample could be analysed ({res.summary['samples_rejected']} "
                     "rejected)")
            status = 2
            continue                    # no all-zero report
        results.append(res)
    if not results:
        return 2, results
    if args.json:
        print(report.to_json(results))
    elif args.csv:
        sys.stdout.write(report.summary_csv(results))
    else:
        for r in results:
            _print(r)
    if args.out:
        from ..plots.bag import plot_bag
        out = pathlib.Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        figures = {}
        for i, r in enumerate(results):
            stem = pathlib.Path(r.path).name or f"bag{i}"
            figures[r.path] = plot_bag(r, robot, out, stem)
        (out / "report.json").write_text(report.to_json(results))
        (out / "summary.csv").write_text(report.summary_csv(results))
        (out / "cycles.csv").write_text(report.cycles_csv(results))
        (out / "report.md").write_text(report.markdown(results, figures))
        if not (args.json or args.csv):
            print(f"wrote {out}/report.md, report.json, summary.csv, cycles.csv and "
                  f"{sum(len(f) for f in figures.values())} figures")
    return status, results


def _print(r) -> None:
    from ..bag.report import _f
    s, p = r.summary, r.prediction
    print(f"{r.path} ({r.storage}, topic {r.topic}):")
    print(f"  samples {s['samples_used']} used, {s['samples_rejected']} rejected, "
          f"{s['gaps']} gaps, {_f(s['integrated_time_s'])} s integrated")
    print(f"  energy {_f(s['energy_j'], '{:.1f}')} J (stance {_f(s['stance_energy_j'], '{:.1f}')}, "
          f"swing {_f(s['swing_energy_j'], '{:.1f}')}), mean power {_f(s['mean_power_w'], '{:.1f}')} W")
    print(f"  distance {_f(s['distance_m'])} m ({s['distance_source']}), {s['whole_cycles']} "
          f"whole cycles, energy cost {_f(s['energy_cost_j_per_m'])} J/m, cost of transport "
          f"{_f(s['cost_of_transport'], '{:.3f}')}")
    if p:
        print(f"  model ({p['support_model']}): {_f(p['energy_cost_j_per_m'])} J/m; "
              f"measured/model {_f(p.get('measured_over_predicted'), '{:.3f}')}")
    if r.monitor:
        print(f"  live monitor (last of {r.monitor['count']} estimates): energy "
              f"{_f(r.monitor['energy'], '{:.1f}')} J, energy cost {_f(r.monitor['energy_cost'])} J/m")
