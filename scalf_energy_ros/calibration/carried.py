"""The load the feet carry, cycle by cycle, from a bag's sensor blocks.

An observer of the bag analysis (:func:`analysis.analyze.analyze_bag` ``observers``): every
block of the sensor path's estimates goes through :func:`model.identification.ground_forces`,
and the feet's total vertical force is summed per gait cycle, keyed by the cycle's start as
the analysis' own cycles are (``schedule.cycle_of``), so the whole cycles the analysis reports
find their sums here. Memory is bounded by the cycles kept, not by the bag's length.
"""
from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..model.description.params import RobotParameters
from ..model.identification.ground_forces import ground_forces

MAX_CYCLES = 100_000   # cycle sums kept, the newest (14 h at T = 0.5 s; about 20 MB at most)


@dataclass
class CycleLoad:
    """Sums over the samples of one cycle: the feet's total vertical force and each leg's."""

    samples: int
    vertical_n: float               # sum over samples of sum over legs of f_z, N
    leg_vertical_n: np.ndarray      # (n_legs,) sum over samples of each leg's f_z, N

    @property
    def mean_vertical_force(self) -> float:
        """N."""
        return self.vertical_n / self.samples if self.samples else float("nan")


class CarriedLoad:
    """Accumulates :class:`CycleLoad` per cycle start from the analysis' sensor blocks."""

    def __init__(self, robot: RobotParameters) -> None:
        self.robot = robot
        self.cycles: "OrderedDict[float, CycleLoad]" = OrderedDict()
        self.samples_used = 0
        self.samples_skipped = 0        # no derivative yet, a gap, or before the first gait
        self._carry = None               # the last two rows of the previous block

    def add(self, estimate, schedule) -> None:
        """One block of :class:`model.sensing.sensors.SensorEstimate` rows, in time order.

        q'' is the central difference of q' (np.gradient's second-order form on uneven steps),
        so a row needs its two neighbours: the last two rows of a block are carried into the
        next one, and the blocks' boundaries (which differ between storages and chunk sizes)
        never change a number."""
        if estimate.t.size == 0:
            return
        rows = [estimate.t, estimate.segment, estimate.theta, estimate.theta_dot, estimate.torque]
        if self._carry is not None:
            rows = [np.concatenate([c, r]) for c, r in zip(self._carry, rows)]
        t, seg, theta, theta_dot, torque = rows
        self._carry = tuple(r[-2:] for r in rows)
        if t.size < 3:
            self._carry = tuple(rows)      # too few to differentiate yet: wait for more
            return
        inner = slice(1, t.size - 1)        # rows with both neighbours here
        n_inner = t.size - 2
        if schedule is None:
            self.samples_skipped += n_inner
            return
        with np.errstate(invalid="ignore", divide="ignore"):
            theta_ddot = np.gradient(theta_dot, t, axis=0)[inner]
            force = ground_forces(self.robot, theta[inner], theta_dot[inner], theta_ddot,
                                  torque[inner])
        fz = force[..., 1]                                    # (n, n_legs)
        seg = np.asarray(seg)
        same = (seg[:-2] == seg[1:-1]) & (seg[2:] == seg[1:-1])   # no gap beside the row
        ok = same & np.all(np.isfinite(fz), axis=-1)
        self.samples_skipped += int((~ok).sum())
        if not ok.any():
            return
        t, fz = t[inner][ok], fz[ok]
        _, _, c0, _ = schedule.cycle_of(t)
        starts, first = np.unique(c0, return_index=True)
        order = np.argsort(first)                              # time order of the cycles
        inverse = np.searchsorted(starts, c0)
        counts = np.bincount(inverse, minlength=starts.size)
        leg_sums = np.stack([np.bincount(inverse, weights=fz[:, i], minlength=starts.size)
                             for i in range(fz.shape[1])], axis=-1)
        for j in order:
            key = float(starts[j])
            load = self.cycles.get(key)
            if load is None:
                load = self.cycles[key] = CycleLoad(0, 0.0, np.zeros(fz.shape[1]))
                if len(self.cycles) > MAX_CYCLES:
                    self.cycles.popitem(last=False)
            load.samples += int(counts[j])
            load.leg_vertical_n = load.leg_vertical_n + leg_sums[j]
            load.vertical_n += float(leg_sums[j].sum())
        self.samples_used += int(t.size)

    def of_cycle(self, start: float) -> Optional[CycleLoad]:
        """The sums of the cycle that starts at ``start`` (a whole cycle's ``start``)."""
        return self.cycles.get(float(start))
