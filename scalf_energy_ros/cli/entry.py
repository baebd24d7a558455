"""The ``scalf-energy`` console script: Ctrl-C at any moment, even while the package's modules
are still importing, is one line and exit status 130, never a traceback."""
import sys

INTERRUPTED = 130


def _import_run():
    """``cli.main.main``, imported with Ctrl-C noted: a KeyboardInterrupt raised inside an
    extension module's own import comes out as an ImportError (numpy's C core, interrupted while
    it imports ``datetime``: "PyCapsule_Import could not import module", seen in a suite run
    beside two busy loops), which is then the interrupt it was."""
    import signal
    import threading
    noted = []

    def note(signum, frame):
        noted.append(signum)
        raise KeyboardInterrupt

    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, note) if main_thread else None
    try:
        from .main import main as run
    except ImportError:
        if noted:
            raise KeyboardInterrupt from None
        raise
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
    return run


def main(argv=None) -> int:
    """Import the command line, then run it (cli/main.py); both under one Ctrl-C rule."""
    try:
        run = _import_run()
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
