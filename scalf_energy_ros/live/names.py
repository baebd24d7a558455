"""Match sensor arrays to the robot's actuators by name, never by index."""
from __future__ import annotations

import operator
from typing import Callable, Dict, Sequence, Tuple

import numpy as np

REJECT_SIZE = "arrays of different sizes"
REJECT_DUPLICATE = "duplicate actuator name"
REJECT_MISSING = "missing actuator"


class SampleError(ValueError):
    """A message that cannot be used; ``reason`` is a short category for counting."""

    def __init__(self, reason: str, detail: str = "") -> None:
        self.reason = reason
        self.detail = detail
        super().__init__(f"{reason}: {detail}" if detail else reason)


def _check_sizes(names, arrays) -> None:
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

    def order(self, names: Sequence[str]):
        """(indices into the message arrays in robot order, unknown names) or SampleError."""
        key = tuple(names)
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        if len(set(key)) != len(key):
            dup = sorted({n for n in key if key.count(n) > 1})
            raise SampleError(REJECT_DUPLICATE, ", ".join(dup))
        where = {n: i for i, n in enumerate(key)}
        missing = [n for n in self.expected if n not in where]
        if missing:
            raise SampleError(REJECT_MISSING, ", ".join(missing))
        idx = np.array([where[n] for n in self.expected], dtype=np.intp)
        unknown = tuple(n for n in key if n not in set(self.expected))
        if len(self._cache) < 64:
            self._cache[key] = (idx, unknown)
        return idx, unknown

    def pick(self, names: Sequence[str], *arrays):
        """The arrays reordered to the robot's order, shaped (n_legs, 2) each."""
        _check_sizes(names, arrays)
        idx, unknown = self.order(names)
        out = [np.asarray(a, dtype=float)[idx].reshape(self.n_legs, 2) for a in arrays]
        return out, unknown

    def pick_flat(self, names: Sequence[str], *arrays):
        """:meth:`pick` as flat tuples in the robot's order (the per-sample fast path: no
        numpy call for eight numbers; the elements stay as the message holds them)."""
        _check_sizes(names, arrays)
        key = tuple(names)
        get = self._getters.get(key)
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
