"""The body's forward position from odometry, kept for the last ``history`` seconds: where it
covers an interval, and how far the body went in it (interpolated inside, extrapolated at the
last velocity past the newest sample: odometry lags the cylinder samples a little)."""
from __future__ import annotations

import bisect
import math
from collections import deque
from typing import Deque

import numpy as np


class OdometryTrack:
    """Forward positions x (m) at times t (s), in time order, trimmed to ``history`` s."""

    def __init__(self, history: float) -> None:
        self.history = float(history)
        self.seen = False                   # any odometry sample ever
        self._t: Deque[float] = deque()
        self._x: Deque[float] = deque()

    def add_block(self, t, x) -> bool:
        """Positions in receive order; a non-finite pair, or a time not after every time
        before it, is ignored. True if anything was added."""
        t, x = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
        fin = np.isfinite(t) & np.isfinite(x)
        t, x = t[fin], x[fin]
        if t.size == 0:
            return False
        before = self._t[-1] if self._t else -math.inf
        ahead = np.maximum.accumulate(np.concatenate([[before], t]))[:-1]
        keep = t > ahead
        if not keep.any():
            return False
        t, x = t[keep], x[keep]
        self.seen = True
        self._t.extend(t.tolist())
        self._x.extend(x.tolist())
        return True

    def trim(self) -> None:
        """Drop what is older than ``history`` before the newest sample (after the waiting
        cycles took their distance: :meth:`..monitor.EnergyAccumulator.add_odometry_block`)."""
        oldest = self.last - self.history
        while self._t and self._t[0] < oldest:
            self._t.popleft()
            self._x.popleft()

    @property
    def first(self) -> float:
        """The oldest time held (inf when none)."""
        return self._t[0] if self._t else math.inf

    @property
    def last(self) -> float:
        """The newest time held (-inf when none)."""
        return self._t[-1] if self._t else -math.inf

    def covers(self, t0: float, t1: float) -> bool:
        """Whether the track starts by t0 and reaches to within 0.2 s of t1 (the rest is
        extrapolated at its last velocity)."""
        return len(self._t) >= 2 and self._t[0] <= t0 and self._t[-1] >= t1 - 0.2

    def position(self, t: float) -> float:
        """x at time t: interpolated, or extrapolated with the last two samples' velocity
        beyond the newest one."""
        ts, xs = self._t, self._x
        if t > ts[-1]:
            v = (xs[-1] - xs[-2]) / (ts[-1] - ts[-2])
            return xs[-1] + v * (t - ts[-1])
        # np.interp's own arithmetic at one point, found by bisection on the deque (turning
        # the whole history into arrays at every call was 8 % of a bag's analysis)
        if t <= ts[0]:
            return float(xs[0])
        j = bisect.bisect_right(ts, t) - 1          # ts[j] <= t < ts[j + 1]
        if ts[j] == t:
            return float(xs[j])
        slope = (xs[j + 1] - xs[j]) / (ts[j + 1] - ts[j])
        return float(slope * (t - ts[j]) + xs[j])
