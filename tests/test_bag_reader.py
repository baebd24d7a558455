"""The bag reader's fast paths give exactly the messages of the plain ones; read-ahead is safe."""
import threading

import numpy as np
import pytest

from bag_helpers import make_bag
from scalf_energy_ros.bag import reader, storage_sqlite
from scalf_energy_ros.bag.prefetch import prefetch
from scalf_energy_ros.bag.typestore import typestore


def _messages(bag_path, fetch=None, monkeypatch=None):
    if fetch is not None:
        monkeypatch.setattr(storage_sqlite, "_sqlite_range_bulk", fetch)
    out = []
    with reader.BagReader(bag_path) as bag:
        for b in bag.batches():
            out += [(b.topic, int(b.log_time[i]), b.message(i)) for i in range(len(b))]
    return out, bag


def test_sqlite_bulk_equals_row_by_row(tmp_path, robot, gait, monkeypatch):
    """group_concat in id ranges: the same messages, times and bytes as one row per message,
    over several topics with messages of different sizes and ranges smaller than the bag."""
    make_bag(tmp_path / "s", robot, gait, "sqlite3", seconds=1.0)
    monkeypatch.setattr(storage_sqlite, "SQL_BATCH", 97)
    bulk, bag = _messages(tmp_path / "s")
    assert not bag.problems
    rows, _ = _messages(tmp_path / "s", storage_sqlite._sqlite_range_rows, monkeypatch)
    assert len(bulk) == len(rows) > 500
    by_topic = lambda ms, t: [m for m in ms if m[0] == t]   # noqa: E731
    for topic in {m[0] for m in rows}:
        assert by_topic(bulk, topic) == by_topic(rows, topic)
    sizes = {len(m[2]) for m in bulk}
    assert len(sizes) > 1                      # the mixed-size path was exercised
    st = typestore()
    first = next(m for m in bulk if m[0] == "/scalf/cylinder_states")
    assert len(st.deserialize_cdr(first[2], "scalf_energy_msgs/msg/CylinderState").length) == len(robot.actuator_names)


def test_sqlite_uniform_sizes_in_one_range(tmp_path, robot, gait):
    t, _, _ = make_bag(tmp_path / "u", robot, gait, "sqlite3", seconds=0.4, odom=False)
    msgs, bag = _messages(tmp_path / "u")
    cyl = [m for m in msgs if m[0] == "/scalf/cylinder_states"]
    assert len(cyl) == t.size and len({len(m[2]) for m in cyl}) == 1
    assert [m[1] for m in cyl] == sorted(m[1] for m in cyl)


def test_prefetch_keeps_order_and_raises_in_the_caller():
    assert list(prefetch(iter(range(1000)), depth=3)) == list(range(1000))

    def failing():
        yield 1
        yield 2
        raise ValueError("corrupt")
    got = []
    with pytest.raises(ValueError, match="corrupt"):
        for x in prefetch(failing()):
            got.append(x)
    assert got == [1, 2]


def test_prefetch_stops_its_thread_when_the_caller_stops():
    closed = threading.Event()

    def endless():
        try:
            i = 0
            while True:
                yield np.full(10, i)
                i += 1
        finally:
            closed.set()
    gen = prefetch(endless(), depth=2)
    assert int(next(gen)[0]) == 0 and int(next(gen)[0]) == 1
    gen.close()
    assert closed.wait(5.0)
    assert not any(t.name == "bag-prefetch" for t in threading.enumerate())


def test_sqlite_corrupted_pages_give_partial_results_and_one_problem(tmp_path, robot, gait,
                                                                     monkeypatch):
    from scalf_energy_ros.analysis.analyze import analyze_bag
    t, _, _ = make_bag(tmp_path / "c", robot, gait, "sqlite3", seconds=3.0, odom=False)
    monkeypatch.setattr(storage_sqlite, "SQL_BATCH", 100)
    db = next((tmp_path / "c").glob("*.db3"))
    data = bytearray(db.read_bytes())
    page = 4096
    for k in range(len(data) // page // 2, len(data) // page // 2 + 4):   # four pages mid-file
        data[k * page:(k + 1) * page] = b"\xa5" * page
    db.write_bytes(bytes(data))
    res = analyze_bag(tmp_path / "c", robot)
    sqlite_problems = [p for p in res.problems if "sqlite3" in str(p)]
    assert len(sqlite_problems) == 1, res.problems
    assert str(db) in str(sqlite_problems[0])
    assert 0 < res.summary["samples_used"] < t.size        # what was readable was analysed


def test_sqlite_null_rows_are_counted_not_fatal(tmp_path, robot, gait):
    """A damaged table (NULL data and time, which rosbag2 never writes) still analyses."""
    import sqlite3
    from scalf_energy_ros.analysis.analyze import analyze_bag
    t, _, _ = make_bag(tmp_path / "n", robot, gait, "sqlite3", seconds=1.0, odom=False)
    db = next((tmp_path / "n").glob("*.db3"))
    con = sqlite3.connect(db)
    con.executescript("""
        CREATE TABLE m2 (id INTEGER PRIMARY KEY, topic_id INTEGER, timestamp INTEGER, data BLOB);
        INSERT INTO m2 SELECT * FROM messages;
        DROP TABLE messages;
        ALTER TABLE m2 RENAME TO messages;
        UPDATE messages SET data = NULL WHERE id = 50;
        UPDATE messages SET timestamp = NULL WHERE id = 60;
    """)
    con.commit()
    con.close()
    res = analyze_bag(tmp_path / "n", robot)
    assert res.summary["samples_used"] >= t.size - 2
    assert any("could not be decoded" in str(p) for p in res.problems), res.problems


def test_a_vendor_type_is_registered_from_the_bag_schema():
    """rosbag2's ros2msg schema: the type's fields, then a section per nested type; a nested
    `pkg/Type` name is the `pkg/msg/Type` one. Garbage is an unknown type, never an error."""
    from rosbags.typesys import Stores, get_typestore
    from scalf_energy_ros.bag.typestore import register_embedded
    store = get_typestore(Stores.ROS2_JAZZY)
    schema = ("std_msgs/Header header\nvendor_msgs/Pump[] pumps\nfloat64 supply_pressure\n"
              + "=" * 80 + "\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\n"
              "string frame_id\n"
              + "=" * 80 + "\nMSG: vendor_msgs/Pump\nstring name\nfloat64 flow  # m^3/s\n")
    assert register_embedded(store, "vendor_msgs/msg/HydraulicState", schema)
    assert "vendor_msgs/msg/Pump" in store.types
    _, fields = store.fielddefs["vendor_msgs/msg/HydraulicState"]
    assert [name for name, _ in fields] == ["header", "pumps", "supply_pressure"]
    assert register_embedded(store, "vendor_msgs/msg/HydraulicState", "not parsed again")
    before = set(store.types)
    assert not register_embedded(store, "vendor_msgs/msg/Broken", "float64[ oops\n%%%")
    assert set(store.types) == before


def test_a_reader_owns_what_it_finds_and_its_type_store(tmp_path, robot, gait):
    """Reading leaves the resolved bag as it was; each reader has its own problems, topics and
    type store (a schema one bag embeds is never registered where another bag is read)."""
    make_bag(tmp_path / "a", robot, gait, "mcap", seconds=0.5)
    with reader.BagReader(tmp_path / "a") as one, reader.BagReader(tmp_path / "a") as two:
        assert one.store is not two.store and one.store is not typestore()
        n = sum(len(b) for b in one.batches())
        assert n > 0 and one.topics and not two.topics       # two has read nothing yet
        assert not hasattr(one.bag, "topics")                # the description holds no state
    with pytest.raises(RuntimeError, match="outside its 'with' block"):
        reader.BagReader(tmp_path / "a").batches()


def test_the_topic_tables_types_are_known_without_asking_the_store():
    """is_known answers the package's topics' types without building the store: each of them
    is in the store (Jazzy's types and the package's), so the shortcut never says more."""
    from scalf_energy_ros.bag.typestore import TABLE_TYPES, base_types, is_known
    assert TABLE_TYPES and TABLE_TYPES <= base_types()
    assert is_known("nav_msgs/msg/Odometry") and not is_known("vendor_msgs/msg/Thing")


def test_the_package_store_is_jazzys_for_the_package_messages():
    """The package's messages and odometry decode from a store of their own (no Jazzy store at
    an analysis' start): its standard types are defined as Jazzy defines them, every package
    message has Jazzy's store's fields, and a message decodes to the same values."""
    from scalf_energy_ros.bag.typestore import (PACKAGE_MSGS, STANDARD_MSGS, fresh_typestore,
                                                package_typestore, store_for, typestore)
    small, jazzy = package_typestore(), fresh_typestore()
    ours = {t for t in small.types if t.startswith(PACKAGE_MSGS + "/")}
    from scalf_energy_ros.bag.typestore import msg_dir
    assert len(ours) == len(list(msg_dir().glob("*.msg"))) >= 7
    assert set(STANDARD_MSGS) <= set(small.types)
    assert "nav_msgs/msg/Odometry" in STANDARD_MSGS       # the odometry distances' first check
    for msgtype in ours | set(STANDARD_MSGS) | {"builtin_interfaces/msg/Time"}:
        assert small.fielddefs[msgtype] == jazzy.fielddefs[msgtype], msgtype
    assert store_for("scalf_energy_msgs/msg/GaitParameters") is small
    assert store_for("nav_msgs/msg/Odometry") is small
    assert store_for("sensor_msgs/msg/JointState") is typestore()
    T = jazzy.types
    stamp = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=7, nanosec=9),
                                     frame_id="base_link")
    gait = T["scalf_energy_msgs/msg/GaitParameters"](
        header=stamp, step_length=0.25, gait_cycle=0.5, step_height=0.08, standing_height=0.6,
        duty_cycle=0.5, velocity=1.0, support_model="paper",
        cycle_start=T["builtin_interfaces/msg/Time"](sec=8, nanosec=0), blend_duration=0.0)
    raw = jazzy.serialize_cdr(gait, "scalf_energy_msgs/msg/GaitParameters")
    back = small.deserialize_cdr(raw, "scalf_energy_msgs/msg/GaitParameters")
    assert (back.header.stamp.sec, back.header.stamp.nanosec, back.header.frame_id) == \
        (7, 9, "base_link")
    assert (back.step_length, back.duty_cycle, back.support_model) == (0.25, 0.5, "paper")
    assert bytes(small.serialize_cdr(back, "scalf_energy_msgs/msg/GaitParameters")) == bytes(raw)
    odom = T["nav_msgs/msg/Odometry"](
        header=stamp, child_frame_id="base_link",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](
            pose=T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=1.5, y=-2.0, z=0.6),
                orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.1, w=0.995)),
            covariance=np.arange(36.0)),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](
            twist=T["geometry_msgs/msg/Twist"](
                linear=T["geometry_msgs/msg/Vector3"](x=1.0, y=0.0, z=0.0),
                angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.2)),
            covariance=np.zeros(36)))
    raw = jazzy.serialize_cdr(odom, "nav_msgs/msg/Odometry")
    back = small.deserialize_cdr(raw, "nav_msgs/msg/Odometry")
    assert (back.pose.pose.position.x, back.pose.pose.orientation.w, back.twist.twist.angular.z) \
        == (1.5, 0.995, 0.2)
    assert back.pose.covariance.tolist() == list(range(36))
    assert bytes(small.serialize_cdr(back, "nav_msgs/msg/Odometry")) == bytes(raw)
