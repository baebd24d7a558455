"""Small MCAP chunks, parsed in groups (bag/mcap_group.py), read exactly what the ``mcap``
package's own reader reads: in every compression, with the message indexes wrong, and with a
damaged chunk among them. The group trusts an index only where it accounts for every byte of a
chunk; elsewhere it walks the records."""
import struct

import numpy as np
import pytest

from bag_helpers import make_bag, rewrite_mcap
from scalf_energy_ros.bag import mcap_scan, reader


@pytest.fixture(scope="module")
def source(tmp_path_factory, robot, gait):
    path = tmp_path_factory.mktemp("small") / "bag"
    make_bag(path, robot, gait, seconds=3.0, rate=500.0)
    return next(path.glob("*.mcap"))


def _reference(mcap_file):
    """Each topic's (log time, bytes) in file order, by the mcap package (CRCs validated)."""
    from mcap.reader import make_reader
    out = {}
    with open(mcap_file, "rb") as f:
        for _, channel, m in make_reader(f, validate_crcs=True).iter_messages(
                log_time_order=False):
            out.setdefault(channel.topic, []).append((m.log_time, bytes(m.data)))
    return out


def _ours(bag):
    out = {}
    with reader.BagReader(bag) as r:
        batches = list(r.batches())
        problems = [str(p) for p in r.problems if "metadata.yaml" not in str(p)]
    for b in batches:
        out.setdefault(b.topic, []).extend(
            (int(b.log_time[i]), b.message(i)) for i in range(len(b)))
    return out, problems, len({b.group for b in batches})   # the other writer wrote no
                                                             # metadata.yaml: noted, not counted


def _records(data: bytes):
    """The top-level records of an MCAP file: (opcode, byte, content length)."""
    pos, out = 8, []
    while pos + 9 <= len(data):
        op = data[pos]
        n, = struct.unpack_from("<Q", data, pos + 1)
        out.append((op, pos, n))
        if op == mcap_scan.OP_FOOTER:
            break
        pos += 9 + n
    return out


@pytest.mark.parametrize("compression", ["none", "zstd", "lz4"])
def test_small_chunks_read_as_the_mcap_reader_reads_them(source, tmp_path, compression):
    bag = rewrite_mcap(source, tmp_path / compression, chunk_size=1 << 10,
                       compression=compression)
    mcap_file = next(bag.glob("*.mcap"))
    ours, problems, groups = _ours(bag)
    assert problems == []
    assert ours == _reference(mcap_file)
    chunks = sum(op == mcap_scan.OP_CHUNK for op, _, _ in _records(mcap_file.read_bytes()))
    assert chunks > 300 and groups < chunks / 20, (groups, chunks)


@pytest.mark.parametrize("damage", ["offsets", "channels", "counts"])
def test_wrong_message_indexes_are_not_trusted(source, tmp_path, damage):
    """Index records that point elsewhere, name another channel or cut their pairs short: the
    chunks are walked record by record, and the messages are the same."""
    bag = rewrite_mcap(source, tmp_path / damage, chunk_size=1 << 10)
    mcap_file = next(bag.glob("*.mcap"))
    expected = _reference(mcap_file)
    data = bytearray(mcap_file.read_bytes())
    rng = np.random.default_rng(7)
    indexes = [(p, n) for op, p, n in _records(bytes(data)) if op == mcap_scan.OP_MESSAGE_INDEX]
    for p, n in indexes[::3]:
        body = p + 9
        if damage == "offsets":
            for k in range(body + 6 + 8, body + n, 16):       # each pair's offset
                struct.pack_into("<Q", data, k, int(rng.integers(0, 4000)))
        elif damage == "channels":
            struct.pack_into("<H", data, body, 99)
        else:
            struct.pack_into("<I", data, body + 2, 0)
    mcap_file.write_bytes(bytes(data))
    ours, problems, _ = _ours(bag)
    assert ours == expected
    assert problems == []


def test_a_damaged_small_chunk_is_reported_and_the_others_read(source, tmp_path):
    bag = rewrite_mcap(source, tmp_path / "crc", chunk_size=1 << 10)
    mcap_file = next(bag.glob("*.mcap"))
    expected = _reference(mcap_file)
    data = bytearray(mcap_file.read_bytes())
    chunks = [(p, n) for op, p, n in _records(bytes(data)) if op == mcap_scan.OP_CHUNK]
    p, n = chunks[len(chunks) // 2]
    data[p + 9 + n - 3] ^= 0x01                  # a bit of the chunk's last message
    mcap_file.write_bytes(bytes(data))
    ours, problems, _ = _ours(bag)
    assert len(problems) == 1 and "checksum mismatch" in problems[0], problems
    assert f"byte {p}" in problems[0]
    lost = sum(len(expected[t]) - len(ours.get(t, [])) for t in expected)
    assert 1 <= lost <= 8                         # the damaged chunk's messages only
    for topic, messages in ours.items():
        assert set(messages) <= set(expected[topic])
