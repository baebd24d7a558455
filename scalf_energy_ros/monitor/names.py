"""Match sensor arrays to the robot's actuators by name, never by index, in bounded work.

A message may carry at most :data:`MAX_NAMES` names (a robot with more actuators than that is
not this one); every check is linear in the number of names; the unknown names seen are
remembered up to a bound (:class:`NameTally`), the rest only counted.
"""
from __future__ import annotations

import collections
import operator
from typing import Callable, Dict, Iterable, List, Sequence, Tuple

import numpy as np

from ..errors import ScalfError

REJECT_SIZE = "arrays of different sizes"
REJECT_DUPLICATE = "duplicate actuator name"
REJECT_MISSING = "missing actuator"
REJECT_TOO_MANY = "too many names"

MAX_NAMES = 64          # names one message may carry
MAX_NAME_SHOWN = 64     # characters of a name kept for reports


class SampleError(ScalfError):
    """A message that cannot be used; ``reason`` is a short category for counting, ``names``
    the description's cylinders it lacks (``missing actuator``)."""

    def __init__(self, reason: str, detail: str = "", names: Tuple[str, ...] = ()) -> None:
        self.reason = reason
        self.detail = detail
        self.names = names
        super().__init__(f"{reason}: {detail}" if detail else reason)


def check_sizes(names, arrays) -> None:
    """Raise :class:`SampleError` unless every array has one value per name."""
    n = len(names)
    if any(len(a) != n for a in arrays):
        raise SampleError(REJECT_SIZE, "/".join(str(len(a)) for a in (names,) + tuple(arrays)))


class NameMap:
    """Index arrays from message name order to the robot's (leg, joint) order, cached."""

    def __init__(self, expected: Sequence[str], n_legs: int) -> None:
        self.expected = tuple(expected)
        self.n_legs = n_legs
        self._cache: Dict[Tuple[str, ...], Tuple[np.ndarray, Tuple[str, ...]]] = {}
        self._getters: Dict[Tuple[str, ...], Tuple[Callable, Tuple[str, ...]]] = {}

    @property
    def cached_layouts(self) -> int:
        """Name orders remembered (at most 64 of each kind: bounded memory)."""
        return max(len(self._cache), len(self._getters))

    def order(self, names: Sequence[str]):
        """(indices into the message arrays in robot order, unknown names) or SampleError."""
        if len(names) > MAX_NAMES:
            raise SampleError(REJECT_TOO_MANY, f"{len(names)} > {MAX_NAMES}")
        key = tuple(names)
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        where = {n: i for i, n in enumerate(key)}
        if len(where) != len(key):                       # linear: one dict, one Counter
            dup = sorted(n for n, c in collections.Counter(key).items() if c > 1)
            raise SampleError(REJECT_DUPLICATE, ", ".join(_shown(n) for n in dup[:8]))
        missing = [n for n in self.expected if n not in where]
        if missing:
            raise SampleError(REJECT_MISSING, ", ".join(missing), tuple(missing))
        idx = np.array([where[n] for n in self.expected], dtype=np.intp)
        expected = set(self.expected)
        unknown = tuple(n for n in key if n not in expected)
        if len(self._cache) < 64:
            self._cache[key] = (idx, unknown)
        return idx, unknown

    def pick(self, names: Sequence[str], *arrays):
        """The arrays reordered to the robot's order, shaped (n_legs, actuators per leg) each."""
        check_sizes(names, arrays)
        idx, unknown = self.order(names)
        out = [np.asarray(a, dtype=float)[idx].reshape(self.n_legs, -1) for a in arrays]
        return out, unknown

    def pick_flat(self, names: Sequence[str], *arrays):
        """:meth:`pick` as flat tuples in the robot's order (the per-sample fast path: no
        numpy call for eight numbers; the elements stay as the message holds them)."""
        check_sizes(names, arrays)
        key = tuple(names)
        get = self._getters.get(key)            # a key that breaks a rule is never cached
        if get is None:
            idx, unknown = self.order(key)
            order = [int(i) for i in idx]
            if len(order) > 1:
                pick = operator.itemgetter(*order)
            else:
                one = operator.itemgetter(order[0])

                def pick(a):
                    return (one(a),)
            get = (pick, unknown)
            if len(self._getters) < 64:
                self._getters[key] = get
        pick, unknown = get
        return [pick(a) for a in arrays], unknown


def _shown(name: str) -> str:
    """A name as reports show it: at most :data:`MAX_NAME_SHOWN` characters, printable."""
    text = name if len(name) <= MAX_NAME_SHOWN else name[:MAX_NAME_SHOWN] + "..."
    return text.encode("unicode_escape").decode("ascii") if not text.isprintable() else text


class NameTally:
    """Names seen (unknown ones, or the description's silent ones): up to ``limit`` distinct
    ones remembered, the rest counted."""

    def __init__(self, limit: int = 32) -> None:
        self.limit = limit
        self._names: Dict[str, None] = {}
        self.not_remembered = 0       # occurrences of names beyond the bound

    def update(self, names: Iterable[str]) -> None:
        """Add the names of one message."""
        for name in names:
            key = name if len(name) <= MAX_NAME_SHOWN else name[:MAX_NAME_SHOWN] + "..."
            if key in self._names:
                continue
            if len(self._names) < self.limit:
                self._names[key] = None
            else:
                self.not_remembered += 1

    def __bool__(self) -> bool:
        return bool(self._names)

    def __iter__(self):
        return iter(self._names)

    def __len__(self) -> int:
        return len(self._names)

    def sorted(self) -> List[str]:
        """The remembered names (shown: bounded, printable), sorted."""
        return sorted(_shown(n) for n in self._names)

    def describe(self) -> str:
        """One bounded line: the remembered names and how many more were seen."""
        text = ", ".join(self.sorted())
        return text + (f" (+{self.not_remembered} more not remembered)"
                       if self.not_remembered else "")
