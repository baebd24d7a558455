"""The gait cycle under way: its energy by phase and leg, its supply side, and whether it is
whole (monitored from its start to its end without a gap). A step (t_prev, t] belongs to the
cycle and phase of its end t (the gait schedule's ``cycle_of`` and ``stance_flags``)."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, List, Optional

import numpy as np


@dataclass
class CycleRecord:
    """Energy of one gait cycle (robot = sum over all actuators)."""

    start: float
    end: float
    stance_energy: float = 0.0
    swing_energy: float = 0.0
    leg_energy: np.ndarray = field(default_factory=lambda: np.zeros(0))   # per leg, J
    samples: int = 0
    whole: bool = True
    distance: float = 0.0
    distance_source: str = ""
    # the supply side over the same steps: per leg (n_legs,) J by channel, the pump's J
    supply: Dict[str, np.ndarray] = field(default_factory=dict)
    pump: Dict[str, float] = field(default_factory=dict)
    beyond_supply: int = 0

    @property
    def total_energy(self) -> float:
        """J."""
        return self.stance_energy + self.swing_energy

    @property
    def supply_energy(self) -> float:
        """What the pump delivered over the cycle (hydraulic), J; 0 without cylinders."""
        return float(self.pump.get("pump", 0.0))


class CycleTracker:
    """Accounts blocks of steps into the cycle under way; hands on each cycle that closes."""

    def __init__(self) -> None:
        self.cycle: Optional[CycleRecord] = None
        self._key = None                 # (segment begin, cycle number) of the cycle under way

    def account(self, schedule, t, new_run, stance_energy, swing_energy, leg_step,
                supply=None) -> List[CycleRecord]:
        """Rows t (n,) with ``new_run`` (a gap before the row), their stance and swing energy
        (n,), per leg (n, n_legs) and supply steps (None: none): the whole cycles closed."""
        n = t.size
        closed: List[CycleRecord] = []
        k, num, c0, c1 = schedule.cycle_of(t)
        begins = np.array([sg.begin for sg in schedule.segments])[k]
        change = np.flatnonzero(np.r_[True, (num[1:] != num[:-1]) | (begins[1:] != begins[:-1])])
        # every group's sums in one pass a quantity (a sum a group and channel was a third of
        # the cycle bookkeeping of a bag's analysis)
        st_g = np.add.reduceat(stance_energy, change)
        sw_g = np.add.reduceat(swing_energy, change)
        leg_g = np.add.reduceat(leg_step, change, axis=0)
        gaps_g = np.add.reduceat(new_run.astype(np.int64), change)   # gaps in each group
        if supply is not None:
            act_g = {ch: np.add.reduceat(v, change, axis=0).sum(2)
                     for ch, v in supply.actuator.items()}
            pump_g = {ch: np.add.reduceat(v, change) for ch, v in supply.pump.items()}
            beyond_g = np.add.reduceat(supply.beyond.astype(np.int64), change)
        for g, (a, b) in enumerate(zip(change, np.r_[change[1:], n])):   # one group per cycle
            key = (float(begins[a]), int(num[a]))
            if key != self._key:
                if new_run[a] and self.cycle is not None:
                    self.cycle.whole = False                      # it ended in a gap
                closed += self._close()
                whole = self._key is not None and not new_run[a]
                self.cycle = CycleRecord(start=float(c0[a]), end=float(c1[a]),
                                         leg_energy=np.zeros(leg_step.shape[1]), whole=whole)
                self._key = key
            elif new_run[a]:
                self.cycle.whole = False
            if gaps_g[g] - int(new_run[a]):
                self.cycle.whole = False                          # a gap inside the cycle
            c = self.cycle
            c.stance_energy += float(st_g[g])
            c.swing_energy += float(sw_g[g])
            c.leg_energy = c.leg_energy + leg_g[g]
            c.samples += int(b - a)
            if supply is not None:
                for ch, v in act_g.items():
                    c.supply[ch] = c.supply.get(ch, 0.0) + v[g]
                for ch, v in pump_g.items():
                    c.pump[ch] = c.pump.get(ch, 0.0) + float(v[g])
                c.beyond_supply += int(beyond_g[g])
        return closed

    def _close(self) -> List[CycleRecord]:
        c, self.cycle = self.cycle, None
        return [c] if c is not None and c.whole else []

    def discard(self) -> None:
        """End of data: the cycle under way never ended."""
        self.cycle = None
