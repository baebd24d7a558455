"""Odometry decoded in bulk equals rosbags' decoder, message by message, whatever the frame ids,
sizes or corrupted bytes in the batch (the analysis takes distances from it)."""
import numpy as np

from bag_helpers import odom_msg
from scalf_energy_ros.bag import cdr
from scalf_energy_ros.bag.batch import RawBatch
from scalf_energy_ros.bag.typestore import typestore

ODOM = "nav_msgs/msg/Odometry"


def _serialized(t, x, frame="odom", child="base_link"):
    msg = odom_msg(t, x)
    msg.header.frame_id, msg.child_frame_id = frame, child
    return bytes(typestore().serialize_cdr(msg, ODOM))


def _batch(datas):
    sizes = np.array([len(d) for d in datas], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
    return RawBatch("/scalf/odom", ODOM, np.arange(len(datas), dtype=np.int64) + 1, offsets,
                    sizes, b"".join(datas))


def test_bulk_equals_rosbags_on_mixed_layouts_and_damage():
    rng = np.random.default_rng(3)
    datas, expected = [], []
    for i in range(300):
        t, x = 1000.0 + 0.01 * i, float(rng.normal())
        frame = ("odom", "world", "o")[i % 7 % 3]           # three header layouts
        datas.append(_serialized(t, x, frame, "base_link" if i % 5 else "trunk"))
        expected.append((t, x))
    datas[17] = datas[17][:30]                               # cut short: undecodable
    del expected[17]
    layouts = cdr.OdometryLayouts()
    for _ in range(2):                                       # the cached layouts hold
        stamp, x, bad = cdr.decode_odometry(_batch(datas), layouts)
        assert bad == 1
        np.testing.assert_allclose(stamp, [e[0] for e in expected], rtol=0, atol=1e-9)
        assert x.tolist() == [e[1] for e in expected]


def test_a_first_message_that_is_damaged_does_not_poison_the_batch():
    datas = [b"\x00\x01\x00\x00" + b"\xff" * 40] + [_serialized(5.0 + i, i) for i in range(10)]
    stamp, x, bad = cdr.decode_odometry(_batch(datas))
    assert bad == 1 and x.tolist() == list(map(float, range(10)))
