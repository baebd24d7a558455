"""The ``scalf-energy`` console script: Ctrl-C at any moment, even while the package's modules
are still importing, is one line and exit status 130, never a traceback."""
import sys

INTERRUPTED = 130


def main(argv=None) -> int:
    """Import the command line, then run it (cli/main.py); both under one Ctrl-C rule."""
    try:
        from .main import main as run
        status = run(argv)
    except KeyboardInterrupt:          # before main() could take it: nothing started yet
        print("scalf-energy: interrupted: nothing finished to report", file=sys.stderr)
        status = INTERRUPTED
    if status == INTERRUPTED and argv is None:
        # the process' own command line, interrupted and said so: its way out takes no second
        # KeyboardInterrupt (a fresh clone's suite saw one exit die of SIGINT, status -2, after
        # its one line was printed; the cause is not proven, this closes the way)
        import signal
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    return status


if __name__ == "__main__":
    sys.exit(main())
