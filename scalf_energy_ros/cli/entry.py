"""The ``scalf-energy`` console script: Ctrl-C at any moment, even while the package's modules
are still importing, is one line and exit status 130, never a traceback."""
import sys

INTERRUPTED = 130


def main(argv=None) -> int:
    """Import the command line, then run it (cli/main.py); both under one Ctrl-C rule."""
    try:
        from .main import main as run
        return run(argv)
    except KeyboardInterrupt:          # before main() could take it: nothing started yet
        print("scalf-energy: interrupted: nothing finished to report", file=sys.stderr)
        return INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
