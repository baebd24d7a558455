"""Ctrl-C in the console script: the SIGINT handler that notes every interrupt, and the
checkpoints by which long commands read its note (a Ctrl-C a library swallowed still stops
them). Imports nothing of the package, so entry.py can put the handler in place first."""
import sys

_active = None          # the NotedInterrupts in place while the command runs, if any


class NotedInterrupts:
    """SIGINT raises KeyboardInterrupt as Python's own handler does, and is noted: code that
    turns the KeyboardInterrupt into another exception still reads as interrupted. Two such
    were seen in suite runs beside two busy loops: numpy's C core, interrupted while it
    imported ``datetime``, raised ImportError ("PyCapsule_Import could not import module"), and
    matplotlib, interrupted in a class body's ``__set_name__``, a RuntimeError (Python 3.11
    wraps what ``__set_name__`` raises).

    A KeyboardInterrupt raised inside a finalizer (``__del__``: a suite run saw one in tqdm's,
    while a progress bar was collected) is one Python can only print, as "Exception ignored in"
    and a traceback, and drop: the Ctrl-C would be lost. It is not printed, and the interrupt is
    sent again a moment later, to land in the code that runs."""

    def __init__(self) -> None:
        self.count = 0
        self._previous = None
        self._hook = None
        self._resend = None                 # the timer that sends a swallowed SIGINT again

    def _note(self, signum, frame):
        self.count += 1
        raise KeyboardInterrupt

    def _unraisable(self, unraisable) -> None:
        if isinstance(unraisable.exc_value, KeyboardInterrupt):
            import os
            import signal
            import threading
            self._resend = threading.Timer(0.01, os.kill, (os.getpid(), signal.SIGINT))
            self._resend.start()
            return
        self._hook(unraisable)

    def __enter__(self) -> "NotedInterrupts":
        global _active
        import signal
        import threading
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._note)
            self._hook, sys.unraisablehook = sys.unraisablehook, self._unraisable
            _active = self
        return self

    def __exit__(self, *exc) -> None:
        global _active
        import signal
        _active = None
        if self._resend is not None:        # never into the handler given back
            self._resend.cancel()
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
            sys.unraisablehook = self._hook


def interrupts_noted() -> int:
    """How many Ctrl-Cs the console script's handler has seen (0 where it is not in place, as
    when a test calls cli.main in process): a command compares it across a stretch of work to
    find one that a library swallowed (:class:`interrupt_checkpoint`)."""
    return _active.count if _active is not None else 0


class interrupt_checkpoint:
    """``check = interrupt_checkpoint()`` before long work, ``check()`` between its steps:
    raises KeyboardInterrupt if a Ctrl-C came since, even one that never reached the command.

    A Ctrl-C inside an extension module's import can become an ImportError that the importing
    library catches and falls back from: SciPy's ``import scipy.optimize`` did so in 1 of 140
    interrupted ``tune`` runs beside two busy loops, and ``tune`` went on to walk every trial
    and exit 0. The handler had noted the SIGINT; a checkpoint reads the note."""

    def __init__(self) -> None:
        self.mark = interrupts_noted()

    def __call__(self) -> None:
        if interrupts_noted() > self.mark:
            self.mark = interrupts_noted()
            raise KeyboardInterrupt
