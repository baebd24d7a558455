"""The ``scalf-energy`` console script: Ctrl-C at any moment, even while the package's modules
are still importing, is one line and exit status 130, never a traceback."""
import sys

from .interrupts import NotedInterrupts

INTERRUPTED = 130


def main(argv=None) -> int:
    """Import the command line, then run it (cli/main.py); both under one Ctrl-C rule."""
    try:
        return _main(argv)
    except KeyboardInterrupt:          # before the handler was in place (its own set-up)
        return _interrupted()


def _main(argv) -> int:
    with NotedInterrupts() as noted:
        try:
            from .main import main as run
            status = run(argv)
        except KeyboardInterrupt:      # before main() could take it: nothing started yet
            status = _interrupted()
        except Exception:              # noqa: BLE001 - only when a Ctrl-C became it
            if not noted.count:
                raise
            status = _interrupted()
    if status == INTERRUPTED and argv is None:
        # the process' own command line, interrupted and said so: its way out takes no second
        # KeyboardInterrupt, and ends with 130
        import signal
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        _forget_unhandled_interrupt()
    return status


def _forget_unhandled_interrupt() -> None:
    """Clear CPython's note that a KeyboardInterrupt went unhandled.

    CPython (3.10-3.13 at least) notes a KeyboardInterrupt that leaves an ``exec`` of a
    string as unhandled, even when an ``except`` outside catches it, and ``python -m`` then
    ends the process by SIGINT at exit (status -2) in place of the status it was given.
    SciPy's import runs ``exec("from numpy import *")``, so a Ctrl-C during ``tune``'s
    model priors ended that way in about one run in six. Every ``exec`` of a string clears
    the note as it starts (pythonrun.c: run_eval_code_obj), so an empty one forgets it.
    """
    exec("pass")  # noqa: S102 - a constant string: CPython's only way to clear the note


def _interrupted() -> int:
    print("scalf-energy: interrupted: nothing finished to report", file=sys.stderr)
    return INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
