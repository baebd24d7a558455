"""CylinderState bytes decoded in bulk (monitor.wire) equal rosbags' deserialization; the live
monitor fed serialized messages equals the monitor fed arrays; what does not parse is counted."""
import math

import numpy as np
import pytest

from scalf_energy_ros.bag.cdr import deserialize_cylinder_state
from scalf_energy_ros.bag.typestore import CYLINDER_STATE, typestore
from scalf_energy_ros.model.sensing.sensors import simulate_sensors
from scalf_energy_ros.monitor.monitor import EnergyMonitorCore
from scalf_energy_ros.monitor.schedule import GaitSegment
from scalf_energy_ros.monitor.wire import LayoutCache, Messages, decode_cylinder_states


def _bytes(names, length, force, frame_id="base_link", sec=12, nanosec=345_678_901):
    T = typestore().types
    msg = T[CYLINDER_STATE](header=T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec), frame_id=frame_id),
        name=list(names), length=np.asarray(length, float), force=np.asarray(force, float))
    return bytes(typestore().serialize_cdr(msg, CYLINDER_STATE))


def _decoded(datas, cache=None, fallback=None):
    """Every message's (arrival, stamp, names, lengths, forces), in arrival order."""
    groups, bad = decode_cylinder_states(Messages.of(datas), cache, fallback)
    rows = [(int(g.log_time[i]), float(g.stamp[i]), tuple(g.names), g.length[i].tolist(),
             g.force[i].tolist(), g.reason) for g in groups for i in range(len(g.stamp))]
    return sorted(rows), bad


def test_bulk_reads_what_rosbags_wrote_whatever_the_frame_id(robot):
    """Frame ids of every length, and of one length but changing text (a sequence number), in
    one block: read as rosbags reads them, with and without a cache that has seen them."""
    names = list(robot.actuator_names)
    fids = ["", "7", "base_link", "a" * 13, "base_link", "7", "", "8", "9", "10"] * 3
    datas = [_bytes(names, 0.3 + 0.001 * np.arange(len(names)) + i,
                    -50.0 * np.arange(len(names)) + i, fid, sec=12 + i)
             for i, fid in enumerate(fids)]
    cache = LayoutCache()
    first, bad = _decoded(datas, cache)
    again, bad2 = _decoded(datas, cache)
    assert first == again and bad == bad2 == 0 and len(first) == len(datas)
    for (i, stamp, got_names, got_l, got_f, reason), data in zip(first, datas):
        ref = typestore().deserialize_cdr(data, CYLINDER_STATE)
        assert stamp == ref.header.stamp.sec + 345_678_901 * 1e-9 and reason == ""
        assert list(got_names) == list(ref.name) == names
        assert got_l == ref.length.tolist() and got_f == ref.force.tolist()


def test_other_names_or_sizes_are_never_read_from_a_cached_layout(robot):
    names = list(robot.actuator_names)
    swapped = names[1:2] + names[:1] + names[2:]    # same sizes, other order
    n = len(names)
    datas = [_bytes(names, np.full(n, 0.31), np.zeros(n)),
             _bytes(swapped, np.full(n, 0.31), np.zeros(n)),
             _bytes(names, np.full(n, 0.31), np.zeros(n - 1)),          # sizes differ
             _bytes(names, [math.nan] * n, np.zeros(n))]
    rows, bad = _decoded(datas, LayoutCache(), deserialize_cylinder_state)
    assert [r[2] for r in rows[:2]] == [tuple(names), tuple(swapped)]   # matched by name later
    assert rows[2][5] == "arrays of different sizes" and bad == 0
    assert all(math.isnan(x) for x in rows[3][3])   # read as is; the sensor path rejects it
    assert _decoded(datas[2:3])[1] == 1             # without a fallback: undecodable


@pytest.mark.parametrize("data", [b"", b"\x00\x00\x00\x00" + b"\x00" * 40,   # big-endian CDR
                                  b"\x00\x01\x00\x00" + b"\xff" * 40])       # garbage
def test_unreadable_bytes_are_counted(data):
    assert _decoded([data]) == ([], 1)
    assert _decoded([data], fallback=deserialize_cylinder_state)[1] == 1


def test_truncated_message_is_counted_never_read(robot):
    names = robot.actuator_names
    data = _bytes(names, np.full(len(names), 0.31), np.zeros(len(names)))
    good = _decoded([data])[0]
    rows, bad = _decoded([data, data[:20], data[:100], data[:-8], data])
    assert bad == 3 and [r[0] for r in rows] == [0, 4] and rows[0][1:] == good[0][1:]


def test_the_monitor_fed_bytes_equals_the_monitor_fed_arrays(robot, gait):
    """The live node's path (serialized messages in blocks, among them another layout and
    bytes that do not parse) against the same samples given as arrays."""
    t = np.arange(0.0107, 2.0, 0.002)
    length, force, _ = simulate_sensors(robot, gait, t)
    names = list(robot.actuator_names)
    perm = np.random.default_rng(3).permutation(len(names))
    a, b = EnergyMonitorCore(robot), EnergyMonitorCore(robot, fallback=deserialize_cylinder_state)
    for core in (a, b):
        core.set_gait(GaitSegment(gait, "paper", 0.0, 0.0))
    for i in range(t.size):
        sec, frac = divmod(t[i], 1.0)
        stamp = int(sec) + 1e-9 * round(frac * 1e9)
        a.add_cylinder_state(stamp, names, length[i].ravel(), force[i].ravel(), t[i] + 1e-3)
        order = perm if i % 7 == 0 else np.arange(len(names))     # another layout now and then
        data = _bytes([names[j] for j in order], length[i].ravel()[order],
                      force[i].ravel()[order], frame_id=str(i), sec=int(sec),
                      nanosec=round(frac * 1e9))
        b.add_cylinder_message(data, t[i] + 1e-3)
        if i % 97 == 0:
            b.add_cylinder_message(data[:30], t[i] + 1e-3)          # counted, never read
        if i % 50 == 0:
            a.snapshot()
            b.snapshot()
    sa, sb = a.snapshot(), b.snapshot()
    assert sb["energy"] == pytest.approx(sa["energy"], rel=1e-12) and sa["energy"] > 0
    assert sb["samples_used"] == sa["samples_used"] == t.size
    assert b.rejections == {"undecodable message": len(range(0, t.size, 97))}
    assert sb["cycle_total_energy"] == pytest.approx(sa["cycle_total_energy"], rel=1e-12)
