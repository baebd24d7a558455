"""Bulk CDR by template (bag/cdr_encode.py) against rosbags' own serializer, byte for byte."""
import numpy as np
import pytest

from scalf_energy_ros.bag.cdr_encode import TemplateEncoder
from scalf_energy_ros.bag.typestore import CYLINDER_STATE, JOINT_STATE, typestore
from scalf_energy_ros.model.description.config import load_params
from scalf_energy_ros.physics.offline import run_twin
from scalf_energy_ros.physics.params import physics_from_params
from scalf_energy_ros.physics.recording import run_messages, run_records


def _cylinder_encoder(store, names, frame="base_link"):
    T = store.types
    return TemplateEncoder(store, CYLINDER_STATE, lambda sec, nsec, length, force: T[
        CYLINDER_STATE](header=T["std_msgs/msg/Header"](
            stamp=T["builtin_interfaces/msg/Time"](sec=int(sec), nanosec=int(nsec)),
            frame_id=frame), name=names, length=length, force=force),
        {"length": len(names), "force": len(names)})


@pytest.mark.parametrize("names, frame", [
    (["rf_hip_cylinder", "rf_knee_cylinder", "lf_hip_cylinder"], "base_link"),
    (["a"], ""),                                   # odd lengths: the float arrays' alignment
    (["x" * 13, "y" * 2, "z" * 7, "w"], "odd_frame"),
])
def test_template_bytes_equal_rosbags(names, frame):
    store = typestore()
    T = store.types
    enc = _cylinder_encoder(store, names, frame)
    rng = np.random.default_rng(3)
    n, k = 50, len(names)
    length = rng.normal(size=(n, k))
    force = rng.normal(scale=1e4, size=(n, k))
    length[0, 0], force[1, -1], length[2, -1] = np.nan, np.inf, -0.0   # every bit pattern kept
    stamps = np.array([0, 1, 999_999_999, 1_000_000_000, 1_700_000_000_123_456_789]
                      + list(1_800_000_000_000_000_000 + 1_000_000 * np.arange(n - 5)))
    got = enc.encode(stamps, length=length, force=force)
    for i in range(n):
        sec, nsec = divmod(int(stamps[i]), 1_000_000_000)
        msg = T[CYLINDER_STATE](header=T["std_msgs/msg/Header"](
            stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec), frame_id=frame),
            name=names, length=length[i], force=force[i])
        assert got[i] == bytes(store.serialize_cdr(msg, CYLINDER_STATE)), i


@pytest.mark.parametrize("seals", [False, True])
def test_a_twin_run_records_equal_its_messages_serialized(robot, gait, seals):
    """The bag a twin run writes: every message, in order, the same bytes as rosbags gives
    (with ``seals``, scalf/hydraulic_state too: its two scalars are template fields)."""
    run = run_twin(robot, physics_from_params(load_params()), gait, "paper", 1.0, seals=seals,
                   pressure_noise=5e4)
    store = typestore()
    slow = [(topic, msgtype, ns, bytes(store.serialize_cdr(msg, msgtype)))
            for topic, msgtype, ns, msg in run_messages(robot, run, 1.7e9, "/robot1")]
    fast = list(run_records(robot, run, 1.7e9, "/robot1"))
    assert len(fast) == len(slow) > 1500
    assert {m[1] for m in fast} >= {CYLINDER_STATE, JOINT_STATE}
    from scalf_energy_ros.bag.typestore import HYDRAULIC_STATE
    assert (HYDRAULIC_STATE in {m[1] for m in fast}) == seals
    for a, b in zip(fast, slow):
        assert a == b


@pytest.mark.parametrize("legs", [["rf", "lf", "rh", "lh"], ["a"], ["left_front_leg", "x", "yy"]])
def test_bool_fields_by_template_equal_rosbags(legs):
    """FootContacts: a bool array has no sentinel, so the template finds it where all-true and
    all-false differ; every pattern of flags comes out as rosbags writes it."""
    from scalf_energy_ros.bag.typestore import FOOT_CONTACTS
    store = typestore()
    T = store.types

    def build(sec, nsec, forces, contact):
        return T[FOOT_CONTACTS](header=T["std_msgs/msg/Header"](
            stamp=T["builtin_interfaces/msg/Time"](sec=int(sec), nanosec=int(nsec)),
            frame_id="odom"), leg_name=legs,
            force=[T["geometry_msgs/msg/Vector3"](x=float(f[0]), y=float(f[1]), z=float(f[2]))
                   for f in np.asarray(forces).reshape(-1, 3)],
            contact=np.asarray(contact, dtype=bool))

    k = len(legs)
    enc = TemplateEncoder(store, FOOT_CONTACTS, build, {"forces": 3 * k, "contact": (k, bool)})
    n = 2 ** k
    contact = (np.arange(n)[:, None] >> np.arange(k)) & 1 == 1        # every pattern
    forces = np.random.default_rng(4).normal(scale=300.0, size=(n, k, 3))
    stamps = 1_800_000_000_000_000_000 + 10_000_000 * np.arange(n)
    got = enc.encode(stamps, forces=forces, contact=contact)
    for i in range(n):
        sec, nsec = divmod(int(stamps[i]), 1_000_000_000)
        assert got[i] == bytes(store.serialize_cdr(build(sec, nsec, forces[i], contact[i]),
                                                   FOOT_CONTACTS)), i
