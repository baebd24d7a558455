"""The supply side of the sensor path: the rows the joint side emits -> what the pump paid.

The live monitor and the bag analyser both hand their final sensor rows (times, segments,
piston velocities from the derivative of Eq. 43, measured forces) to a :class:`SupplyIntegrator`
in blocks; it evaluates :func:`.supply.supply_chain` on the block, adds the friction force of
Eq. 35 at the same velocity, and integrates every power by the same trapezoid as the joint
energy (``(p_i + p_i-1) * (dt / 2)``, never across a gap), carrying the last row across blocks.
Blocks of any size give the same steps, so live and offline agree by construction.

A row without a derivative (a segment of one sample) is taken at rest: it draws the valves'
leakage only (it has no trapezoid step on either side anyway).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, Optional

import numpy as np

from ..equations.hydraulics import friction_force
from .integration import trapezoid
from ..description.params import RobotParameters
from ..description.supply import SupplyParameters
from ..supply.chain import supply_chain

# per actuator (n, n_legs, n_joints) and per sample (n,) powers, integrated as energies
# (load = load_positive - braking: the work done on the load, and the work the load did on a
# cylinder that brakes it, which the supply paid for and never got back)
ACTUATOR_CHANNELS = ("supply", "valve", "leakage", "load", "load_positive", "braking",
                     "friction", "return")
PUMP_CHANNELS = ("pump", "relief", "shaft")


@dataclass
class SupplySteps:
    """Trapezoid energy of each step (i-1, i] of a block of rows, J, and what was beyond."""

    actuator: Dict[str, np.ndarray]     # channel -> (n, n_legs, n_joints)
    pump: Dict[str, np.ndarray]         # channel -> (n,)
    beyond: np.ndarray                  # (n,) bool: some cylinder's force beyond the supply
    power: Dict[str, np.ndarray] = field(default_factory=dict)   # the block's powers, W

    def __len__(self) -> int:
        return int(self.beyond.shape[0])


class SupplyIntegrator:
    """Supply-side energy of a stream of sensor rows fed in blocks (see the module's doc)."""

    def __init__(self, robot: RobotParameters,
                 params: Optional[SupplyParameters] = None) -> None:
        self.robot = robot
        self.params = params if params is not None else robot.hydraulics
        self._prev = None            # (t, segment, {channel: power}) of the last row
        self.last_power: Dict[str, np.ndarray] = {}
        self.last_pressure = float(self.params.supply_pressure)   # p_s of the last row, Pa

    def steps(self, t, segment, cylinder_velocity, force, friction=None) -> SupplySteps:
        """The steps of a block: t (n,), segment (n,), velocity and force (n, n_legs, n_joints);
        ``friction`` the seals' force f_f at those velocities (Eq. 35, 0 where the velocity is
        unknown) where the joint side has it already (:func:`.sensors.sample_powers`)."""
        t = np.asarray(t, dtype=float)
        seg = np.asarray(segment)
        v = np.asarray(cylinder_velocity, dtype=float)
        v = np.where(np.isfinite(v), v, 0.0)
        f = np.asarray(force, dtype=float)
        if friction is None:
            friction = friction_force(self.robot.friction, v)
        chain = supply_chain(self.params, v, f, friction)
        power = {"supply": chain.supply_power, "valve": chain.valve_loss,
                 "leakage": np.broadcast_to(chain.leakage_power, v.shape),
                 "load": chain.load_power, "load_positive": np.maximum(chain.load_power, 0.0),
                 "braking": np.maximum(-chain.load_power, 0.0), "friction": chain.friction_power,
                 "return": chain.return_power, "pump": chain.pump_power,
                 "relief": chain.relief_loss, "shaft": chain.shaft_power}
        n = t.shape[0]
        if n == 0:
            empty = {k: np.zeros((0,) + np.shape(p)[1:]) for k, p in power.items()}
            return SupplySteps({k: empty[k] for k in ACTUATOR_CHANNELS},
                               {k: empty[k] for k in PUMP_CHANNELS}, np.zeros(0, bool))
        prev = self._prev
        steps = {key: trapezoid(t, seg, p, None if prev is None else (prev[0], prev[1],
                                                                      prev[2][key]))[0]
                 for key, p in power.items()}
        self._prev = (float(t[-1]), seg[-1], {k: p[-1] for k, p in power.items()})
        self.last_power = self._prev[2]
        self.last_pressure = float(np.ravel(chain.supply_pressure)[-1])   # load sensing: p_s(t)
        beyond = chain.beyond_supply.reshape(n, -1).any(-1)
        return SupplySteps({k: steps[k] for k in ACTUATOR_CHANNELS},
                           {k: steps[k] for k in PUMP_CHANNELS}, beyond, power)
