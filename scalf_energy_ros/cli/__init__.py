"""The ``scalf-energy`` command: one module per sub-command, ``main`` dispatches."""
try:
    from ..runtime import single_threaded_blas

    single_threaded_blas()      # before any module of the package imports numpy
    # what entry's SIGINT handler needs, imported inside this guard: a Ctrl-C that lands here
    # (a suite run beside two busy loops saw one in signal's own import) is one line, not a
    # traceback
    import signal as _signal  # noqa: F401
    import threading as _threading  # noqa: F401
except KeyboardInterrupt:
    import sys as _sys
    print("scalf-energy: interrupted: nothing finished to report", file=_sys.stderr)
    raise SystemExit(130) from None
