"""Reading CylinderState bytes without rclpy equals rosbags' deserialization; others -> None."""
import math
import struct

import numpy as np
import pytest

from scalf_energy_ros.bag.typestore import CYLINDER_STATE, typestore
from scalf_energy_ros.monitor.wire import CylinderStateReader


def _bytes(names, length, force, frame_id="base_link", sec=12, nanosec=345_678_901):
    T = typestore().types
    msg = T[CYLINDER_STATE](header=T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec), frame_id=frame_id),
        name=list(names), length=np.asarray(length, float), force=np.asarray(force, float))
    return bytes(typestore().serialize_cdr(msg, CYLINDER_STATE))


def test_reads_what_rosbags_wrote_with_and_without_its_cache(robot):
    """Every frame id length, layouts seen again and again: the cached reader reads what an
    uncached one (limit 0) and rosbags' own deserializer read."""
    names = list(robot.actuator_names)
    cached, uncached = CylinderStateReader(), CylinderStateReader(limit=0)
    for i, fid in enumerate(["", "7", "base_link", "a" * 13, "base_link", "7", ""] * 3):
        length = 0.3 + 0.001 * np.arange(len(names)) + i
        force = -50.0 * np.arange(len(names)) + i
        data = _bytes(names, length, force, fid)
        stamp, got_names, got_l, got_f = cached.read(data)
        assert (stamp, got_names, got_l, got_f) == uncached.read(data)
        assert stamp == 12 + 345_678_901 * 1e-9
        ref = typestore().deserialize_cdr(data, CYLINDER_STATE)
        assert list(got_names) == list(ref.name) == names
        assert list(got_l) == ref.length.tolist() and list(got_f) == ref.force.tolist()


def test_other_names_or_sizes_are_never_read_from_a_cached_layout(robot):
    names = list(robot.actuator_names)
    reader = CylinderStateReader()
    reader.read(_bytes(names, np.full(len(names), 0.31), np.zeros(len(names))))
    swapped = names[1:2] + names[:1] + names[2:]    # same sizes, other order
    _, got, _, _ = reader.read(_bytes(swapped, np.full(len(names), 0.31), np.zeros(len(names))))
    assert list(got) == swapped                     # re-parsed: matched by name downstream
    assert reader.read(_bytes(names, np.full(len(names), 0.31), np.zeros(len(names) - 1))) is None   # sizes differ
    nan = reader.read(_bytes(names, [math.nan] * len(names), np.zeros(len(names))))
    assert all(math.isnan(x) for x in nan[2])       # read as is; the sensor path rejects it


@pytest.mark.parametrize("data", [b"", b"\x00\x00\x00\x00" + b"\x00" * 40,   # big-endian CDR
                                  b"\x00\x01\x00\x00" + b"\xff" * 40])       # garbage
def test_unreadable_bytes_give_none(data):
    assert CylinderStateReader().read(data) is None


def test_truncated_message_gives_none(robot):
    names = robot.actuator_names
    data = _bytes(names, np.full(len(names), 0.31), np.zeros(len(names)))
    for cut in (20, 100, len(data) - 8):
        assert CylinderStateReader().read(data[:cut]) is None
    assert struct.unpack_from("<I", data, 12)[0] == len("base_link") + 1
