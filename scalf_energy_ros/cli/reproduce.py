"""``scalf-energy reproduce``: the paper's tables, ours beside them, with a report."""
from __future__ import annotations

import pathlib

from ..studies.paper_data import FIGURE_SWEEPS
from ..studies.reproduce import reproduce, table_error_summary
from .common import add_config_option, add_out_option, dump_json, load, output_directory

OWN = ("report.md", "table_*.png", "fig*.png")   # what --overwrite replaces


def register(sub) -> None:
    """Add the sub-command."""
    p = sub.add_parser("reproduce", help="Tables 5-8, beta = 0.4 and Sec. 5.1 vs the paper",
                       description="Reproduce the paper's published numbers.")
    add_config_option(p)
    p.add_argument("--json", action="store_true", help="print a JSON list of rows")
    add_out_option(p, "write report.md, a PNG per table (table_5.png ... table_8.png) and the "
                      "study figures (Figs. 8 and 13-17 as fig*.png)")
    p.set_defaults(func=run)


def _table(rows) -> str:
    lines = [f"| {'table':<42} | {'parameter':<22} | {'value':>6} | {'paper':>9} | {'ours':>9} "
             f"| {'error %':>8} | trend |",
             "|" + "|".join("-" * w for w in (44, 24, 8, 11, 11, 10, 7)) + "|"]
    for r in rows:
        trend = "" if r.trend_ok is None else ("ok" if r.trend_ok else "WRONG")
        lines.append(f"| {r.table:<42} | {r.parameter:<22} | {r.value:>6g} | {r.paper:>9.2f} | "
                     f"{r.ours:>9.2f} | {r.error_pct:>+8.2f} | {trend:<5} |")
    return "\n".join(lines)




def render_study_figures(robot, gait, out: pathlib.Path) -> dict:
    """Fig. 8 (foot trajectory) and Figs. 13-17 (energy split and E_cost per parameter),
    and Fig. 17 again with the physical support model."""
    import numpy as np

    from ..plots.studies import plot_foot_trajectory, plot_sweep_1d
    from ..studies.sweep import sweep
    written = {}
    path = out / "fig08_foot_trajectory.png"
    plot_foot_trajectory(robot, gait.replace(standing_height=0.5, duty_cycle=0.3), path)
    written["Fig. 8: foot trajectory (S=0.25, T=0.5, H=0.08, H0=0.5, beta=0.3)"] = path
    for fig, name, values in FIGURE_SWEEPS:
        res = sweep(robot, gait, {name: np.array(values)}, "paper", samples_per_cycle=2000)
        path = out / f"fig{fig.split()[-1]}_{name}.png"
        plot_sweep_1d(res, path, f"{fig} analogue: energy with {name} (paper support model)")
        written[f"{fig}: {name}"] = path
    res = sweep(robot, gait, {"duty_cycle": np.array(FIGURE_SWEEPS[-1][2])}, "physical",
                samples_per_cycle=2000)
    path = out / "fig17_duty_cycle_physical.png"
    plot_sweep_1d(res, path, "Fig. 17 with the physical support model")
    written["Fig. 17 with the physical support model"] = path
    return written


def run(args) -> int:
    """Compute, print, and optionally write the report."""
    robot, gait, _ = load(args)
    out = output_directory(args.out, args.overwrite, OWN) if args.out else None  # path first
    rows = reproduce(robot, gait)
    summary = table_error_summary(rows)
    if args.json:
        dump_json([r.as_dict() for r in rows])
    else:
        print(_table(rows))
        print(f"\nTables 5-8: mean |error| {summary['mean_abs_error_pct']:.2f} %, "
              f"max |error| {summary['max_abs_error_pct']:.2f} % over {summary['n']} values")
        verdicts = {}
        for r in rows:
            if r.trend_ok is not None:
                verdicts[r.table] = f"{r.table} {r.trend}: {'ok' if r.trend_ok else 'WRONG'}"
        print("Trends of Sec. 5.2: " + "; ".join(verdicts.values()))
    if args.out:
        from ..plots.reproduce import plot_tables
        figures = plot_tables(rows, out)
        report = out / "report.md"
        with report.open("w") as f:
            f.write("# Reproduction of Yang et al. (2019), Sec. 5\n\n")
            f.write("Support model `paper` (two-leg RF+LH support, distance 2S per cycle, robot = "
                    "4 x RF), corrected equations (docs/errata.md).\n\n")
            f.write(_table(rows) + "\n\n")
            f.write(f"Tables 5-8: mean |error| {summary['mean_abs_error_pct']:.2f} %, max "
                    f"{summary['max_abs_error_pct']:.2f} %.\n\n")
            for table, path in figures.items():
                f.write(f"## {table}\n\n![{table}]({path.name})\n\n")
            studies = render_study_figures(robot, gait, out)
            f.write("## Study figures (analogues of Figs. 8 and 13-17)\n\n")
            for title, path in studies.items():
                f.write(f"### {title}\n\n![{title}]({path.name})\n\n")
            figures.update(studies)
        if not args.json:
            print(f"wrote {report} and {len(figures)} figures")
    return 0
