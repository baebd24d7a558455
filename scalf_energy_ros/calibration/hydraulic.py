"""A bag's ``scalf/hydraulic_state`` (HydraulicState: the chambers' pressures and the supply's flow)
paired with the sensor path's rows of the same stamps, into the sums of the friction and leakage
fits (:mod:`scalf_energy_ros.model.identification.seals`).

:func:`read_track` reads the topic once, before the analysis; :class:`HydraulicPairs` is an
observer of the analysis (like :class:`.carried.CarriedLoad`): every block of the sensor path's
rows finds its hydraulic readings by stamp (within :data:`MATCH_TOLERANCE`). Memory is bounded:
at most :data:`MAX_READINGS` readings a bag are kept (the rest are counted and said), the friction fit
keeps only its normal equations, the leakage fit one pair of floats per reading.
"""
from __future__ import annotations

import dataclasses
import pathlib
from dataclasses import dataclass
from typing import Dict, List, Optional, Tuple

import numpy as np

from .. import topics
from ..errors import ScalfError
from ..bag.cdr import decode_all
from ..bag.reader import BagReader
from ..bag.typestore import HYDRAULIC_STATE
from ..model.description.params import RobotParameters
from ..model.identification.seals import (MIN_SAMPLES, MIN_SPEED, DirectionFit,
                                          FrictionSums, LeakageFit, config_leakage, drawn_flow,
                                          fitted_friction, physical_problem, seal_friction,
                                          solve_direction, solve_leakage)

MATCH_TOLERANCE = 1e-4     # s: a reading and a cylinder sample this close are one instant
MAX_READINGS = 300_000     # kept a bag (5 min at 1 kHz, about 60 MB); more are counted, not used
PRESSURE_SPAN = 2.0        # a chamber reads in [0, this x p_s] (absolute), else it is no reading
FLOW_SPAN = 100.0          # the supply flow reads in [0, this x pump_flow], else no reading


@dataclass
class HydraulicTrack:
    """One bag's readings in time order, in the config's actuator order."""

    t: np.ndarray                  # (M,) s, the header stamps
    pressure_a: np.ndarray         # (M, n_legs, n_joints) Pa
    pressure_b: np.ndarray
    supply_pressure: np.ndarray    # (M,) Pa (NaN: not measured)
    supply_flow: np.ndarray        # (M,) m^3/s (NaN: not measured)
    unmatched_names: int = 0       # messages whose names are not the robot's cylinders
    undecodable: int = 0
    dropped: int = 0               # beyond MAX_READINGS
    out_of_range: int = 0          # readings (a chamber's, the supply's or the flow) left out
    topic: str = ""

    @property
    def namespace(self) -> Optional[str]:
        """The robot's namespace ("/" for none)."""
        return topics.namespace_of(self.topic, topics.HYDRAULIC_STATE)


class HydraulicTopicError(ScalfError):
    """A bag whose hydraulic topic cannot be told, said in one line."""


def read_track(path: pathlib.Path, robot: RobotParameters, cylinder_topic: Optional[str]
               ) -> Optional[HydraulicTrack]:
    """The HydraulicState readings of the robot of ``cylinder_topic`` (its namespace; None:
    the bag's one HydraulicState topic); None when the bag has none.

    Raises:
        HydraulicTopicError: no ``cylinder_topic`` and several HydraulicState topics.
    """
    namespace = topics.namespace_of(cylinder_topic) if cylinder_topic else None
    wanted_topic = (topics.in_namespace(topics.HYDRAULIC_STATE, namespace)
                    if namespace is not None else None)
    seen: set = set()
    names = list(robot.actuator_names)
    shape = robot.actuator_shape
    orders: Dict[Tuple[str, ...], Optional[np.ndarray]] = {}
    blocks: List[Tuple[np.ndarray, ...]] = []    # one (t, pa, pb, ps, q) a batch
    kept = 0
    track = HydraulicTrack(np.empty(0), np.empty((0,) + shape), np.empty((0,) + shape),
                           np.empty(0), np.empty(0))
    with BagReader(path) as bag:
        if bag.listed and HYDRAULIC_STATE not in bag.listed.values():
            return None                  # metadata.yaml lists the topics: no second read
        for batch in bag.batches(lambda topic, msgtype: msgtype == HYDRAULIC_STATE
                                 and (topic == wanted_topic if wanted_topic else True)):
            seen.add(batch.topic)
            if len(seen) > 1:
                raise HydraulicTopicError(
                    f"{path}: several HydraulicState topics ({', '.join(sorted(seen))}): "
                    "give the robot's CylinderState topic with --topic")
            decoded, bad = decode_all(batch)
            track.undecodable += bad
            rows = []
            for _, msg in decoded:
                key = tuple(msg.name)
                if key not in orders:
                    orders[key] = _order(key, names, len(msg.pressure_a), len(msg.pressure_b))
                order = orders[key]
                if order is None:
                    track.unmatched_names += 1
                elif kept + len(rows) >= MAX_READINGS:
                    track.dropped += 1
                else:
                    rows.append((msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9,
                                 np.asarray(msg.pressure_a, dtype=float)[order],
                                 np.asarray(msg.pressure_b, dtype=float)[order],
                                 float(msg.supply_pressure), float(msg.supply_flow)))
            if rows:                     # a batch's readings as arrays, not objects
                t, pa, pb, ps, q = zip(*rows)
                blocks.append((np.array(t), np.array(pa).reshape((-1,) + shape),
                               np.array(pb).reshape((-1,) + shape), np.array(ps), np.array(q)))
                kept += len(rows)
    if not seen:
        return None
    track.topic = next(iter(seen))
    if blocks:
        t, pa, pb, ps, q = (np.concatenate(parts) for parts in zip(*blocks))
        order = np.argsort(t, kind="stable")
        track.t = t[order]
        pressure_span = PRESSURE_SPAN * robot.hydraulics.supply_pressure
        track.pressure_a, track.pressure_b, track.supply_pressure = (
            _within(track, v[order], 0.0, pressure_span) for v in (pa, pb, ps))
        track.supply_flow = _within(track, q[order], 0.0, FLOW_SPAN * robot.hydraulics.pump_flow)
    return track


def _within(track: HydraulicTrack, values: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """``values`` with those outside [lo, hi] (a NaN, a huge or negative reading: no
    transducer reads that) set to NaN, which no fit uses, and counted. NaN, the message's "not
    measured", is not counted."""
    with np.errstate(invalid="ignore"):
        bad = np.isinf(values) | (values < lo) | (values > hi)
    track.out_of_range += int(bad.sum())
    return np.where(bad, np.nan, values)


def _order(key: Tuple[str, ...], names: List[str], n_a: int, n_b: int) -> Optional[np.ndarray]:
    """Where each of the robot's cylinders is in a message (None: the names are not exactly the
    robot's, without repeats, or the arrays' sizes differ from the names')."""
    if len(key) != len(names) or len(set(key)) != len(key) or n_a != len(key) or n_b != len(key):
        return None
    where = {n: i for i, n in enumerate(key)}
    if set(where) != set(names):
        return None
    return np.array([where[n] for n in names])


class HydraulicPairs:
    """Observer of the analysis: the sensor path's rows paired with the track's readings."""

    def __init__(self, robot: RobotParameters, track: HydraulicTrack,
                 friction: FrictionSums) -> None:
        self.robot, self.track, self.friction = robot, track, friction
        self.supply = robot.hydraulics
        self.n_legs = len(robot.leg_names)
        self.paired = 0
        self.excess: List[np.ndarray] = []       # measured flow - cylinders' draw, m^3/s
        self.config: List[np.ndarray] = []       # the config's leakage at those samples

    def add(self, estimate, schedule) -> None:
        """One block of :class:`model.sensing.sensors.SensorEstimate` rows."""
        t = estimate.t
        tt = self.track.t
        if t.size == 0 or tt.size == 0:
            return
        right = np.minimum(np.searchsorted(tt, t), tt.size - 1)      # the nearest reading
        left = np.maximum(right - 1, 0)
        j = np.where(np.abs(tt[left] - t) <= np.abs(tt[right] - t), left, right)
        hit = np.abs(tt[j] - t) <= MATCH_TOLERANCE
        if not hit.any():
            return
        rows, j = np.flatnonzero(hit), j[hit]
        v = estimate.cylinder_velocity[rows]
        ff = seal_friction(self.supply, self.track.pressure_a[j], self.track.pressure_b[j],
                           estimate.force[rows])
        self.friction.add(v, ff)
        self.paired += int(rows.size)
        whole = np.all(np.isfinite(v), axis=(-2, -1))
        flow = self.track.supply_flow[j]
        good = whole & np.isfinite(flow)
        if good.any():
            self.excess.append(flow[good] - drawn_flow(self.supply, v[good]))
            self.config.append(config_leakage(self.supply, self.n_legs,
                                              self.track.supply_pressure[j][good]))

    def leakage_samples(self) -> Tuple[np.ndarray, np.ndarray]:
        """(excess flow, config leakage) of every paired reading, in time order."""
        if not self.excess:
            return np.empty(0), np.empty(0)
        return np.concatenate(self.excess), np.concatenate(self.config)


FRICTION_KEYS = ("robot.friction.viscous_extend", "robot.friction.coulomb_extend",
                 "robot.friction.viscous_retract", "robot.friction.coulomb_retract")
LEAKAGE_KEY = "robot.hydraulics.leakage_flow"
NO_TOPIC = (f"no {topics.HYDRAULIC_STATE} (HydraulicState: the chambers' pressures and the "
            "supply's flow) in these bags")


@dataclass
class HydraulicCalibration:
    """The friction and leakage fits over every bag, or why each was not made."""

    start: RobotParameters
    extend: Optional[DirectionFit] = None
    retract: Optional[DirectionFit] = None
    leakage: Optional[LeakageFit] = None
    friction_reason: str = NO_TOPIC
    leakage_reason: str = NO_TOPIC
    paired: int = 0
    slow: int = 0

    @property
    def friction_fitted(self) -> bool:
        return self.extend is not None and self.retract is not None

    def robot(self, robot: RobotParameters) -> RobotParameters:
        """``robot`` with the fitted friction and leakage (what was not fitted, as it is)."""
        changes = {}
        if self.friction_fitted:
            changes["friction"] = fitted_friction(robot.friction, self.extend, self.retract)
        if self.leakage is not None:
            h = robot.hydraulics
            changes["hydraulics"] = dataclasses.replace(
                h, leakage_flow=tuple(self.leakage.factor * v for v in h.leakage_flow))
        return dataclasses.replace(robot, **changes) if changes else robot

    def params(self) -> Dict[str, object]:
        """The fitted flat parameters."""
        out: Dict[str, object] = {}
        if self.friction_fitted:
            for key, value in zip(FRICTION_KEYS, (self.extend.viscous, self.extend.coulomb,
                                                  self.retract.viscous, self.retract.coulomb)):
                out[key] = round(float(value), 2)
        if self.leakage is not None:
            out[LEAKAGE_KEY] = [float(f"{self.leakage.factor * v:.4g}")
                                for v in self.start.hydraulics.leakage_flow]
        return out

    def comments(self, bags: int) -> Dict[str, str]:
        """calibrated.yaml's comment on each fitted value."""
        out = {}
        if self.friction_fitted:
            for key, fit, i in zip(FRICTION_KEYS, (self.extend, self.extend, self.retract,
                                                   self.retract), (0, 1, 0, 1)):
                start = getattr(self.start.friction, key.rsplit(".", 1)[1])
                value = fit.viscous if i == 0 else fit.coulomb
                out[key] = (f"fitted: {value:.1f} +- {fit.standard_errors[i]:.2g} (start "
                            f"{start:g}), from {fit.samples} samples' chamber pressures of "
                            f"{bags} bag(s)")
        if self.leakage is not None:
            lk = self.leakage
            out[LEAKAGE_KEY] = (f"fitted: {lk.factor:.3f} +- {lk.standard_error:.2g} x the "
                                f"start's, from the supply flow of {lk.samples} readings of "
                                f"{bags} bag(s)")
        return out

    def not_identified(self) -> Dict[str, str]:
        """What these bags did not identify, and why."""
        out = {}
        if not self.friction_fitted:
            out["robot.friction"] = self.friction_reason
        else:
            out["robot.friction.static_* and stribeck_velocity_*"] = (
                "the static term acts below about 3 Cs (20-50 mm/s), where the velocity of "
                "the lengths' line fit errs most: held at the start's (docs/calibration.md)")
        if self.leakage is None:
            out[LEAKAGE_KEY] = self.leakage_reason
        return out

    def as_dict(self) -> dict:
        def direction(fit):
            if fit is None:
                return None
            return {"viscous": fit.viscous, "coulomb": fit.coulomb,
                    "viscous_standard_error": fit.standard_errors[0],
                    "coulomb_standard_error": fit.standard_errors[1],
                    "samples": fit.samples, "residual_rms_n": fit.rms_n}
        lk = self.leakage
        return {
            "friction": {"identified": self.friction_fitted,
                         "reason": None if self.friction_fitted else self.friction_reason,
                         "extend": direction(self.extend), "retract": direction(self.retract),
                         "start": dataclass_dict(self.start.friction),
                         "samples_paired": self.paired, "samples_too_slow": self.slow},
            "leakage": {"identified": lk is not None,
                        "reason": None if lk is not None else self.leakage_reason,
                        "factor": lk.factor if lk else None,
                        "factor_standard_error": lk.standard_error if lk else None,
                        "readings": lk.samples if lk else 0,
                        "excess_flow_m3_s": lk.excess_flow_m3_s if lk else None,
                        "start_leakage_flow": list(self.start.hydraulics.leakage_flow),
                        "fitted_leakage_flow": (self.params()[LEAKAGE_KEY] if lk else None)},
        }


def dataclass_dict(obj) -> dict:
    """A frozen dataclass's fields as a dict."""
    return {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}


def fit_hydraulics(start: RobotParameters, sums: FrictionSums,
                   pairs: List[HydraulicPairs], any_track: bool) -> HydraulicCalibration:
    """The fits over every bag's pairs (``any_track``: some bag had the topic)."""
    cal = HydraulicCalibration(start)
    if not any_track:
        return cal
    cal.paired = sum(p.paired for p in pairs)
    cal.slow = sums.slow
    if not any(p.track.t.size for p in pairs):
        cal.friction_reason = cal.leakage_reason = (
            f"no {topics.HYDRAULIC_STATE} reading names exactly the robot's cylinders "
            f"({sum(p.track.unmatched_names for p in pairs)} left out)")
        return cal
    if cal.paired == 0:
        cal.friction_reason = cal.leakage_reason = (
            f"no {topics.HYDRAULIC_STATE} reading has the stamp of a cylinder sample (within "
            f"{MATCH_TOLERANCE * 1e3:g} ms): the two topics must be stamped at the same "
            "instants")
        return cal
    extend, retract = solve_direction(sums, 0), solve_direction(sums, 1)
    if extend is None or retract is None:
        cal.friction_reason = (f"too few paired samples faster than {MIN_SPEED * 1e3:g} mm/s "
                               f"(extending {int(sums.n[0])}, retracting {int(sums.n[1])}; "
                               f"{MIN_SAMPLES} each are needed)")
    else:
        problem = physical_problem(extend) or physical_problem(retract)
        if problem:
            cal.friction_reason = f"the fit is not a seal's friction: {problem}"
        else:
            cal.extend, cal.retract = extend, retract
    excess = [p.leakage_samples() for p in pairs]
    r = np.concatenate([e for e, _ in excess]) if excess else np.empty(0)
    c = np.concatenate([c for _, c in excess]) if excess else np.empty(0)
    lk = solve_leakage(r, c)
    if lk is None:
        cal.leakage_reason = (f"too few readings with a supply flow (NaN: not measured) beside "
                              f"a whole cylinder sample ({r.size}; {MIN_SAMPLES} are needed), "
                              "or a start config without leakage")
    elif lk.factor < 0 and lk.factor < -3 * (lk.standard_error or 0):
        cal.leakage_reason = (f"the supply flow is below the cylinders' draw ({lk.factor:.3g} x "
                              "the start's leakage): a flow meter of another line?")
    else:
        cal.leakage = lk
    return cal
