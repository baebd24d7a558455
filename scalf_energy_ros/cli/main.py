"""``scalf-energy``: one console script, sub-commands in their own modules."""
from __future__ import annotations

import argparse
import sys
from typing import List, Optional

from ..errors import ScalfError
from ..runtime import tune_allocator
from . import optimize, predict, reproduce, sweep, urdf
from .common import EXIT_USAGE, fail


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line (``scalf-energy: error: ...``, exit
    2), not a usage block; ``--help`` still prints the usage. Sub-parsers are of this class."""

    def error(self, message: str):
        name = self.prog.split()[-1] if " " in self.prog else ""
        print(f"scalf-energy: error: {name + ': ' if name else ''}{message} (see --help)",
              file=sys.stderr)
        raise SystemExit(EXIT_USAGE)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every sub-command."""
    parser = OneLineParser(
        prog="scalf-energy",
        description="Energy model of the hydraulic quadruped SCalf (Yang et al., 2019). "
                    "The model: predict, sweep, optimize, reproduce; the twin: simulate, tune; "
                    "the bus: demo, record; bags: analyze, recover, calibrate; the robot: urdf.",
        epilog="Each command's --help gives its options; the README and docs/ (model.md, "
               "bags.md, nodes.md, seek.md, physics.md) say what the numbers mean.")
    from .. import __version__
    parser.add_argument("--version", action="version", version=f"scalf-energy {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in (predict, sweep, optimize, reproduce):
        module.register(sub)
    _register_optional(sub)
    urdf.register(sub)
    return parser


def _register_optional(sub) -> None:
    """Sub-commands that need ROS or bag libraries register themselves lazily."""
    from . import analyze, calibrate, dashboard, demo, record, recover, simulate, tune
    for module in (simulate, tune, demo, record, dashboard, analyze, recover, calibrate):
        module.register(sub)


def main(argv: Optional[List[str]] = None) -> int:
    """Entry point; returns the exit status (2 for invalid input, never a traceback)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    tune_allocator()
    try:
        return int(args.func(args) or 0)
    except ScalfError as exc:
        return fail(str(exc))
    except KeyboardInterrupt:            # Ctrl-C where nothing finished can be reported
        print(f"scalf-energy: interrupted ({args.command}): nothing finished to report",
              file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except OSError as exc:               # unwritable path, full disk, a directory as a file
        return fail(os_error(exc))


def os_error(exc: OSError) -> str:
    """One line for an operating-system error: the file and what went wrong."""
    what = exc.strerror or str(exc) or type(exc).__name__
    where = exc.filename if exc.filename is not None else ""
    return f"{where}: {what}" if where else what


if __name__ == "__main__":
    sys.exit(main())
