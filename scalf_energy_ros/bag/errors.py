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
    """A recoverable problem found while reading (partial results remain valid)."""

    def __init__(self, problem: str, path) -> None:
        self.problem = problem
        self.path = str(path)

    def __str__(self) -> str:
        return f"{self.path}: {self.problem}"

    def __repr__(self) -> str:
        return f"BagProblem({str(self)!r})"
