"""Make real rosbag2 bags (rosbags' writer) of a simulated SCalf for the bag tests."""
from __future__ import annotations

import numpy as np

from scalf_energy_ros.bag.typestore import CYLINDER_STATE, GAIT_PARAMETERS, typestore
from scalf_energy_ros.bag.writer import write_messages
from scalf_energy_ros.model.equations.support import law_velocity
from scalf_energy_ros.monitor.schedule import GaitSegment
from scalf_energy_ros.model.sensing.sensors import simulate_sensors

T0 = 1_700_000_000.0


def stamp(t):
    st = typestore()
    sec = int(t // 1)
    return st.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=int(round((t - sec) * 1e9)))


def cylinder_msg(robot, t, length, force, names=None):
    st = typestore()
    header = st.types["std_msgs/msg/Header"](stamp=stamp(t), frame_id="base_link")
    return st.types[CYLINDER_STATE](header=header, name=list(names or robot.actuator_names),
                                   length=np.asarray(length, float).ravel(),
                                   force=np.asarray(force, float).ravel())


def gait_msg(gait, support="paper", begin=T0, robot=None):
    st = typestore()
    seg = GaitSegment(gait, support, begin, 0.0)
    if robot is None:
        from scalf_energy_ros.model import load_config
        robot = load_config()[0]
    return st.types[GAIT_PARAMETERS](
        header=st.types["std_msgs/msg/Header"](stamp=stamp(begin), frame_id="base_link"),
        step_length=gait.step_length, gait_cycle=gait.gait_cycle, step_height=gait.step_height,
        standing_height=gait.standing_height, duty_cycle=gait.duty_cycle,
        velocity=seg.velocity(robot), support_model=support, cycle_start=stamp(begin),
        blend_duration=0.0)


def odom_msg(t, x):
    st = typestore()
    T = st.types
    pose = T["geometry_msgs/msg/PoseWithCovariance"](
        pose=T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=x, y=0.0, z=0.0),
                                         orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)),
        covariance=np.zeros(36))
    twist = T["geometry_msgs/msg/TwistWithCovariance"](
        twist=T["geometry_msgs/msg/Twist"](linear=T["geometry_msgs/msg/Vector3"](x=1.0, y=0.0, z=0.0),
                                           angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)),
        covariance=np.zeros(36))
    return T["nav_msgs/msg/Odometry"](
        header=T["std_msgs/msg/Header"](stamp=stamp(t), frame_id="odom"),
        child_frame_id="base_link", pose=pose, twist=twist)


def simulated_messages(robot, gait, seconds=3.0, rate=500.0, support="paper", odom=True,
                       offset=0.0107):
    """(topic, msgtype, log time ns, message) of a simulated walk, in receive order."""
    t = np.arange(offset, seconds, 1.0 / rate)
    length, force, _ = simulate_sensors(robot, gait, t, support)
    msgs = [("/scalf/gait_parameters", GAIT_PARAMETERS, int(T0 * 1e9),
             gait_msg(gait, support, robot=robot))]
    odom_t = np.arange(0.0, seconds + 0.1, 0.02) if odom else np.empty(0)
    j = 0
    v = float(law_velocity(robot, support, gait))      # the walk is the model's
    for i in range(t.size):
        while j < odom_t.size and odom_t[j] <= t[i]:
            msgs.append(("/scalf/odom", "nav_msgs/msg/Odometry", int((T0 + odom_t[j]) * 1e9) + 1,
                         odom_msg(T0 + odom_t[j], v * odom_t[j])))
            j += 1
        msgs.append(("/scalf/cylinder_states", CYLINDER_STATE, int((T0 + t[i]) * 1e9) + 2,
                     cylinder_msg(robot, T0 + t[i], length[i], force[i])))
    return msgs, t + T0, length, force


def make_bag(path, robot, gait, storage="mcap", **kw):
    msgs, t, length, force = simulated_messages(robot, gait, **kw)
    write_messages(path, msgs, storage)
    return t, length, force


def make_long_bag(path, robot, gait, messages, storage="mcap", *, rate=1000.0, start=T0,
                  namespace="", support="paper"):
    """A bag of ``messages`` CylinderState messages (a simulated walk at ``rate``, one gait
    cycle serialized once and repeated with patched stamps) and the gait, written fast enough
    for fleets of long bags (~0.5 M messages/s). Returns the stamps of the first and last
    sample."""
    from scalf_energy_ros.bag.writer import DurableBagWriter
    from scalf_energy_ros.monitor.wire import layout_of
    st = typestore()
    ns = namespace.rstrip("/")
    period = max(1, int(round(gait.gait_cycle * rate)))
    t = np.arange(period) / rate
    length, force, _ = simulate_sensors(robot, gait, t, support)
    template = np.frombuffer(bytes(st.serialize_cdr(
        cylinder_msg(robot, 0.0, length[0], force[0]), CYLINDER_STATE)), dtype=np.uint8)
    lay = layout_of(template.tobytes())
    w = DurableBagWriter(path, storage, flush_interval=None)
    w.add_topic(f"{ns}/scalf/gait_parameters", GAIT_PARAMETERS)
    w.add_topic(f"{ns}/scalf/cylinder_states", CYLINDER_STATE)
    w.write(f"{ns}/scalf/gait_parameters", int(start * 1e9),
            bytes(st.serialize_cdr(gait_msg(gait, support, start, robot), GAIT_PARAMETERS)))
    step = int(round(1e9 / rate))
    base = int(round(start * 1e9)) + 1_000_000          # the first sample 1 ms after the gait
    for first in range(0, messages, 20_000):
        idx = np.arange(first, min(messages, first + 20_000))
        rows = np.tile(template, (idx.size, 1))
        ns_ = base + idx * step
        rows[:, 4:8] = (ns_ // 1_000_000_000).astype("<i4").view(np.uint8).reshape(-1, 4)
        rows[:, 8:12] = (ns_ % 1_000_000_000).astype("<u4").view(np.uint8).reshape(-1, 4)
        k = (idx + 1) % period        # the sample's phase: (stamp - start) * rate
        width = 8 * lay.count          # the float64 array's bytes
        rows[:, lay.length_at:lay.length_at + width] = \
            length[k].reshape(-1, lay.count).view(np.uint8)
        rows[:, lay.force_at:lay.force_at + width] = \
            force[k].reshape(-1, lay.count).view(np.uint8)
        for stamp_ns, row in zip(ns_, rows):
            w.write(f"{ns}/scalf/cylinder_states", int(stamp_ns), row.tobytes())
    w.close()
    return base * 1e-9, (base + (messages - 1) * step) * 1e-9


# -- the same recording in other writers' layouts ------------------------------------------------
def rewrite_mcap(src_file, dst_dir, *, chunk_size, compression="none", message_zstd=False):
    """``src_file``'s messages, in their order, rewritten by the ``mcap`` package's writer into
    a new bag directory (chunk size and chunk compression as given, ``chunk_size=None``: no
    chunks, every message a top-level record; with ``message_zstd``
    every message zstd-compressed, rosbag2's message mode). Returns the directory."""
    import pathlib
    import zstandard
    from mcap.reader import make_reader
    from mcap.writer import CompressionType, Writer
    dst_dir = pathlib.Path(dst_dir)
    dst_dir.mkdir(parents=True)
    name = f"{dst_dir.name}_0.mcap"
    zc = zstandard.ZstdCompressor()
    with open(src_file, "rb") as fi, open(dst_dir / name, "wb") as fo:
        w = Writer(fo, chunk_size=chunk_size or 1 << 20, use_chunking=chunk_size is not None,
                   compression={"none": CompressionType.NONE, "zstd": CompressionType.ZSTD,
                                "lz4": CompressionType.LZ4}[compression])
        w.start(profile="ros2", library="tests")
        schemas, channels = {}, {}
        for schema, channel, msg in make_reader(fi).iter_messages(log_time_order=False):
            if schema.id not in schemas:
                schemas[schema.id] = w.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channels:
                channels[channel.id] = w.register_channel(channel.topic, channel.message_encoding,
                                                          schemas[schema.id], channel.metadata)
            data = zc.compress(msg.data) if message_zstd else msg.data
            w.add_message(channels[channel.id], msg.log_time, data, msg.publish_time,
                          msg.sequence)
        w.finish()
    if message_zstd:
        _metadata(dst_dir, [name], "mcap", "message")
    return dst_dir


def compress_file_mode(src_dir, dst_dir):
    """rosbag2's file compression: each storage file one zstd stream, metadata.yaml saying so."""
    import pathlib
    import zstandard
    src_dir, dst_dir = pathlib.Path(src_dir), pathlib.Path(dst_dir)
    dst_dir.mkdir(parents=True)
    names = []
    for f in sorted(src_dir.glob("*.mcap")) + sorted(src_dir.glob("*.db3")):
        with open(f, "rb") as fi, open(dst_dir / (f.name + ".zstd"), "wb") as fo:
            zstandard.ZstdCompressor().copy_stream(fi, fo)
        names.append(f.name + ".zstd")
    kind = "mcap" if names[0].endswith(".mcap.zstd") else "sqlite3"
    _metadata(dst_dir, names, kind, "file")
    return dst_dir


def _metadata(dst_dir, names, storage, mode):
    import yaml
    info = {"version": 9, "storage_identifier": storage, "relative_file_paths": names,
            "compression_format": "zstd", "compression_mode": mode.upper(),
            "topics_with_message_count": []}
    (dst_dir / "metadata.yaml").write_text(yaml.safe_dump(
        {"rosbag2_bagfile_information": info}))


def convert_sqlite3(src_dir, dst_dir):
    """The bag converted to sqlite3 by rosbags' own command-line tool."""
    import pathlib
    import subprocess
    import sys
    exe = pathlib.Path(sys.executable).parent / "rosbags-convert"
    subprocess.run([str(exe), "--src", str(src_dir), "--dst", str(dst_dir),
                    "--dst-storage", "sqlite3"], check=True, capture_output=True, timeout=120)
    return pathlib.Path(dst_dir)


def out_of_log_time_order(mcap_file) -> int:
    """Messages whose log time is before an earlier message's, in file order (what ``mcap
    doctor --strict-message-order`` counts), read by the ``mcap`` package with CRCs checked."""
    from mcap.reader import make_reader
    bad, last = 0, -1
    with open(mcap_file, "rb") as f:
        for _, _, m in make_reader(f, validate_crcs=True).iter_messages(log_time_order=False):
            bad += m.log_time < last
            last = max(last, m.log_time)
    return bad
