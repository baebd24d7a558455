"""Decoded CylinderState groups to the robot's order: one rule for the live monitor and the bag.

A group is the messages of one layout (:class:`.wire.CylinderArrays`). Its names are matched
to the robot's actuators by name (:class:`.names.NameMap`); a group that cannot be used is
rejected whole and counted by reason. What remains comes out as one block in log (arrival)
order, as the monitor would have heard it.
"""
from __future__ import annotations

from typing import Dict, Optional, Sequence, Tuple

import numpy as np

from ..model.description.params import RobotParameters
from .names import NameMap, NameTally, SampleError


class CylinderIntake:
    """Names matched, rejections counted: the step between decoding and the sensor path."""

    def __init__(self, robot: RobotParameters) -> None:
        self.names = NameMap(robot.actuator_names, len(robot.leg_names))
        self.shape = (-1,) + tuple(robot.actuator_shape)
        self.rejections: Dict[str, int] = {}
        self.unknown_names = NameTally()        # names the robot does not have (ignored)
        self.silent_names = NameTally()         # the robot's cylinders samples lacked
        self.name_problem: Optional[dict] = None   # the first names that did not fit the robot

    def reject(self, reason: str, n: int = 1) -> None:
        """Count ``n`` samples that cannot be used."""
        self.rejections[reason] = self.rejections.get(reason, 0) + n

    @property
    def rejected(self) -> int:
        """Samples rejected here."""
        return sum(self.rejections.values())

    def match(self, names: Sequence[str], n: int = 1) -> Tuple[Optional[np.ndarray], str]:
        """``(indices into the message's arrays in the robot's order, "")``, or ``(None,
        reason)`` with the ``n`` samples of these names rejected and counted (the one name
        rule of every path: the bag's groups, the monitor's blocks, one sample given as
        arrays)."""
        try:
            idx, unknown = self.names.order(names)
        except SampleError as exc:
            self.reject(exc.reason, n)
            self.silent_names.update(exc.names)
            if self.name_problem is None:
                self.name_problem = {"reason": exc.reason, "detail": exc.detail[:300],
                                     "bag_names": [str(x)[:64] for x in list(names)[:16]]}
            return None, exc.reason
        self.unknown_names.update(unknown)
        return idx, ""

    def order(self, groups: Sequence) -> Optional[Tuple[np.ndarray, ...]]:
        """``(stamp, length, force, log_time)`` of the usable groups' samples, lengths and
        forces shaped (n, n_legs, n_joints) in the robot's order, sorted by log time (stable);
        None if no sample is usable."""
        out = []
        for g in groups:
            if len(g.stamp) == 0:
                continue
            if g.reason:
                self.reject(g.reason, len(g.stamp))
                continue
            idx, _ = self.match(g.names, len(g.stamp))
            if idx is None:
                continue
            out.append((g.stamp, g.length[:, idx].reshape(self.shape),
                        g.force[:, idx].reshape(self.shape), g.log_time))
        if not out:
            return None
        joined = out[0] if len(out) == 1 else tuple(np.concatenate([o[k] for o in out])
                                                    for k in range(4))
        log = joined[3]
        if log.size > 1 and not (log[1:] >= log[:-1]).all():
            srt = np.argsort(log, kind="stable")
            joined = tuple(a[srt] for a in joined)
        return joined
