"""Progress bars on a terminal: tqdm's, and nothing where standard error is not a terminal.

tqdm's own rule (``disable=None``) is the same, but importing tqdm costs a command about 50 ms
of its start (tqdm reads its version from the installed metadata), paid by every run in a
pipeline, a test or a log where no bar is drawn. :func:`terminal_bar` imports it only where a
bar will be drawn.
"""
from __future__ import annotations

import sys


class _NoBar:
    """What a bar's users call on it, doing nothing: the counters are kept, nothing is drawn."""

    def __init__(self, total=None):
        self.n, self.total = 0, total

    def update(self, n=1) -> None:
        self.n += n

    def refresh(self) -> None:
        pass

    def set_postfix_str(self, *_args, **_kw) -> None:
        pass

    def set_description_str(self, *_args, **_kw) -> None:
        pass

    def close(self) -> None:
        pass


def on_terminal() -> bool:
    """Whether standard error is a terminal, where a bar is drawn: the one test of it."""
    return sys.stderr.isatty()


def terminal_bar(*, disable=None, **kw):
    """A ``tqdm`` bar on standard error (``leave=False``) when it is a terminal and ``disable``
    is not true; otherwise an object with the same methods that draws nothing."""
    if disable or not on_terminal():
        return _NoBar(kw.get("total"))
    from tqdm import tqdm
    return tqdm(leave=False, file=sys.stderr, **kw)
