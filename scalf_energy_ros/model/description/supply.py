"""The hydraulic supply as the robot description gives it (config ``robot.hydraulics.*``): the
pump's mode and pressures, the cylinders' areas and leakage, and the rules every supply meets.
What the supply costs is :mod:`..supply.chain` (docs/hydraulics.md)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Tuple

import numpy as np

from ..errors import InvalidParameterError

# the fields with one value per joint's cylinder (the rest: the one pump's)
PER_JOINT_FIELDS = ("piston_diameter", "rod_diameter", "leakage_flow")
SUPPLY_MODES = ("pressure_compensated", "fixed_displacement", "load_sensing")


@dataclass(frozen=True)
class SupplyParameters:
    """The hydraulic supply and the cylinders' areas (config ``robot.hydraulics.*``, SI; the
    values live there only: no field has a default)."""

    supply_mode: str
    supply_pressure: float                          # p_s, Pa
    return_pressure: float                          # p_t, Pa
    piston_diameter: Tuple[float, ...]              # bore per joint's cylinder, m
    rod_diameter: Tuple[float, ...]                 # m
    leakage_flow: Tuple[float, ...]                 # per valve at p_s, m^3/s
    pump_flow: float                                # fixed_displacement, m^3/s
    load_sensing_margin: float                      # Pa
    load_sensing_min_pressure: float                # Pa
    pump_efficiency: float

    def __post_init__(self) -> None:
        validate_supply(self)

    @property
    def piston_area(self) -> np.ndarray:
        """A_A, the piston side, m^2 (per cylinder kind)."""
        return np.pi / 4.0 * np.asarray(self.piston_diameter, dtype=float) ** 2

    @property
    def rod_side_area(self) -> np.ndarray:
        """A_B, the annulus on the rod side, m^2."""
        d, r = (np.asarray(v, dtype=float) for v in (self.piston_diameter, self.rod_diameter))
        return np.pi / 4.0 * (d ** 2 - r ** 2)

    @property
    def area_ratio(self) -> np.ndarray:
        """alpha = A_B / A_A."""
        return self.rod_side_area / self.piston_area

    def force_limits(self) -> Tuple[np.ndarray, np.ndarray]:
        """(push, pull) the supply can give at rest, N, positive: p_s A_A - p_t A_B and
        p_s A_B - p_t A_A (the package's compression and tension limits)."""
        ps, pt = self.supply_pressure, self.return_pressure
        a, b = self.piston_area, self.rod_side_area
        return ps * a - pt * b, ps * b - pt * a


def validate_supply(p: SupplyParameters) -> None:
    """The rules every supply must meet.

    Raises:
        InvalidParameterError: an unknown mode, a pressure <= 0 or p_t >= p_s, a rod as wide as
            the piston or wider, a negative leakage or pump flow, an efficiency outside (0, 1].
    """
    if p.supply_mode not in SUPPLY_MODES:
        raise InvalidParameterError("robot.hydraulics.supply_mode", p.supply_mode,
                                    f"must be one of {', '.join(SUPPLY_MODES)}")
    for name in ("supply_pressure", "return_pressure", "load_sensing_min_pressure"):
        value = float(getattr(p, name))
        if not (np.isfinite(value) and value > 0):
            raise InvalidParameterError(f"robot.hydraulics.{name}", value, "must be a pressure > 0 Pa")
    if not p.return_pressure < p.supply_pressure:
        raise InvalidParameterError("robot.hydraulics.return_pressure", p.return_pressure,
                                    f"must be below the supply pressure {p.supply_pressure:g} Pa")
    if not (np.isfinite(p.load_sensing_margin) and p.load_sensing_margin >= 0):
        raise InvalidParameterError("robot.hydraulics.load_sensing_margin", p.load_sensing_margin,
                                    "must be a pressure >= 0 Pa")
    bore, rod = (np.asarray(v, dtype=float) for v in (p.piston_diameter, p.rod_diameter))
    if bore.ndim != 1 or not bore.size or rod.shape != bore.shape \
            or np.shape(p.leakage_flow) != bore.shape:
        raise InvalidParameterError("robot.hydraulics", "", "piston_diameter, rod_diameter and "
                                    "leakage_flow need one value per joint")
    if not (np.all(np.isfinite(bore)) and np.all(bore > 0)):
        raise InvalidParameterError("robot.hydraulics.piston_diameter", [float(x) for x in bore], "must be > 0 m")
    if not (np.all(np.isfinite(rod)) and np.all(rod >= 0) and np.all(rod < bore)):
        raise InvalidParameterError("robot.hydraulics.rod_diameter", [float(x) for x in rod],
                                    "must be >= 0 m and narrower than the piston")
    leak = np.asarray(p.leakage_flow, dtype=float)
    if not (np.all(np.isfinite(leak)) and np.all(leak >= 0)):
        raise InvalidParameterError("robot.hydraulics.leakage_flow", [float(x) for x in leak], "must be >= 0 m^3/s")
    if not (np.isfinite(p.pump_flow) and p.pump_flow >= 0):
        raise InvalidParameterError("robot.hydraulics.pump_flow", p.pump_flow, "must be >= 0 m^3/s")
    pull = p.supply_pressure * np.pi / 4 * (bore ** 2 - rod ** 2) - p.return_pressure * np.pi / 4 * bore ** 2
    if not np.all(pull > 0):
        raise InvalidParameterError("robot.hydraulics.rod_diameter", [float(x) for x in rod],
                                    "leaves a rod-side area on which the supply cannot pull "
                                    "against the return pressure (p_s A_B <= p_t A_A)")
    if not (np.isfinite(p.pump_efficiency) and 0 < p.pump_efficiency <= 1):
        raise InvalidParameterError("robot.hydraulics.pump_efficiency", p.pump_efficiency,
                                    "must lie in (0, 1]")
