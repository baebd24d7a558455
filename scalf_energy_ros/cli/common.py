"""Shared pieces of the command line: gait options, config loading, error exit."""
from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from typing import Optional, Tuple

from ..model.config import load_params, robot_from_params, gait_from_params, support_from_params
from ..jsontext import dumps
from ..model.params import SUPPORT_MODELS, Gait, RobotParameters, validate_gait
from ..model.supply import SUPPLY_MODES

EXIT_USAGE = 2

GAIT_OPTIONS = (("--step-length", "step_length", "S, m"),
                ("--gait-cycle", "gait_cycle", "T, s"),
                ("--step-height", "step_height", "H, m"),
                ("--standing-height", "standing_height", "H0, m"),
                ("--duty-cycle", "duty_cycle", "beta, in (0, 1)"))


def number(text: str) -> float:
    """argparse type: a float; NaN and inf parse and are rejected by the model with a reason."""
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None


def integer(lo: int, hi: int):
    """argparse type: a whole number in [lo, hi] (one error line naming the range otherwise)."""
    def parse(text: str) -> int:
        try:
            value = int(text, 10)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"{value} is outside [{lo}, {hi}]")
        return value
    parse.__name__ = "integer"
    return parse


def finite(text: str) -> float:
    """argparse type: a finite number."""
    value = number(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return value


def seconds(lo: float, hi: float, *, open_low: bool = False):
    """argparse type: a finite number of seconds in [lo, hi] (or (lo, hi] with open_low)."""
    def parse(text: str) -> float:
        value = number(text)
        if not (math.isfinite(value) and (value > lo if open_low else value >= lo)
                and value <= hi):
            raise argparse.ArgumentTypeError(
                f"{text} is outside {'(' if open_low else '['}{lo:g}, {hi:g}] s")
        return value
    parse.__name__ = "seconds"
    return parse


def number_in(lo: float, hi: float):
    """argparse type: a finite number in [lo, hi]."""
    def parse(text: str) -> float:
        value = number(text)
        if not (math.isfinite(value) and lo <= value <= hi):
            raise argparse.ArgumentTypeError(f"{text} is outside [{lo:g}, {hi:g}]")
        return value
    parse.__name__ = "number"
    return parse


def add_config_option(parser: argparse.ArgumentParser) -> None:
    """--config FILE."""
    parser.add_argument("--config", metavar="FILE",
                        help="ros2-param YAML with the robot and default gait "
                             "(default: the installed config/scalf.yaml)")


def add_gait_options(parser: argparse.ArgumentParser) -> None:
    """--step-length ... --duty-cycle and --support."""
    for flag, dest, help_ in GAIT_OPTIONS:
        parser.add_argument(flag, dest=dest, type=number, metavar="V",
                            help=f"{help_} (default from config)")
    parser.add_argument("--support", choices=SUPPORT_MODELS, default=None,
                        help="support model (default from config)")


def add_supply_option(parser: argparse.ArgumentParser) -> None:
    """--supply-mode: the pump of the supply side (default: config robot.hydraulics)."""
    parser.add_argument("--supply-mode", choices=SUPPLY_MODES, default=None,
                        help="the hydraulic supply for the pump's side (default from config "
                             "robot.hydraulics.supply_mode; docs/hydraulics.md)")


def with_supply_mode(robot: RobotParameters, mode: Optional[str]) -> RobotParameters:
    """The robot with another supply mode (None: unchanged)."""
    if mode is None:
        return robot
    return dataclasses.replace(robot, hydraulics=dataclasses.replace(robot.hydraulics,
                                                                     supply_mode=mode))


def load(args) -> Tuple[RobotParameters, Gait, str]:
    """Robot (with ``--supply-mode``), default gait (overridden by the options) and support
    model."""
    params = load_params(getattr(args, "config", None))
    robot = with_supply_mode(robot_from_params(params), getattr(args, "supply_mode", None))
    gait = gait_from_params(params)
    changes = {dest: getattr(args, dest) for _, dest, _ in GAIT_OPTIONS
               if getattr(args, dest, None) is not None}
    gait = gait.replace(**changes)
    validate_gait(gait)
    support = getattr(args, "support", None) or support_from_params(params)
    return robot, gait, support


def fail(message: str) -> int:
    """Print one error line and return the usage exit status."""
    print(f"scalf-energy: error: {message}", file=sys.stderr)
    return EXIT_USAGE


def dump_json(obj, stream=None) -> None:
    """JSON with NaN written as null (strict JSON for other tools)."""
    stream = stream or sys.stdout
    stream.write(dumps(obj) + "\n")


def json_text(obj) -> str:
    """Strict JSON text (NaN as null), as :func:`dump_json` prints it."""
    return dumps(obj) + "\n"


def maybe(value: Optional[float], fmt: str = "{:.2f}") -> str:
    """Format a float or '-'."""
    return "-" if value is None or not math.isfinite(value) else fmt.format(value)
