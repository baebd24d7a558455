"""What the pump pays: the hydraulic chain from the supply to the joint, per cylinder and sample.

SCalf's cylinders are valve controlled: every cylinder that moves draws oil from the pressure line
at the supply pressure, whether it does positive work, brakes a falling leg or moves against no
load, and its servo valve throttles the difference into heat. The paper counts the joint side
only (Eq. 34-37); this module adds the supply side. Pure numpy; every array broadcasts, the
actuator axis last (index 0 the hip cylinder, 1 the knee cylinder).

Conventions (the package's, see docs/errata.md for Eq. 44): a **force** ``f`` is positive in
tension (the cylinder pulls), the **piston velocity** ``c_dot`` is positive when the cylinder
extends. The hydraulic force that the chambers exert, positive pushing, is
``F_h = p_A A_A - p_B A_B = -f + f_f(c_dot)``: the force on the load plus the friction the seals
take (Eq. 35, ``f_f`` of the sign of ``c_dot``).

Chamber pressures are the steady state of a critically centred, symmetric servo valve on an
asymmetric cylinder (alpha = A_B / A_A):

* extending: ``p_B - p_t = alpha^2 (p_s - p_A)``, so
  ``p_A = (F_h + A_B (p_t + alpha^2 p_s)) / (A_A + alpha^2 A_B)``;
* retracting: ``p_A - p_t = (p_s - p_B) / alpha^2``, so
  ``p_B = (p_t A_A + p_s A_A / alpha^2 - F_h) / (A_A / alpha^2 + A_B)``.

At rest the extending form is used (no flow: only leakage is paid). A sample whose force is
more than p_s can give (``F_h > p_s A_A - p_t A_B`` or ``-F_h > p_s A_B - p_t A_A``), whose
meter-in chamber would need more than the supply pressure, or whose chamber would fall to 0 Pa
or below (cavitation), is **beyond supply**: counted, its powers still finite.

Flow from the supply: ``A_A c_dot`` extending, ``A_B |c_dot|`` retracting, plus each valve's
internal leakage. Power from the supply ``p_s Q`` splits, to rounding, into
``F_h c_dot`` (the load's power, signed: braking is negative, plus friction) + the meter-in loss
+ the meter-out loss + the return line's share ``p_t Q_out`` + the leakage ``p_s Q_leak``.

Supply modes (the pump):

* ``pressure_compensated`` (SCalf: a variable-displacement pump holding p_s): it delivers the flow
  drawn at p_s;
* ``fixed_displacement``: ``pump_flow`` at p_s always; what the cylinders do not draw goes over
  the relief valve (its loss);
* ``load_sensing``: p_s(t) is the highest pressure any cylinder's meter-in chamber needs plus
  ``load_sensing_margin`` (the meter-in valve drop of that cylinder), never below
  ``load_sensing_min_pressure`` nor above ``supply_pressure``; leakage scales with sqrt(p_s(t)).

The shaft power is the pump's hydraulic power divided by ``pump_efficiency``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidParameterError
from ..description.supply import SupplyParameters

@dataclass
class SupplyChain:
    """Per cylinder and sample (shape of the inputs), W and Pa; ``*_total`` per sample (the
    actuator axes summed) for the pump."""

    pressure_a: np.ndarray
    pressure_b: np.ndarray
    supply_pressure: np.ndarray      # p_s at each sample (load sensing: p_s(t)), broadcastable
    supply_flow: np.ndarray          # m^3/s drawn from the pressure line (leakage included)
    supply_power: np.ndarray         # p_s Q
    load_power: np.ndarray           # -f c_dot: what the load got, signed (braking < 0)
    friction_power: np.ndarray       # f_f c_dot >= 0
    meter_in_loss: np.ndarray
    meter_out_loss: np.ndarray
    return_power: np.ndarray         # p_t Q_out: what the return line carries away
    leakage_power: np.ndarray
    beyond_supply: np.ndarray        # bool: the force needs more than p_s, or a chamber cavitates
    pump_power: np.ndarray           # per sample: the pump's hydraulic output, W
    relief_loss: np.ndarray          # per sample: fixed_displacement's surplus over relief, W
    shaft_power: np.ndarray          # per sample: pump_power / efficiency, W
    flow_deficit: np.ndarray         # per sample: bool, the cylinders drew more than pump_flow

    @property
    def valve_loss(self) -> np.ndarray:
        """Throttling in the valves: meter-in + meter-out, W."""
        return self.meter_in_loss + self.meter_out_loss


def supply_chain(p: SupplyParameters, piston_velocity, force, friction_force) -> SupplyChain:
    """The chain for arrays of shape (..., n_legs, n_joints): the leading axes are samples (or
    gaits), the last two the robot's cylinders, which one pump feeds; see the module's doc.

    Raises:
        InvalidParameterError: arrays with fewer than two axes or a last axis other than the
            supply's cylinders per leg.
    """
    v = np.asarray(piston_velocity, dtype=float)
    f = np.asarray(force, dtype=float)
    ff = np.asarray(friction_force, dtype=float)
    per_leg = len(p.piston_diameter)
    if v.ndim < 2 or v.shape[-1] != per_leg:
        raise InvalidParameterError("piston_velocity", list(v.shape),
                                    f"must have the shape (..., n_legs, {per_leg})")
    a, b = p.piston_area, p.rod_side_area
    pt = p.return_pressure
    hydraulic = -f + ff                                   # F_h, pushing positive
    ps = supply_pressure_at(p, v, hydraulic)
    leak_flow = valve_leakage(p, ps, v.shape)
    extending = v >= 0
    pa, pb = chamber_pressures(p, v, hydraulic, ps)
    speed = np.abs(v)
    q_in = meter_in_flow(p, v)                            # into the meter-in chamber
    q_out = np.where(extending, b * speed, a * speed)     # out of the meter-out chamber
    p_in = np.where(extending, pa, pb)
    p_out = np.where(extending, pb, pa)
    moving = speed > 0
    push_limit = ps * a - pt * b                          # what p_s gives at rest
    pull_limit = ps * b - pt * a
    beyond = ((hydraulic > push_limit) | (-hydraulic > pull_limit)
              | (moving & ((p_in > ps) | (np.minimum(pa, pb) <= 0.0))))
    flow = q_in + leak_flow
    supply_power = ps * flow
    leakage = ps * leak_flow
    meter_in = (ps - p_in) * q_in
    meter_out = (p_out - pt) * q_out
    ret = pt * q_out
    load = -f * v
    friction = ff * v
    total = supply_power.sum(axis=(-2, -1))
    drawn = flow.sum(axis=(-2, -1))
    if p.supply_mode == "fixed_displacement":
        pump = np.broadcast_to(p.supply_pressure * p.pump_flow, total.shape).astype(float)
        relief = np.maximum(pump - total, 0.0)
        deficit = drawn > p.pump_flow
    else:
        pump, relief, deficit = total, np.zeros_like(total), np.zeros(total.shape, dtype=bool)
    return SupplyChain(pressure_a=pa, pressure_b=pb, supply_pressure=ps, supply_flow=flow,
                       supply_power=supply_power, load_power=load, friction_power=friction,
                       meter_in_loss=meter_in, meter_out_loss=meter_out, return_power=ret,
                       leakage_power=leakage, beyond_supply=beyond, pump_power=pump,
                       relief_loss=relief, shaft_power=pump / p.pump_efficiency,
                       flow_deficit=deficit)


def supply_pressure_at(p: SupplyParameters, v, hydraulic) -> np.ndarray:
    """p_s of each sample: the config's, or load sensing's p_s(t) (shape (..., 1, 1))."""
    if p.supply_mode == "load_sensing":
        return _load_sensing_pressure(p, v, hydraulic)[..., None, None]
    return np.asarray(p.supply_pressure, dtype=float)


def valve_leakage(p: SupplyParameters, ps, shape) -> np.ndarray:
    """Each valve's internal leakage at supply pressure ``ps``, broadcast to ``shape``, m^3/s
    (step 4: the config's value at p_s; load sensing scales it by sqrt(p_s(t) / p_s))."""
    if p.supply_mode == "load_sensing":
        return np.asarray(p.leakage_flow) * np.sqrt(ps / p.supply_pressure)
    return np.broadcast_to(np.asarray(p.leakage_flow, dtype=float), shape)


def meter_in_flow(p: SupplyParameters, v) -> np.ndarray:
    """What each cylinder draws from the pressure line (step 4, leakage apart): A_A x_p'
    extending, A_B |x_p'| retracting, m^3/s."""
    v = np.asarray(v, dtype=float)
    speed = np.abs(v)
    return np.where(v >= 0, p.piston_area * speed, p.rod_side_area * speed)


def chamber_pressures(p: SupplyParameters, v, hydraulic, ps):
    """(p_A, p_B) of hydraulic force F_h at supply pressure ``ps`` (step 2: the steady flow of a
    critically centred, symmetric servo valve on the asymmetric cylinder), Pa."""
    a, b, a2, pt = p.piston_area, p.rod_side_area, p.area_ratio ** 2, p.return_pressure
    extending = np.asarray(v) >= 0
    pa_ext = (hydraulic + b * (pt + a2 * ps)) / (a + a2 * b)
    pb_ext = pt + a2 * (ps - pa_ext)
    pb_ret = (pt * a + ps * a / a2 - hydraulic) / (a / a2 + b)
    pa_ret = pt + (ps - pb_ret) / a2
    return np.where(extending, pa_ext, pa_ret), np.where(extending, pb_ext, pb_ret)


def _load_sensing_pressure(p: SupplyParameters, v, hydraulic) -> np.ndarray:
    """p_s(t): the highest meter-in pressure any moving cylinder needs with the margin as its
    valve drop, plus the margin, within [load_sensing_min_pressure, supply_pressure]."""
    a, b, alpha = p.piston_area, p.rod_side_area, p.area_ratio
    m, pt = p.load_sensing_margin, p.return_pressure
    need_ext = (hydraulic + b * pt + alpha ** 2 * b * m) / a       # p_A with p_s = p_A + m
    need_ret = (pt * a + m * a / alpha ** 2 - hydraulic) / b       # p_B with p_s = p_B + m
    need = np.where(v >= 0, need_ext, need_ret) + m
    need = np.where(np.abs(v) > 0, need, -np.inf)
    highest = need.max(axis=(-2, -1))
    return np.clip(highest, p.load_sensing_min_pressure, p.supply_pressure)
