"""The one integration of the sensor path: the trapezoidal rule on the real time stamps.

A step into sample i is 0.5 (p_i + p_{i-1}) (t_i - t_{i-1}), and zero where sample i begins a new
segment (after a gap or a clock jump: energy is never integrated across one) and for the first
sample of a recording. Every path that turns power into energy takes its steps from here: the
batch and block paths (the live monitor's and the bag analyser's cylinders) and the supply
side on numpy arrays (:func:`trapezoid`), the JointState path one sample at a time
(:func:`trapezoid_step`). The two forms stand side by side and are tested equal
(``tests/test_integration.py``); multiplying by 0.5 is exact, so they agree to the bit.
"""
from __future__ import annotations

from typing import Optional, Sequence, Tuple

import numpy as np

# (t, segment, power) of the row before a block; None: a recording's first row
Previous = Optional[Tuple[float, int, np.ndarray]]


def trapezoid(t, segment, power, previous: Previous = None) -> Tuple[np.ndarray, Previous]:
    """The steps of a block of rows: ``t`` and ``segment`` (n,), ``power`` (n, ...).

    Returns:
        ``(steps, last)``: steps shaped like ``power``, J; ``last`` the block's last row, the
        ``previous`` of the next block (unchanged for an empty block).
    """
    t = np.asarray(t, dtype=float)
    seg = np.asarray(segment)
    power = np.asarray(power, dtype=float)
    n = t.shape[0]
    if n == 0:
        return np.zeros_like(power), previous
    if previous is None:                     # no step into the first row
        prev_t, prev_seg, prev_p = t[:1], np.array([seg[0]]), power[:1]
        first_same = False
    else:
        prev_t, prev_seg = np.array([previous[0]]), np.array([previous[1]])
        prev_p = np.asarray(previous[2], dtype=float)[None]
        first_same = True
    before_t = np.concatenate([prev_t, t[:-1]])
    before_seg = np.concatenate([prev_seg, seg[:-1]])
    before_p = np.concatenate([prev_p, power[:-1]])
    same = seg == before_seg
    if not first_same:
        same[0] = False
    half_dt = 0.5 * np.where(same, t - before_t, 0.0)
    steps = (power + before_p) * half_dt.reshape((n,) + (1,) * (power.ndim - 1))
    return steps, (float(t[-1]), seg[-1], power[-1])


def trapezoid_step(t: float, segment: int, power: Sequence[float],
                   previous: Optional[Tuple[float, int, Sequence[float]]]) -> list:
    """The step into one row (floats): the per-sample form of :func:`trapezoid`."""
    if previous is None or previous[1] != segment:
        return [0.0] * len(power)
    half_dt = 0.5 * (t - previous[0])
    return [(a + b) * half_dt for a, b in zip(power, previous[2])]
