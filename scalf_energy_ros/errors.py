"""The root of the package's own exceptions: every expected failure is a :class:`ScalfError`
(or an ``OSError`` from the operating system), which the command line turns into one line
``scalf-energy: error: ...`` and exit status 2, and a node into one log line and exit 2."""
from __future__ import annotations


class ScalfError(Exception):
    """An expected failure with a message for the operator (bad value, bad file, ...)."""
