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
    # the step into row i is (p_i + p_i-1) * (0.5 * dt_i), written row 0 apart (its row before
    # is the previous block's) so that no array is stacked: the same operations, the same bits
    half_dt = 0.5 * np.where(seg[1:] == seg[:-1], t[1:] - t[:-1], 0.0)
    steps = np.empty(power.shape)
    shape = (n - 1,) + (1,) * (power.ndim - 1)
    np.multiply(power[1:] + power[:-1], half_dt.reshape(shape), out=steps[1:])
    if previous is None or previous[1] != seg[0]:     # a recording's first row, or a new segment
        steps[0] = 0.0
    else:
        steps[0] = (power[0] + np.asarray(previous[2], dtype=float)) * (
            0.5 * (t[0] - previous[0]))
    return steps, (float(t[-1]), seg[-1], power[-1])


def trapezoid_step(t: float, segment: int, power: Sequence[float],
                   previous: Optional[Tuple[float, int, Sequence[float]]]) -> list:
    """The step into one row (floats): the per-sample form of :func:`trapezoid`."""
    if previous is None or previous[1] != segment:
        return [0.0] * len(power)
    half_dt = 0.5 * (t - previous[0])
    return [(a + b) * half_dt for a, b in zip(power, previous[2])]
