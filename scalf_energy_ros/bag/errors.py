"""Bag problems: a one-line description naming the problem and the file."""
from __future__ import annotations

from ..errors import ScalfError


class BagError(ScalfError):
    """A bag that cannot be read at all (nothing to analyse)."""

    def __init__(self, problem: str, path) -> None:
        self.problem = problem
        self.path = str(path)
        super().__init__(f"{self.path}: {problem}")


class BagProblem:
    """Something found while reading; the results of what was read remain valid.

    ``fatal``: a part of the bag could not be read (a corrupt or truncated chunk, unreadable
    rows, a requested topic that is not there): ``analyze`` exits 2. Otherwise it is a *note*:
    counted and listed (rejected samples, reordered messages, topics of unknown types, a missing
    metadata.yaml), and the analysis is complete.
    """

    def __init__(self, problem: str, path, *, fatal: bool = True) -> None:
        self.problem = problem
        self.path = str(path)
        self.fatal = fatal

    def __str__(self) -> str:
        return f"{self.path}: {self.problem}"

    def __repr__(self) -> str:
        return f"BagProblem({str(self)!r})"
