"""The package's rosbag2 writer checked by readers it did not write: the ``mcap`` package with
CRC validation, mcap-ros2-support's decoder and rosbags' reader; QoS and distro as Jazzy has
them."""

import pytest
import yaml

from bag_helpers import simulated_messages
from scalf_energy_ros.bag import qos as Q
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
    assert len(cyl[0].name) == 8 and cyl[0].length[0] > 0.2
    channels = {ch.topic: ch for ch in summary.channels.values()}
    gait_qos = Q.parse(channels["/scalf/gait_parameters"].metadata["offered_qos_profiles"])
    assert gait_qos == [Q.LATCHED]
    assert channels["/scalf/cylinder_states"].metadata["topic_type_hash"].startswith("RIHS01_")
    assert summary.schemas[channels["/scalf/odom"].schema_id].encoding == "ros2msg"


def test_metadata_yaml_as_jazzy_writes_it(bag):
    path, storage, msgs = bag
    info = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["ros_distro"] == "jazzy"
    assert info["storage_identifier"] == storage
    assert info["message_count"] == len(msgs)
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    sensor = topics["/scalf/cylinder_states"]["topic_metadata"]["offered_qos_profiles"]
    assert sensor == [Q.SENSOR.as_dict()]
    assert sensor[0]["reliability"] == "best_effort" and sensor[0]["depth"] == 200
    latched = topics["/scalf/gait_parameters"]["topic_metadata"]["offered_qos_profiles"]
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
