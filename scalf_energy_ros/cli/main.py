"""``scalf-energy``: one console script, sub-commands in their own modules."""
from __future__ import annotations

import argparse
import sys
from typing import List, Optional

from ..model.errors import ModelError
from ..runtime import tune_allocator
from . import optimize, predict, reproduce, sweep
from .common import fail


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every sub-command."""
    parser = argparse.ArgumentParser(
        prog="scalf-energy",
        description="Energy model of the hydraulic quadruped SCalf (Yang et al., 2019).")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in (predict, reproduce, sweep, optimize):
        module.register(sub)
    _register_optional(sub)
    return parser


def _register_optional(sub) -> None:
    """Sub-commands that need ROS or bag libraries register themselves lazily."""
    from . import analyze, demo, record, recover
    for module in (demo, record, analyze, recover):
        module.register(sub)


def main(argv: Optional[List[str]] = None) -> int:
    """Entry point; returns the exit status (2 for invalid input, never a traceback)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    tune_allocator()
    try:
        return int(args.func(args) or 0)
    except ModelError as exc:
        return fail(str(exc))
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(main())
