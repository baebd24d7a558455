"""The model's supply side per gait cycle: what the pump pays for a trot (predict, sweep,
optimize --objective supply).

The chain of :func:`.supply.supply_chain` on the model's own states (piston velocity from the
kinematics, cylinder force from the dynamics, friction of Eq. 35), over the same quadrature as
the joint energy (:func:`.energy.cycle_quadrature`), for all four legs at their own phases: the
pump feeds them together, so load sensing's p_s(t) and fixed displacement's relief depend on
what every leg does at the same instant.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..equations.hydraulics import friction_force
from ..description.params import RobotParameters
from ..description.supply import SupplyParameters
from .chain import supply_chain


@dataclass(frozen=True)
class SupplyPrediction:
    """Supply-side energy of one cycle for a gait set (shape ``gait.shape``), J."""

    supply_mode: str
    supply_energy: np.ndarray        # the pump's hydraulic output (fixed: with the relief)
    leg_supply_energy: np.ndarray    # (..., n_legs) oil the leg's cylinders draw x p_s
    valve_loss: np.ndarray
    leakage_energy: np.ndarray
    relief_loss: np.ndarray
    shaft_energy: np.ndarray
    load_energy: np.ndarray          # signed: braking counts negative
    friction_energy: np.ndarray
    return_energy: np.ndarray
    beyond_supply_fraction: np.ndarray   # of the cycle's samples with a force beyond supply
    distance: np.ndarray
    joint_energy: np.ndarray         # the joint side's robot energy of the same cycle

    @property
    def energy_cost(self) -> np.ndarray:
        """The pump's E_cost, J/m."""
        return self.supply_energy / self.distance

    @property
    def shaft_energy_cost(self) -> np.ndarray:
        """The engine's (shaft) E_cost, J/m."""
        return self.shaft_energy / self.distance

    @property
    def hydraulic_efficiency(self) -> np.ndarray:
        """Joint energy / supply energy."""
        return self.joint_energy / self.supply_energy

    def as_dict(self) -> dict:
        """For one gait (floats)."""
        return {"supply_mode": self.supply_mode,
                "supply_energy_j": float(self.supply_energy),
                "supply_energy_cost_j_per_m": float(self.energy_cost),
                "valve_loss_j": float(self.valve_loss),
                "leakage_energy_j": float(self.leakage_energy),
                "relief_loss_j": float(self.relief_loss),
                "shaft_energy_j": float(self.shaft_energy),
                "shaft_energy_cost_j_per_m": float(self.shaft_energy_cost),
                "load_energy_j": float(self.load_energy),
                "hydraulic_efficiency": float(self.hydraulic_efficiency),
                "beyond_supply_fraction": float(self.beyond_supply_fraction)}


def cycle_supply(robot: RobotParameters, params: SupplyParameters, velocity, force, dt) -> dict:
    """Per-cycle sums of the chain over quadrature nodes: velocity and force (G, N, n_legs, n_joints)
    for every leg, dt (G, N) s. Returns arrays (G,) and ``leg_supply`` (G, n_legs)."""
    v = np.where(np.isfinite(velocity), velocity, 0.0)
    f = np.where(np.isfinite(force), force, 0.0)
    chain = supply_chain(params, v, f, friction_force(robot.friction, v))
    w = np.asarray(dt, dtype=float)
    w4 = w[..., None, None]

    def total(x):
        return np.sum(np.asarray(x) * w4, axis=(-3, -2, -1))
    return {"supply": np.sum(chain.pump_power * w, axis=-1),
            "leg_supply": np.sum((chain.supply_power * w4).sum(-1), axis=-2),
            "valve": total(chain.valve_loss),
            "leakage": total(np.broadcast_to(chain.leakage_power, v.shape)),
            "relief": np.sum(chain.relief_loss * w, axis=-1),
            "shaft": np.sum(chain.shaft_power * w, axis=-1),
            "load": total(chain.load_power), "friction": total(chain.friction_power),
            "return": total(chain.return_power),
            "beyond": np.sum(chain.beyond_supply.any((-2, -1)) * w, axis=-1) / np.sum(w, -1)}
