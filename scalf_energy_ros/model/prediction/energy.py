"""Energy per gait cycle and energy cost (paper Eq. 34 and 37), vectorised over gait sets.

E = integral over one cycle of sum over joints (|tau_i theta_dot_i| + f_f(x_p,i') x_p,i') dt
(Eq. 34, summed per joint, errata). E_cost = E / distance (Eq. 37). Robot energy: 4 x RF for
the ``paper`` support model (the paper's convention, Sec. 5), the sum of the four legs for
``physical``.

The cycle integral uses the midpoint rule on segments between the instants where any leg
switches phase, so each segment's integrand is free of the force and acceleration jumps of
the phase switches and the stance/swing split is exact for every beta.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, Optional

import numpy as np

from ..equations import hydraulics
from ..description.params import Gait, RobotParameters, validate_gait, validate_support_model
from .robot_model import RobotState, robot_state
from ..equations.limits import FORCE, feasibility, force_within_limits, limit_error
from ..equations.support import distance_per_cycle, equivalent_legs
from ..description.supply import SupplyParameters
from ..supply.energy import SupplyPrediction, cycle_supply

DEFAULT_SAMPLES_PER_CYCLE = 2000


def cycle_quadrature(robot: RobotParameters, gait: Gait, samples_per_cycle: int):
    """Midpoint nodes and weights over one cycle, split at every phase switch.

    Returns:
        ``(phase, weight)``, both of shape gait.shape + (n,), weights summing to 1.
    """
    beta = np.asarray(gait.arrays().duty_cycle, dtype=float)
    offsets = np.unique(np.mod(np.asarray(robot.phase_offsets, dtype=float), 1.0))
    switches = np.concatenate([np.broadcast_to(offsets, beta.shape + offsets.shape),
                               np.mod(beta[..., None] + offsets, 1.0)], axis=-1)
    edges = np.sort(np.concatenate([np.zeros(beta.shape + (1,)), switches,
                                    np.ones(beta.shape + (1,))], axis=-1), axis=-1)
    n_seg = edges.shape[-1] - 1
    per_seg = max(1, int(np.ceil(samples_per_cycle / n_seg)))
    start, width = edges[..., :-1], np.diff(edges, axis=-1)           # (..., n_seg)
    unit = (np.arange(per_seg) + 0.5) / per_seg                        # (per_seg,)
    phase = start[..., None] + width[..., None] * unit                 # (..., n_seg, per_seg)
    weight = np.broadcast_to(width[..., None] / per_seg, phase.shape)
    shape = beta.shape + (n_seg * per_seg,)
    return phase.reshape(shape), weight.reshape(shape)


def joint_power(robot: RobotParameters, state: RobotState):
    """Mechanical |tau theta_dot| and friction f_f(x_p') x_p' power per joint (Eq. 34), W."""
    mechanical = np.abs(state.torque * state.theta_dot)
    friction = hydraulics.friction_power(robot.friction, state.cylinder_velocity)
    return mechanical, friction


@dataclass(frozen=True)
class EnergyPrediction:
    """Energy of one gait cycle for a gait or a set of gaits (shape ``gait.shape``)."""

    gait: Gait
    support_model: str
    leg_names: tuple
    reference_leg: str                    # the leg the paper's support model counts n_legs times
    joint_mechanical_energy: np.ndarray   # (..., n_legs, n_joints), J per cycle
    joint_friction_energy: np.ndarray     # (..., n_legs, n_joints), J per cycle
    leg_stance_energy: np.ndarray         # (..., n_legs), J per cycle
    leg_swing_energy: np.ndarray          # (..., n_legs), J per cycle
    stance_energy: np.ndarray             # robot, J per cycle
    swing_energy: np.ndarray              # robot, J per cycle
    distance: np.ndarray                  # m per cycle
    body_weight: float                    # M g, N
    extras: Dict[str, np.ndarray] = field(default_factory=dict)
    supply: Optional[SupplyPrediction] = None   # the pump's side, when asked for

    @property
    def leg_energy(self) -> np.ndarray:
        """(..., n_legs), J per cycle."""
        return self.leg_stance_energy + self.leg_swing_energy

    @property
    def total_energy(self) -> np.ndarray:
        """Robot energy per cycle, J."""
        return self.stance_energy + self.swing_energy

    @property
    def velocity(self) -> np.ndarray:
        """Body velocity, m/s: distance per cycle / T (= 2S/T, Eq. 38, for ``paper``)."""
        return self.distance / np.asarray(self.gait.gait_cycle, dtype=float)

    @property
    def mean_power(self) -> np.ndarray:
        """Robot mean power, W."""
        return self.total_energy / np.asarray(self.gait.gait_cycle, dtype=float)

    @property
    def energy_cost(self) -> np.ndarray:
        """E_cost (Eq. 37), J/m."""
        return self.total_energy / self.distance

    @property
    def cost_of_transport(self) -> np.ndarray:
        """Dimensionless cost of transport E_cost / (M g)."""
        return self.energy_cost / self.body_weight

    def leg(self, name: str) -> int:
        """Index of a leg by name."""
        return self.leg_names.index(name)

    def as_dict(self) -> dict:
        """Robot totals and the reference leg's share, for one gait (floats): the reference
        leg's keys are named after it (``rf_total_energy_j`` for SCalf's RF leg)."""
        rf, ref = self.leg(self.reference_leg), self.reference_leg
        out = {
            "support_model": self.support_model,
            **{k: float(v) for k, v in self.gait.as_dict().items()},
            "stance_energy_j": float(self.stance_energy),
            "swing_energy_j": float(self.swing_energy),
            "total_energy_j": float(self.total_energy),
            "energy_cost_j_per_m": float(self.energy_cost),
            "mean_power_w": float(self.mean_power),
            "velocity_m_s": float(self.velocity),
            "distance_per_cycle_m": float(self.distance),
            "cost_of_transport": float(self.cost_of_transport),
            "reference_leg": ref,
            f"{ref}_stance_energy_j": float(self.leg_stance_energy[..., rf]),
            f"{ref}_swing_energy_j": float(self.leg_swing_energy[..., rf]),
            f"{ref}_total_energy_j": float(self.leg_energy[..., rf]),
            f"{ref}_share": float(self.leg_energy[..., rf] / self.total_energy),
            "legs": {n: {"stance_energy_j": float(self.leg_stance_energy[..., i]),
                         "swing_energy_j": float(self.leg_swing_energy[..., i]),
                         "total_energy_j": float(self.leg_energy[..., i])}
                     for i, n in enumerate(self.leg_names)},
            "sum_of_legs_energy_j": float(self.leg_energy.sum(-1)),
        }
        return out


CHUNK_SAMPLES = 8_000  # gait-samples evaluated at once: bounds memory, keeps arrays in reused memory


def predict_energy(robot: RobotParameters, gait: Gait, support_model: str = "paper", *,
                   samples_per_cycle: int = DEFAULT_SAMPLES_PER_CYCLE,
                   check: bool = True, progress=None, rate=None,
                   supply: bool = False) -> EnergyPrediction:
    """Energy per cycle of the trot (Eq. 34), its split and the energy cost (Eq. 37).

    One call handles a whole set of gaits: every field of ``gait`` may be an array (the set is
    evaluated in chunks of about ``CHUNK_SAMPLES`` samples, so memory stays bounded).
    With ``check=False`` infeasible gaits (any limit of :mod:`.feasibility`, the cylinder force
    judged on this integration's own states) are not raised but come out as NaN, with
    ``extras["feasible"]`` and ``extras["reason"]`` saying which and why, and
    ``extras["peak_pull"]``/``["peak_push"]`` the largest tension/compression per joint
    (..., n_joints), N (``peak_force`` the larger of the two).
    ``progress(done, total)`` is called after every chunk of gaits; ``rate`` is the setpoint
    rate the swing must span (see :func:`.feasibility.feasibility`). With ``supply`` the result's
    ``supply`` holds what the robot's pump (``robot.hydraulics``: the supply travels inside the
    robot; another supply is another robot, ``dataclasses.replace(robot, hydraulics=...)``)
    pays per cycle (:mod:`.supply_energy`; about twice the time: every leg is evaluated).

    Raises:
        InvalidParameterError: a gait parameter is out of range.
        UnreachableError: a foot position of the trajectory is outside the workspace.
        StrokeLimitError: a cylinder would leave its stroke.
    """
    validate_gait(gait)
    validate_support_model(support_model)
    return predict_valid(robot, gait, support_model, samples_per_cycle=samples_per_cycle,
                         check=check, progress=progress, rate=rate, supply=supply)


def predict_valid(robot: RobotParameters, gait: Gait, support_model: str, *,
                  samples_per_cycle: int = DEFAULT_SAMPLES_PER_CYCLE, check: bool = True,
                  progress=None, rate=None,
                  supply: bool = False) -> EnergyPrediction:
    """:func:`predict_energy` of a gait already validated where it entered the program
    (:func:`.params.validate_gait`, :func:`.params.validate_support_model`): the rest of the
    one integration, without validating again."""
    if not isinstance(supply, (bool, np.bool_)):
        raise TypeError("supply is true or false: the pump is the robot's (robot.hydraulics)")
    hydraulics = robot.hydraulics if supply else None
    if samples_per_cycle < 8:
        from ..errors import InvalidParameterError
        raise InvalidParameterError("samples_per_cycle", samples_per_cycle, "must be >= 8")
    gait = gait.arrays()
    feasible, reason = feasibility(robot, gait, rate=rate, support_model=support_model)
    if check and not np.all(feasible):                 # a kinematic limit: no integration
        raise _first_error(robot, gait, support_model, rate, feasible, reason)
    shape = gait.shape
    flat = Gait(*(np.ravel(v) for v in gait.as_dict().values()))
    n = max(1, int(np.prod(shape, dtype=int)))
    step = max(1, CHUNK_SAMPLES // max(1, samples_per_cycle))
    parts = []
    for i in range(0, n, step):
        parts.append(_integrate(robot, Gait(*(v[i:i + step] for v in flat.as_dict().values())),
                                support_model, samples_per_cycle, hydraulics))
        if progress is not None:
            progress(min(n, i + step), n)
    merged = {k: np.concatenate([p[k] for p in parts], axis=0).reshape(shape + parts[0][k].shape[1:])
              for k in parts[0]}
    peak_pull, peak_push = merged.pop("peak_pull"), merged.pop("peak_push")
    strong = force_within_limits(robot, peak_pull, peak_push)
    reason = np.where(feasible & ~strong, FORCE, reason).astype(object)
    feasible = feasible & strong
    if check and not np.all(feasible):                 # the force limit, on these peaks
        raise _first_error(robot, gait, support_model, rate, feasible, reason,
                           peak_pull, peak_push)
    bad = ~feasible
    for key in merged:
        merged[key] = np.where(bad.reshape(bad.shape + (1,) * (merged[key].ndim - bad.ndim)),
                               np.nan, merged[key])
    rf = robot.reference_index
    leg_stance, leg_swing = merged["leg_stance"], merged["leg_swing"]
    if support_model == "paper":
        n_legs = len(robot.leg_names)
        stance_e, swing_e = n_legs * leg_stance[..., rf], n_legs * leg_swing[..., rf]
    else:
        stance_e, swing_e = leg_stance.sum(-1), leg_swing.sum(-1)
    distance = distance_per_cycle(robot, support_model, gait)
    supply_pred = None
    if hydraulics is not None:
        supply_pred = SupplyPrediction(
            supply_mode=hydraulics.supply_mode, supply_energy=merged["s_supply"],
            leg_supply_energy=merged["s_leg_supply"], valve_loss=merged["s_valve"],
            leakage_energy=merged["s_leakage"], relief_loss=merged["s_relief"],
            shaft_energy=merged["s_shaft"], load_energy=merged["s_load"],
            friction_energy=merged["s_friction"], return_energy=merged["s_return"],
            beyond_supply_fraction=merged["s_beyond"],
            distance=distance, joint_energy=stance_e + swing_e)
    return EnergyPrediction(
        supply=supply_pred,
        gait=gait, support_model=support_model, leg_names=tuple(robot.leg_names),
        reference_leg=robot.reference_leg,
        joint_mechanical_energy=merged["joint_mech"], joint_friction_energy=merged["joint_fric"],
        leg_stance_energy=leg_stance, leg_swing_energy=leg_swing,
        stance_energy=stance_e, swing_energy=swing_e,
        distance=distance, body_weight=robot.weight,
        extras={"feasible": feasible, "reason": reason, "peak_pull": peak_pull,
                "peak_push": peak_push, "peak_force": np.maximum(peak_pull, peak_push)})


def _first_error(robot: RobotParameters, gait: Gait, support_model: str, rate, feasible,
                 reason, peak_pull=None, peak_push=None) -> Exception:
    """The error of the first infeasible gait of a set (:func:`.limits.limit_error`)."""
    idx = tuple(np.argwhere(~np.atleast_1d(feasible))[0]) if np.ndim(feasible) else ()
    values = tuple(float(np.asarray(v)[idx]) for v in gait.as_dict().values())
    peaks = ({} if peak_pull is None else
             {"peak_pull": np.asarray(peak_pull)[idx], "peak_push": np.asarray(peak_push)[idx]})
    return limit_error(robot, values, str(np.asarray(reason)[idx]), support_model, rate, **peaks)


def _integrate(robot: RobotParameters, gait: Gait, support_model: str, samples_per_cycle: int,
               supply: Optional[SupplyParameters] = None):
    """Per-leg and per-joint energies of one chunk of gaits (1-D gait fields); with ``supply``
    also the supply side (``s_*``), over every leg at its own phase."""
    phase, weight = cycle_quadrature(robot, gait, samples_per_cycle)
    reps, mapping = equivalent_legs(robot)
    with np.errstate(invalid="ignore", divide="ignore"):
        # the pump's side needs every leg at its own phase: evaluated once, the
        # representatives taken from it
        every = (robot_state(robot, gait, phase, support_model, check=False)
                 if supply is not None else None)
        state = (every.of_legs(reps) if every is not None else
                 robot_state(robot, gait, phase, support_model, legs=reps, check=False))
        mechanical, friction = joint_power(robot, state)
    dt = weight[..., None] * np.asarray(gait.gait_cycle)[..., None, None]   # (G, N, 1), s
    stance = state.stance
    leg_power = (mechanical + friction).sum(-1)                              # (G, N, legs)
    out = {"leg_stance": np.sum(leg_power * stance * dt, axis=-2),
           "leg_swing": np.sum(leg_power * ~stance * dt, axis=-2),
           "joint_mech": np.sum(mechanical * dt[..., None], axis=-3),
           "joint_fric": np.sum(friction * dt[..., None], axis=-3)}
    # every leg takes the energy of its representative (LF = RF, RH = LH in a trot)
    out = {k: v[:, mapping] for k, v in out.items()}
    force = state.cylinder_force                       # tension positive; NaN: beyond the limit
    unknown = np.isnan(force)
    out["peak_pull"] = np.where(unknown, np.inf, force).max(axis=(-3, -2))    # (G, n_joints)
    out["peak_push"] = np.where(unknown, np.inf, -force).max(axis=(-3, -2))
    if every is not None:
        sums = cycle_supply(robot, supply, every.cylinder_velocity, every.cylinder_force,
                            dt[..., 0])
        out.update({f"s_{k}": v for k, v in sums.items()})
    return out
