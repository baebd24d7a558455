"""Bounded-memory summaries of the sample stream for the report (the bag is never held whole).

* :class:`Decimator`: evenly spaced rows for the plots, at most twice ``limit`` kept;
* :class:`EnergyAtStamp`: the cumulative energy at the live monitor's last estimate, from the
  cumulative energy of the last few blocks only.
"""
from __future__ import annotations

from collections import deque
from typing import Dict, List, Optional

import numpy as np

SERIES_POINTS = 20_000


class Decimator:
    """Keeps at most ``limit`` evenly spaced rows of a stream of unknown length."""

    def __init__(self, limit: int = SERIES_POINTS) -> None:
        self.limit = limit
        self.stride = 1
        self.seen = 0
        self.parts: Dict[str, List[np.ndarray]] = {}

    def add(self, **arrays) -> None:
        n = len(next(iter(arrays.values())))
        idx = np.arange(self.seen, self.seen + n)
        keep = idx % self.stride == 0
        self.seen += n
        for k, v in arrays.items():
            self.parts.setdefault(k, []).append(np.asarray(v)[keep])
        if sum(len(p) for p in self.parts[next(iter(arrays))]) > 2 * self.limit:
            self.stride *= 2
            for k in self.parts:
                whole = np.concatenate(self.parts[k])
                self.parts[k] = [whole[::2]]

    def series(self) -> Dict[str, np.ndarray]:
        return {k: np.concatenate(v) if v else np.empty(0) for k, v in self.parts.items()}


class EnergyAtStamp:
    """The cumulative energy (J) at the latest time stamp asked for.

    The live monitor stamps its estimate with its last integrated sample, so the offline energy
    to compare with is the cumulative energy at that sample. Estimates are read from the bag
    before or after the samples they cover; the answer is found when the blocks that contain
    the stamp are added, or from the last ``history`` blocks if it came late. ``value`` is
    None while unanswered, and stays None if the stamp is older than the history kept.
    """

    def __init__(self, history: int = 8) -> None:
        self.stamp: Optional[float] = None
        self.value: Optional[float] = None
        self._blocks: deque = deque(maxlen=history)   # (t, cumulative energy) per block
        self._total = 0.0
        self._finished = False

    def ask(self, stamp: float) -> None:
        """Ask for the energy at ``stamp`` (only the latest stamp asked for is kept)."""
        if self.stamp is None or stamp > self.stamp:
            self.stamp, self.value = float(stamp), None
            self._answer()

    def add(self, t: np.ndarray, steps: np.ndarray) -> None:
        """The next block's sample times and per-sample energy steps (J), in time order."""
        if t.size == 0:
            return
        cum = self._total + np.cumsum(steps)
        self._total = float(cum[-1])
        self._blocks.append((t, cum))
        self._answer()

    def finish(self) -> None:
        """End of data: a stamp after the last sample gets the total."""
        self._finished = True
        self._answer()

    def _answer(self) -> None:
        if self.stamp is None or self.value is not None or not self._blocks:
            return
        first_t, last_t = self._blocks[0][0][0], self._blocks[-1][0][-1]
        if self.stamp > last_t:
            if self._finished:
                self.value = self._total
            return
        if self.stamp < first_t and len(self._blocks) == self._blocks.maxlen:
            return                               # older than the history kept: unknown
        t = np.concatenate([b[0] for b in self._blocks])
        e = np.concatenate([b[1] for b in self._blocks])
        self.value = float(np.interp(self.stamp, t, e, left=0.0))
