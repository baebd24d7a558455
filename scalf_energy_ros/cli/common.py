"""Shared pieces of the command line: gait options, config loading, error exit."""
from __future__ import annotations

import argparse
import dataclasses
import functools
import math
import sys
from typing import Optional, Tuple

from ..errors import ScalfError
from ..model.description.config import load_params, robot_from_params, gait_from_params, support_from_params
from ..jsontext import dumps
from ..model.description.params import SUPPORT_MODELS, Gait, RobotParameters, validate_gait
from ..model.ranges import RANGES
from ..model.description.supply import SUPPLY_MODES

EXIT_USAGE = 2

GAIT_OPTIONS = (("--step-length", "step_length", "S"),
                ("--gait-cycle", "gait_cycle", "T"),
                ("--step-height", "step_height", "H"),
                ("--standing-height", "standing_height", "H0"),
                ("--duty-cycle", "duty_cycle", "beta"))


def number(text: str) -> float:
    """argparse type: a float; NaN and inf parse and are rejected by the model with a reason."""
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None


def ruled(name: str):
    """argparse type: a parameter of the rule table (model/ranges.py), refused in its words."""
    rule = RANGES[name]

    def parse(text: str):
        try:
            value = int(text, 10) if rule.kind is int else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        why = rule.why_not(value)
        if why is not None:
            raise argparse.ArgumentTypeError(why)
        return value
    parse.__name__ = name
    return parse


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


def speed(text: str) -> float:
    """argparse type: a commanded speed, a finite number > 0 (m/s)."""
    value = number(text)
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text} is not a speed: give a number > 0 (m/s)")
    return value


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
    """--config FILE, repeatable: later files override earlier ones (``load_params``)."""
    parser.add_argument("--config", metavar="FILE", action="append",
                        help="ros2-param YAML with the robot and default gait (default: the "
                             "installed config/scalf.yaml); repeat it to lay overlays such as "
                             "config/twins/position_loops.yaml over a complete config, the "
                             "later file winning, as repeated --params-file do")


def config_names(configs) -> str:
    """Repeated ``--config`` files as one label, in the order they are laid ("a + b"); the
    installed config where none is given."""
    from ..model.description.config import default_config_path
    return " + ".join(map(str, configs or [default_config_path()]))


def config_default(name: str) -> str:
    """``(default X, from config)`` for a help text: the installed config's value of a gait
    parameter, ``support`` or ``supply_mode`` ("default from config" if it cannot be read:
    --help must never fail)."""
    try:
        params = _installed_params()
        if name == "support":
            value = support_from_params(params)
        elif name == "supply_mode":
            value = robot_from_params(params).hydraulics.supply_mode
        else:
            value = f"{getattr(gait_from_params(params), name):g}"
    except Exception:  # noqa: BLE001 - a help text that cannot show the value still helps
        return "(default from config)"
    return f"(default {value}, from config)"


@functools.lru_cache(maxsize=1)
def _installed_params():
    """The installed config, read once for every help text."""
    return load_params(None)


def add_support_option(parser: argparse.ArgumentParser, what: str = "support model") -> None:
    """--support paper|physical, its default from the config."""
    parser.add_argument("--support", choices=SUPPORT_MODELS, default=None,
                        help=f"{what} {config_default('support')}")


def add_gait_options(parser: argparse.ArgumentParser) -> None:
    """--step-length ... --duty-cycle and --support."""
    for flag, dest, symbol in GAIT_OPTIONS:
        parser.add_argument(flag, dest=dest, type=ruled(dest), metavar="V",
                            help=f"{symbol}, in {RANGES[dest].text()} {config_default(dest)}")
    add_support_option(parser)


def add_supply_option(parser: argparse.ArgumentParser) -> None:
    """--supply-mode: the pump of the supply side (default: config robot.hydraulics)."""
    parser.add_argument("--supply-mode", choices=SUPPLY_MODES, default=None,
                        help="the hydraulic supply for the pump's side "
                             f"{config_default('supply_mode')[:-1]} robot.hydraulics."
                             "supply_mode; docs/hydraulics.md)")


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


class sigint_deferred:
    """``with sigint_deferred() as late:`` a Ctrl-C inside the block is held until it ends
    (files being written stay whole); ``late.pending`` says whether one came. Only in the main
    thread (where Python delivers signals); elsewhere a no-op."""

    def __init__(self) -> None:
        self.pending = False
        self._previous = None

    def __enter__(self) -> "sigint_deferred":
        import signal
        import threading
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._hold)
        return self

    def _hold(self, signum, frame) -> None:
        self.pending = True

    def __exit__(self, *exc) -> None:
        import signal
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)


BAGS_HELP = ("bag directory, .mcap or .db3 file, a directory of bags, a glob, or @FILE (one BAG "
             "per line)")    # what fleet/inputs.py expands


OVERWRITE_HELP = ("write into a non-empty --out: what this command writes there (named in "
                  "--out's help) is replaced, every other file is left")


def add_out_option(parser: argparse.ArgumentParser, help: str, required: bool = False) -> None:
    """``--out DIR`` and ``--overwrite``: the one rule of every command that writes a
    directory (:func:`output_directory`)."""
    parser.add_argument("--out", required=required, metavar="DIR",
                        help=help + "; a new or empty directory, else --overwrite")
    parser.add_argument("--overwrite", action="store_true", help=OVERWRITE_HELP)


def writable(path) -> str:
    """Why ``path`` cannot be written ("" when it can); leaves no new file behind."""
    existed = path.exists()
    try:
        with open(path, "ab"):
            pass
    except OSError as exc:
        return exc.strerror or str(exc)
    if not existed:
        path.unlink()
    return ""


def check_output_directory(path, overwrite: bool):
    """The rule of :func:`output_directory` alone, nothing created or removed (a command with
    long work before its first file checks early); returns whether ``path`` holds files."""
    import pathlib
    out = pathlib.Path(path)
    if out.exists() and not out.is_dir():
        raise ScalfError(f"--out {out}: exists and is not a directory")
    full = out.exists() and any(out.iterdir())
    if full and not overwrite:
        raise ScalfError(f"--out {out} is not empty (an earlier run?): choose a new "
                         "directory, or add --overwrite to replace this command's files")
    return full


def output_directory(path, overwrite: bool, own: Tuple[str, ...] = (), remove=None):
    """The ``--out`` directory, created: a new or empty one as it is; a non-empty one only
    with ``overwrite``, which first removes what this command writes there (``own``: names and
    globs; or ``remove(out)``), so no stale file of an earlier run stays beside the new ones.
    Call it once the inputs are checked: a command that fails on its input leaves no
    directory behind."""
    import pathlib
    import shutil
    out = pathlib.Path(path)
    if check_output_directory(out, overwrite):
        if remove is not None:
            remove(out)
        for pattern in own:
            for entry in sorted(out.glob(pattern)):
                if entry.is_dir() and not entry.is_symlink():
                    shutil.rmtree(entry)
                else:
                    entry.unlink()
    out.mkdir(parents=True, exist_ok=True)
    return out

