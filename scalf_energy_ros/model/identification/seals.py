"""The seals' friction (Eq. 35) and the servo valves' leakage, from measured chamber pressures and
the supply's flow (``scalf-energy calibrate``; docs/calibration.md).

**Friction.** The chambers make the hydraulic force F_h = p_A A_A - p_B A_B (pushing positive);
the load cell reads the rod's force f (tension positive); the seals take the difference,
f_f = F_h + f (docs/hydraulics.md, step 1). Against the piston velocity x_p' of the sensor
path, Eq. 35 on each side of zero is linear in (B, Fc0, Fs0) once Cs is given:

    f_f = B x_p' + s Fc0 + s Fs0 exp(-|x_p'| / Cs),  s = sign(x_p')

The viscous B and Coulomb Fc0 of each direction are fitted by linear least squares; the static
term (Fs0, Cs) is held at the starting config's and subtracted. It acts below about 3 Cs (20-50
mm/s), where the sensor path's velocity, a line fit of noisy lengths, errs most: on the twin at
10 um of length noise, fitting it too gave Fs0 of -19 and +6 N for the true 20 and 30 N, and
pulled B 10-15 % low. Samples slower than :data:`MIN_SPEED` are left out for the same reason.
Only the sums of the normal equations are kept (:class:`FrictionSums`), so memory does not grow
with the bags.

**Leakage.** The flow into the pressure line is what the cylinders draw, A_A x_p' extending and
A_B |x_p'| retracting (step 4), plus every valve's leakage. The config's per-valve values are
scaled by one factor, the least squares of the measured excess flow on the config's total
leakage (the bags see only the total, not one valve's share).

Pure numpy; the bags are read by :mod:`scalf_energy_ros.calibration.hydraulic`.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np

from ..description.params import FrictionParameters
from ..description.supply import SupplyParameters
from ..supply.chain import meter_in_flow, valve_leakage

MIN_SPEED = 0.02          # m/s: slower samples are left out (the velocity's errors, below)
MIN_SAMPLES = 200         # per direction, for a friction fit
DIRECTIONS = ("extend", "retract")


def seal_friction(supply: SupplyParameters, pressure_a, pressure_b, force) -> np.ndarray:
    """f_f = p_A A_A - p_B A_B + f per cylinder, N (arrays (..., n_legs, n_joints))."""
    return (np.asarray(pressure_a) * supply.piston_area
            - np.asarray(pressure_b) * supply.rod_side_area + np.asarray(force))


def drawn_flow(supply: SupplyParameters, velocity) -> np.ndarray:
    """What the cylinders draw from the pressure line (leakage not included), m^3/s, summed over
    the last two axes (the supply chain's own rule, :func:`..supply.chain.meter_in_flow`)."""
    return meter_in_flow(supply, velocity).sum(axis=(-2, -1))


def config_leakage(supply: SupplyParameters, n_legs: int, supply_pressure) -> np.ndarray:
    """The config's total leakage at the measured supply pressures (M,), m^3/s: the chain's
    :func:`..supply.chain.valve_leakage` of every valve, summed."""
    ps = np.asarray(supply_pressure, dtype=float)[..., None, None]
    shape = ps.shape[:-2] + (n_legs, len(supply.leakage_flow))
    with np.errstate(invalid="ignore"):               # a negative reading: NaN, left out
        return np.broadcast_to(valve_leakage(supply, ps, shape), shape).sum(axis=(-2, -1))


class FrictionSums:
    """The normal equations of Eq. 35's viscous and Coulomb terms, per direction, with the
    static term held at the start's (Fs0, Cs)."""

    def __init__(self, start: FrictionParameters) -> None:
        self.start = start
        self.xtx = np.zeros((2, 2, 2))
        self.xty = np.zeros((2, 2))
        self.yty = np.zeros(2)
        self.n = np.zeros(2, dtype=np.int64)
        self.slow = 0                     # samples left out below MIN_SPEED

    def add(self, velocity, friction) -> None:
        """Samples of (x_p', f_f), any shape, NaN where unknown."""
        v = np.asarray(velocity, dtype=float).ravel()
        y = np.asarray(friction, dtype=float).ravel()
        ok = np.isfinite(v) & np.isfinite(y)
        self.slow += int((ok & (np.abs(v) < MIN_SPEED)).sum())
        ok &= np.abs(v) >= MIN_SPEED
        f = self.start
        for d, sign, static, cs in ((0, 1.0, f.static_extend, f.stribeck_velocity_extend),
                                    (1, -1.0, f.static_retract, f.stribeck_velocity_retract)):
            m = ok & ((v > 0) if sign > 0 else (v < 0))
            if not m.any():
                continue
            vd = v[m]
            yd = y[m] - sign * static * np.exp(-np.abs(vd) / cs)
            X = np.stack([vd, np.full(vd.shape, sign)], axis=-1)
            self.xtx[d] += X.T @ X
            self.xty[d] += X.T @ yd
            self.yty[d] += float(yd @ yd)
            self.n[d] += int(vd.size)


@dataclass(frozen=True)
class DirectionFit:
    """Eq. 35's viscous and Coulomb terms on one side of zero."""

    direction: str                   # "extend" (x_p' > 0) or "retract"
    samples: int
    viscous: float                   # B, N s/m
    coulomb: float                   # Fc0, N
    standard_errors: Tuple[float, float]   # of B and Fc0
    rms_n: float                     # the residual's rms, N


def solve_direction(sums: FrictionSums, d: int) -> Optional[DirectionFit]:
    """The fit of direction ``d`` (None: fewer than :data:`MIN_SAMPLES`, or singular)."""
    n = int(sums.n[d])
    if n < MIN_SAMPLES:
        return None
    try:
        b = np.linalg.solve(sums.xtx[d], sums.xty[d])
        inv = np.linalg.inv(sums.xtx[d])
    except np.linalg.LinAlgError:
        return None
    rss = max(float(sums.yty[d] - 2 * b @ sums.xty[d] + b @ sums.xtx[d] @ b), 0.0)
    sigma2 = rss / max(n - 2, 1)
    se = tuple(float(math.sqrt(max(c, 0.0) * sigma2)) for c in np.diag(inv))
    return DirectionFit(DIRECTIONS[d], n, float(b[0]), float(b[1]), se, math.sqrt(rss / n))


def fitted_friction(start: FrictionParameters, extend: DirectionFit,
                    retract: DirectionFit) -> FrictionParameters:
    """The start's friction with both directions' fitted viscous and Coulomb terms."""
    return dataclasses.replace(start, viscous_extend=extend.viscous,
                               coulomb_extend=extend.coulomb, viscous_retract=retract.viscous,
                               coulomb_retract=retract.coulomb)


def physical_problem(fit: DirectionFit) -> Optional[str]:
    """Why a direction's fit is not a seal's friction (None if it is): a negative viscous or
    Coulomb term beyond three standard errors."""
    for name, value, se in (("viscous", fit.viscous, fit.standard_errors[0]),
                            ("Coulomb", fit.coulomb, fit.standard_errors[1])):
        if value < -3 * se:
            return f"the {fit.direction} side's {name} term came out negative ({value:.3g})"
    return None


@dataclass(frozen=True)
class LeakageFit:
    """The factor on the config's leakage that the measured supply flow gives."""

    samples: int
    factor: float                   # fitted / config
    standard_error: float           # of the factor (batch means)
    excess_flow_m3_s: float         # mean measured flow beyond the cylinders' draw
    config_flow_m3_s: float         # mean config leakage over the same samples


def solve_leakage(excess, config_total, batch: int = 100) -> Optional[LeakageFit]:
    """Least squares of the factor k in excess = k config_total; its standard error from the
    spread of batch means of ``batch`` consecutive samples (they are not independent)."""
    r = np.asarray(excess, dtype=float)
    c = np.asarray(config_total, dtype=float)
    ok = np.isfinite(r) & np.isfinite(c)
    r, c = r[ok], c[ok]
    if r.size < MIN_SAMPLES or not np.any(c > 0):
        return None
    k = float(np.sum(r * c) / np.sum(c * c))
    nb = r.size // batch
    if nb >= 2:
        rb = r[:nb * batch].reshape(nb, batch).mean(axis=1)
        cb = c[:nb * batch].reshape(nb, batch).mean(axis=1)
        ks = rb / cb
        se = float(np.std(ks, ddof=1) / math.sqrt(nb))
    else:
        se = math.nan
    return LeakageFit(int(r.size), k, se, float(r.mean()), float(c.mean()))
