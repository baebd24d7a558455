"""``scalf-energy calibrate``: the parameters a robot's own bags identify, fitted and written as a
config every command and node takes (docs/calibration.md)."""
from __future__ import annotations

import pathlib
import sys

from .. import topics
from ..analysis.steady import SETTLE_CYCLES

from .common import (BAGS_HELP, add_config_option, add_out_option, check_output_directory,
                     config_names, dump_json, fail, integer, output_directory, sigint_deferred)


def register(sub) -> None:
    """Add the sub-command."""
    p = sub.add_parser(
        "calibrate", help="fit the robot's parameters to its own bags; write a config",
        description="Fit what a robot's bags identify (the trunk's mass with its payload, from "
                    "the feet's forces that the measured torques give; where the bags have "
                    "scalf/hydraulic_state, the seals' friction and the valves' leakage) and "
                    "check the model "
                    "against every whole cycle before and after. Writes calibrated.yaml (a "
                    "complete config: --config / --params-file), calibration.json, report.md "
                    "and two figures.")
    p.add_argument("bags", nargs="+", metavar="BAG",
                   help=BAGS_HELP + "; all of one robot")
    add_config_option(p)
    add_out_option(p, "write calibrated.yaml, calibration.json, report.md, "
                      "calibration_fit.png and calibration_mass.png there", required=True)
    p.add_argument("--skip-cycles", type=integer(0, 1000), default=SETTLE_CYCLES, metavar="N",
                   help="leave out each bag's first N whole cycles, the start-up and any start "
                        f"ramp (default {SETTLE_CYCLES}: the steady walk's rule, "
                        "analysis/steady.py)")
    p.add_argument("--topic", default=None, metavar="NAME",
                   help="the CylinderState topic (default: each bag's one such topic)")
    p.add_argument("--json", action="store_true", help="print calibration.json's object")
    p.set_defaults(func=run)


def run(args) -> int:
    """Fit and write. Exit 0 when the fit converged; 2 on bad input, and when the fit did not
    converge (said in one line; the files are written with the starting config kept)."""
    from ..calibration.carried import CarriedLoad
    from ..calibration.files import OWN, format_kg, write_all
    from ..calibration.fit import CalibrationError, bag_rows, fit, remeasure
    from ..calibration.hydraulic import (PRESSURE_SPAN, HydraulicPairs, HydraulicTopicError,
                                         fit_hydraulics, read_track)
    from ..model.identification.seals import FrictionSums
    from ..fleet.inputs import InputError, expand
    from ..fleet.task import Window, analyze_one
    from ..model.description.config import load_params, robot_from_params
    from ..plots.calibration import plot_calibration
    from .analyze import _progress_bar
    start_config = config_names(args.config)
    params = load_params(args.config)
    robot = robot_from_params(params)
    try:
        inputs = expand(args.bags)
    except InputError as exc:
        return fail(str(exc))
    for note in inputs.notes:
        print(f"scalf-energy: note: {note}", file=sys.stderr)
    check_output_directory(args.out, args.overwrite)       # before the long part
    fits, pairs, friction, any_track = [], [], FrictionSums(robot.friction), False
    for i, bag in enumerate(inputs.bags):
        carried = CarriedLoad(robot)
        observers = [carried]
        unread = None                    # why the hydraulic topic was not read, said below
        try:
            track = read_track(bag.path, robot, args.topic)
        except HydraulicTopicError as exc:
            return fail(str(exc))
        except Exception as exc:  # noqa: BLE001 - a bag the analysis below may still read
            track, unread = None, exc
        if track is not None:
            any_track = True
            pairs.append(HydraulicPairs(robot, track, friction))
            observers.append(pairs[-1])
        update, close = _progress_bar(f"bag {i + 1}/{len(inputs.bags)}")
        try:
            outcome = analyze_one(bag, robot, Window(topic=args.topic), progress=update,
                                  observers=observers, keep_bookkeeping=True)
        finally:
            close()
        for kind, text in outcome.lines:
            if kind != "error":
                print(f"scalf-energy: note: {text}", file=sys.stderr)
        if outcome.failed or outcome.result is None:
            return fail(outcome.error or f"{bag.name}: nothing analysed")
        if outcome.result.summary.get("samples_used", 0) and carried.samples_used == 0:
            return fail(f"{bag.name}: no cylinder sample with a gait in force "
                        "(scalf/gait_parameters): calibrate needs the CylinderState topic "
                        "and the gait the robot walked")
        if unread is not None:           # the bag analysed: the note is not a second line
            print(f"scalf-energy: note: {bag.name}: {topics.HYDRAULIC_STATE} not read "
                  f"({unread}): no friction or leakage from it", file=sys.stderr)
        robot_ns = topics.namespace_of(outcome.result.topic or "")
        if track is not None and robot_ns is not None and track.namespace != robot_ns:
            return fail(f"{bag.name}: {track.topic} is not of the robot of "
                        f"{outcome.result.topic}: give --topic")
        if track is not None and track.dropped:
            print(f"scalf-energy: note: {bag.name}: only the first {track.t.size} "
                  f"{topics.HYDRAULIC_STATE} readings are used ({track.dropped} more left out: "
                  "memory stays bounded)", file=sys.stderr)
        if track is not None and track.out_of_range:
            print(f"scalf-energy: note: {bag.name}: {track.out_of_range} {topics.HYDRAULIC_STATE} "
                  f"value(s) outside what a transducer reads (a chamber's or the supply's pressure "
                  f"outside [0, {PRESSURE_SPAN:g} x supply_pressure], a negative or huge flow) "
                  "left out",
                  file=sys.stderr)
        if track is not None and (track.unmatched_names or track.undecodable):
            print(f"scalf-energy: note: {bag.name}: {track.unmatched_names + track.undecodable} "
                  f"{topics.HYDRAULIC_STATE} message(s) left out (names not the robot's "
                  "cylinders, or undecodable)", file=sys.stderr)
        try:
            fits.append(bag_rows(robot, outcome.result, carried, args.skip_cycles))
        except CalibrationError as exc:
            return fail(str(exc))
        print(f"scalf-energy: {bag.name}: {len(fits[-1].rows)} cycles, the feet carry a trunk "
              f"of {fits[-1].mass_kg:.2f} kg", file=sys.stderr)
    hydraulic = fit_hydraulics(robot, friction, pairs, any_track)
    try:
        cal = fit(robot, params, fits, hydraulic)
    except CalibrationError as exc:
        return fail(str(exc))
    if cal.measures_differently:        # the seals' friction is the monitor's: measure again
        calibrated = cal.robot(robot)

        def cycles_of(i):
            update, close = _progress_bar(f"bag {i + 1}/{len(inputs.bags)}, calibrated")
            try:
                again = analyze_one(inputs.bags[i], calibrated, Window(topic=args.topic),
                                    progress=update, keep_bookkeeping=True)
            finally:
                close()
            return again.result.cycles if again.result is not None else []
        remeasure(cal, cycles_of)
    with sigint_deferred() as late:          # a Ctrl-C now waits for the files to be whole
        out = output_directory(args.out, args.overwrite, OWN)
        figures = plot_calibration(cal, pathlib.Path(out))
        write_all(cal, pathlib.Path(out), start_config, figures)
    if late.pending:
        print(f"scalf-energy: interrupted after writing {out}", file=sys.stderr)
        return 130
    if args.json:
        dump_json(cal.as_dict())
    if not cal.converged:
        return fail(f"the fit did not converge: {cal.reason}; {out}/calibrated.yaml keeps the "
                    "starting config")
    d = cal.as_dict()["energy"]
    print(f"robot.body_mass: {cal.start_value:g} -> {cal.value:.2f} +- "
          f"{format_kg(cal.standard_error)} from {len(cal.rows)} whole cycles; measured/model "
          f"{d['measured_over_predicted_start']:.3f} -> {d['measured_over_predicted']:.3f}; "
          f"wrote {out}/calibrated.yaml", file=sys.stderr if args.json else sys.stdout)
    for name, value in hydraulic.params().items():
        start = cal.start_params.get(name)
        print(f"{name}: {start} -> {value}", file=sys.stderr if args.json else sys.stdout)
    return 0
