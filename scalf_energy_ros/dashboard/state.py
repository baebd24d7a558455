"""What the dashboard shows: the latest of the package's topics, and their recent history.

Pure Python (no ROS, no web server): the node feeds it the messages as plain values, the server
asks it for a frame, a JSON-ready dict, at the page's update rate. Every series is bounded, by
time (the last ``window`` seconds of the estimates' stamps) and by count, so a run of any length
holds the same memory. Thread-safe: the node's executor writes, the server's loop reads.
"""
from __future__ import annotations

import math
import threading
from collections import deque
from typing import Deque, Dict, List, Optional, Sequence

WINDOW_S = 20.0              # the power plot's span, s
MAX_POINTS = 4000            # per series: 20 s at 200 estimates a second
MAX_TRIALS = 1000            # the optimizer's convergence plot keeps its last trials
MAX_TEXT = 200               # characters of any name or diagnostic text shown

# EnergyEstimate scalars the page shows (the message's own names and units)
ESTIMATE_FIELDS = ("total_power", "energy", "distance", "distance_source", "energy_cost",
                   "energy_cost_since_start", "predicted_energy_cost", "energy_cost_ratio",
                   "mean_power", "cost_of_transport", "cycles_completed", "samples_used",
                   "samples_rejected", "gaps", "supply_mode", "supply_power", "shaft_power",
                   "supply_energy", "supply_energy_cost", "predicted_supply_energy_cost",
                   "hydraulic_efficiency", "samples_beyond_supply")
GAIT_FIELDS = ("step_length", "gait_cycle", "step_height", "standing_height", "duty_cycle",
               "velocity", "support_model")


def _clean(value):
    """A JSON-safe value: finite numbers, short strings, None for NaN or infinity."""
    if isinstance(value, bool) or value is None:
        return value
    if isinstance(value, (int, float)):
        value = float(value) if isinstance(value, float) else int(value)
        return value if not isinstance(value, float) or math.isfinite(value) else None
    return str(value)[:MAX_TEXT]


class DashboardState:
    """The latest estimate, gait, optimizer state and diagnostics, and the recent series."""

    def __init__(self, namespace: str = "/", window: float = WINDOW_S) -> None:
        self.namespace = namespace or "/"
        self.window = float(window)
        self._lock = threading.Lock()
        self._estimate: Optional[dict] = None
        self._legs: List[str] = []
        self._power: Deque[tuple] = deque(maxlen=MAX_POINTS)     # (t, [leg powers W])
        self._cost: Deque[tuple] = deque(maxlen=MAX_POINTS)      # (t, cost, predicted)
        self._gait: Optional[dict] = None
        self._optimizer: Optional[dict] = None
        self._trials: Deque[tuple] = deque(maxlen=MAX_TRIALS)    # (trial, cost, counts)
        self._diagnostics: Dict[str, dict] = {}
        self.estimates = 0

    # -- the node's side ---------------------------------------------------------------------
    def add_estimate(self, stamp: float, fields: Dict[str, object], legs: Sequence[str],
                     leg_power: Sequence[float], leg_energy: Sequence[float]) -> None:
        """One EnergyEstimate: its stamp (s), the scalars of ``ESTIMATE_FIELDS``, the legs'
        names, latest total powers (W) and energies since start (J)."""
        if not math.isfinite(stamp):
            return
        legs = [str(n)[:MAX_TEXT] for n in legs][:16]
        power = [_clean(p) for p in list(leg_power)[:len(legs)]]
        with self._lock:
            self.estimates += 1
            if legs != self._legs or (self._power and stamp < self._power[-1][0]):
                self._power.clear()        # another robot, or its clock went back: start over
                self._cost.clear()
            self._legs = legs
            self._estimate = {"stamp": stamp, **{k: _clean(fields.get(k)) for k in ESTIMATE_FIELDS},
                              "leg_energy": [_clean(e) for e in list(leg_energy)[:len(legs)]],
                              "leg_power": power}
            self._power.append((stamp, power))
            self._cost.append((stamp, _clean(fields.get("energy_cost")),
                               _clean(fields.get("predicted_energy_cost"))))
            while self._power and self._power[0][0] < stamp - self.window:
                self._power.popleft()
            while self._cost and self._cost[0][0] < stamp - self.window:
                self._cost.popleft()

    def set_gait(self, fields: Dict[str, object]) -> None:
        """The gait in force (GaitParameters)."""
        with self._lock:
            self._gait = {k: _clean(fields.get(k)) for k in GAIT_FIELDS}

    def set_optimizer(self, fields: Dict[str, object], best_gait: Optional[dict]) -> None:
        """The energy_optimizer's state (OptimizerState); a new trial's measurement joins the
        convergence series."""
        clean = {k: _clean(v) for k, v in fields.items()}
        with self._lock:
            self._optimizer = {**clean, "best": best_gait}
            trial, cost = clean.get("trial"), clean.get("measured_energy_cost")
            if trial and cost and (not self._trials or self._trials[-1][0] != trial):
                self._trials.append((trial, cost, bool(clean.get("measurement_counts"))))

    def set_diagnostic(self, name: str, level: int, message: str,
                       values: Dict[str, str]) -> None:
        """One DiagnosticStatus of this robot's nodes (by name: the latest of each)."""
        with self._lock:
            if len(self._diagnostics) >= 64 and name not in self._diagnostics:
                return
            self._diagnostics[str(name)[:MAX_TEXT]] = {
                "level": int(level), "message": str(message)[:MAX_TEXT],
                "values": {str(k)[:MAX_TEXT]: str(v)[:MAX_TEXT]
                           for k, v in list(values.items())[:32]}}

    # -- the server's side -------------------------------------------------------------------
    def frame(self) -> dict:
        """Everything the page draws, JSON-ready; the series relative to the latest stamp."""
        with self._lock:
            latest = self._power[-1][0] if self._power else 0.0
            return {
                "namespace": self.namespace,
                "estimates": self.estimates,
                "estimate": self._estimate,
                "legs": list(self._legs),
                "power": {"t": [round(t - latest, 4) for t, _ in self._power],
                          "legs": [[p[i] if i < len(p) else None for _, p in self._power]
                                   for i in range(len(self._legs))]},
                "cost": {"t": [round(t - latest, 4) for t, _, _ in self._cost],
                         "measured": [c for _, c, _ in self._cost],
                         "model": [m for _, _, m in self._cost]},
                "gait": self._gait,
                "optimizer": self._optimizer,
                "trials": {"trial": [t for t, _, _ in self._trials],
                           "cost": [c for _, c, _ in self._trials],
                           "counts": [k for _, _, k in self._trials]},
                "diagnostics": dict(self._diagnostics),
            }
