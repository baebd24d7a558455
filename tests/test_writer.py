"""The package's rosbag2 writer checked by readers it did not write: the ``mcap`` package with
CRC validation, mcap-ros2-support's decoder and rosbags' reader; QoS and distro as Jazzy has
them."""

import pytest
import yaml

from bag_helpers import simulated_messages
from scalf_energy_ros.bag import qos as Q
from scalf_energy_ros import topics
from scalf_energy_ros.bag.writer import write_messages


@pytest.fixture(scope="module", params=["mcap", "sqlite3"])
def bag(request, tmp_path_factory, robot, gait):
    msgs, t, *_ = simulated_messages(robot, gait, seconds=1.0)
    path = tmp_path_factory.mktemp("writer") / f"walk_{request.param}"
    write_messages(path, msgs, request.param)
    return path, request.param, msgs


def test_mcap_reader_validates_every_crc(bag):
    path, storage, msgs = bag
    if storage != "mcap":
        pytest.skip("MCAP only")
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    mcap = next(path.glob("*.mcap"))
    with mcap.open("rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert reader.get_header().profile == "ros2"
        assert summary.chunk_indexes and all(c.compression == "" for c in summary.chunk_indexes)
        decoded = list(reader.iter_decoded_messages())
    assert len(decoded) == len(msgs)
    with mcap.open("rb") as f:                          # the CRCs are real, not 0
        from mcap.records import Chunk
        from mcap.stream_reader import StreamReader
        chunks = [r for r in StreamReader(f, emit_chunks=True).records if isinstance(r, Chunk)]
    assert chunks and all(c.uncompressed_crc != 0 for c in chunks)
    cyl = [m for _, ch, _, m in decoded if ch.topic == "/scalf/cylinder_states"]
    assert len(cyl[0].name) == 12 and cyl[0].length[0] > 0.2
    channels = {ch.topic: ch for ch in summary.channels.values()}
    gait_qos = Q.parse(channels["/scalf/gait_parameters"].metadata["offered_qos_profiles"])
    assert gait_qos == [topics.LATCHED]
    assert channels["/scalf/cylinder_states"].metadata["topic_type_hash"].startswith("RIHS01_")
    assert summary.schemas[channels["/scalf/odom"].schema_id].encoding == "ros2msg"


def test_metadata_yaml_as_jazzy_writes_it(bag):
    path, storage, msgs = bag
    info = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["ros_distro"] == "jazzy"
    assert info["storage_identifier"] == storage
    assert info["message_count"] == len(msgs)
    by_name = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    sensor = by_name["/scalf/cylinder_states"]["topic_metadata"]["offered_qos_profiles"]
    assert sensor == [Q.as_dict(topics.SENSOR)]
    assert sensor[0]["reliability"] == "best_effort" and sensor[0]["depth"] == 200
    latched = by_name["/scalf/gait_parameters"]["topic_metadata"]["offered_qos_profiles"]
    assert latched[0]["durability"] == "transient_local"
    assert all(p.is_file() for p in (path / f for f in info["relative_file_paths"]))


def test_rosbags_reads_the_qos_back(bag):
    path, storage, msgs = bag
    from rosbags.interfaces import QosDurability, QosReliability
    from rosbags.rosbag2 import Reader
    with Reader(path) as reader:
        conns = {c.topic: c for c in reader.connections}
        assert reader.message_count == len(msgs)
        qos = conns["/scalf/gait_parameters"].ext.offered_qos_profiles
        assert qos[0].durability == QosDurability.TRANSIENT_LOCAL
        assert conns["/scalf/odom"].ext.offered_qos_profiles[0].reliability == \
            QosReliability.BEST_EFFORT
        assert sum(1 for _ in reader.messages()) == len(msgs)


def test_recover_writes_in_log_time_order(tmp_path, robot, gait):
    """A killed multi-topic recording (chunks hold several topics) recovered with `recover`:
    the new file's messages are in log-time order across all channels, as
    `mcap doctor --strict-message-order` requires (read back with the mcap package)."""
    import subprocess
    import sys
    from mcap.reader import make_reader
    msgs, *_ = simulated_messages(robot, gait, seconds=6.0)      # cylinder, odom, gait
    src = tmp_path / "killed"
    write_messages(src, msgs, "mcap")
    (src / "metadata.yaml").unlink()                  # as after SIGKILL
    mcap_file = next(src.glob("*.mcap"))
    data = mcap_file.read_bytes()
    mcap_file.write_bytes(data[:int(len(data) * 0.8)])  # cut mid-file: no summary
    # the reader gives channel by channel within a chunk: out of order before recovery
    from scalf_energy_ros.bag import reader
    with reader.BagReader(src) as bag:
        stamps = [int(t) for b in bag.batches() for t in b.log_time]
    assert any(b < a for a, b in zip(stamps, stamps[1:]))
    fixed = tmp_path / "fixed"
    r = subprocess.run([sys.executable, "-m", "scalf_energy_ros.cli", "recover", str(src),
                        "--out", str(fixed)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    with next(fixed.glob("*.mcap")).open("rb") as f:
        got = [m.log_time for _, _, m in make_reader(f, validate_crcs=True)
               .iter_messages(log_time_order=False)]
    assert len(got) > 1000 and got == sorted(got)
    assert {ch.topic for ch in make_reader(next(fixed.glob("*.mcap")).open("rb"))
            .get_summary().channels.values()} >= {"/scalf/cylinder_states", "/scalf/odom"}
