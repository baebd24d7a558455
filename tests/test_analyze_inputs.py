"""`analyze` on bags from elsewhere: rosbag2's compressed bags (made by rosbags-convert, a tool
this package did not write), bags with other vendors' topics, JointState bags; and its exit
status: 0 when the analysis ran, 2 when a bag or the requested topic could not be read."""
import json
import pathlib
import shutil
import struct
import subprocess
import sys

import numpy as np
import pytest

from bag_helpers import T0, make_bag, simulated_messages
from scalf_energy_ros.bag.writer import write_messages

REPO = pathlib.Path(__file__).resolve().parents[1]
CONVERT = pathlib.Path(sys.executable).parent / "rosbags-convert"


def analyze(*args):
    exe = [sys.executable, "-m", "scalf_energy_ros.cli", "analyze", *map(str, args)]
    return subprocess.run(exe, capture_output=True, text=True, timeout=120, cwd=REPO)


def lines(r, kind):
    return [line for line in r.stderr.splitlines() if line.startswith(f"scalf-energy: {kind}:")]


@pytest.fixture(scope="module")
def plain(tmp_path_factory, robot, gait):
    path = tmp_path_factory.mktemp("plain") / "walk"
    make_bag(path, robot, gait, "mcap", seconds=3.0)
    r = analyze(path, "--json")
    assert r.returncode == 0, r.stderr
    return path, json.loads(r.stdout)["summary"]


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
@pytest.mark.parametrize("mode", ["message", "file"])
@pytest.mark.slow
def test_rosbag2_zstd_compressed_bags(tmp_path, plain, storage, mode):
    src, expected = plain
    dst = tmp_path / f"{storage}_{mode}"
    subprocess.run([str(CONVERT), "--src", str(src), "--dst", str(dst), "--dst-storage", storage,
                    "--compress", "zstd", "--compress-mode", mode], check=True,
                   capture_output=True, timeout=120)
    if mode == "file":
        assert any(f.suffix == ".zstd" for f in dst.iterdir())
    r = analyze(dst, "--json")
    assert r.returncode == 0 and not lines(r, "error"), r.stderr
    got = json.loads(r.stdout)["summary"]
    assert got["samples_used"] == expected["samples_used"]
    assert got["energy_j"] == pytest.approx(expected["energy_j"], rel=1e-12)
    assert got["whole_cycles"] == expected["whole_cycles"] and got["whole_cycles"] > 0


def test_file_compressed_bomb_is_bounded(tmp_path, plain):
    """A 200 kB .mcap.zstd that would decompress to 4 GiB: stopped at 200x its size. The
    zeros are 256 frames of 16 MiB after the bag's frame (a zstd file may hold many frames,
    as pzstd writes them), so the bomb is cheap to build."""
    import zstandard
    src, _ = plain
    mcap = next(src.glob("*.mcap")).read_bytes()
    cctx = zstandard.ZstdCompressor(level=19)
    body = cctx.compress(mcap) + cctx.compress(b"\0" * (1 << 24)) * 256
    bag = tmp_path / "bomb.mcap.zstd"
    bag.write_bytes(body)
    assert len(body) < 1 << 20
    r = analyze(bag, "--json")
    errors = lines(r, "error")
    assert r.returncode == 2 and any("decompresses to more than" in e for e in errors), r.stderr
    assert json.loads(r.stdout)["summary"]["samples_used"] > 1000      # the bag before it


def test_a_file_of_many_zstd_frames_is_read_whole(tmp_path, plain):
    """zstd files may be frames end to end (pzstd writes them so; so does `cat a.zst b.zst`):
    the bag compressed in two frames by the zstd tool analyses to the uncompressed bag."""
    src, expected = plain
    if shutil.which("zstd") is None:
        pytest.skip("the zstd command-line tool is not installed")
    mcap = next(src.glob("*.mcap"))
    data = mcap.read_bytes()
    dst = tmp_path / "frames"
    shutil.copytree(src, dst)
    (dst / mcap.name).unlink()
    frames = []
    for part in (data[:len(data) // 2], data[len(data) // 2:]):
        z = subprocess.run(["zstd", "-q", "-c", "-"], input=part, capture_output=True,
                           check=True, timeout=60)
        frames.append(z.stdout)
    (dst / f"{mcap.name}.zstd").write_bytes(b"".join(frames))
    meta = (dst / "metadata.yaml").read_text()
    meta = meta.replace(mcap.name, f"{mcap.name}.zstd")
    meta = meta.replace("compression_format: ''", "compression_format: zstd")
    meta = meta.replace("compression_mode: ''", "compression_mode: FILE")
    (dst / "metadata.yaml").write_text(meta)
    r = analyze(dst, "--json")
    assert r.returncode == 0 and not lines(r, "error"), r.stderr
    got = json.loads(r.stdout)["summary"]
    assert got["samples_used"] == expected["samples_used"]
    assert got["energy_j"] == pytest.approx(expected["energy_j"], rel=1e-12)


def test_a_vendor_topic_of_unknown_type_is_a_note(tmp_path, robot, gait):
    msgs, *_ = simulated_messages(robot, gait, seconds=2.0)
    path = tmp_path / "vendor"
    from scalf_energy_ros.bag.writer import DurableBagWriter
    from scalf_energy_ros.bag.typestore import typestore
    w = DurableBagWriter(path, "sqlite3")
    w.add_topic("/pump/status", "vendor_msgs/msg/PumpStatus",
                msgdef="float64 pressure\nfloat64 flow\n", rihs01="RIHS01_" + "1" * 64)
    w.write("/pump/status", int(T0 * 1e9), b"\x00\x01\x00\x00" + struct.pack("<dd", 2e7, 1e-3))
    for topic, msgtype, stamp, msg in msgs:
        w.add_topic(topic, msgtype)
        w.write(topic, stamp, bytes(typestore().serialize_cdr(msg, msgtype)))
    w.close()
    r = analyze(path, "--json")
    assert r.returncode == 0 and not lines(r, "error"), r.stderr
    assert any("/pump/status (vendor_msgs/msg/PumpStatus)" in n for n in lines(r, "note"))
    report = json.loads(r.stdout)
    assert report["complete"] is True and report["errors"] == []


def test_rejected_samples_are_counted_not_failures(tmp_path, robot, gait):
    msgs, *_ = simulated_messages(robot, gait, seconds=2.0, odom=False)
    cyl = [i for i, m in enumerate(msgs) if m[0] == "/scalf/cylinder_states"]
    for i in cyl[100:105]:
        topic, msgtype, stamp, msg = msgs[i]
        msg.length[0] = np.nan
    path = tmp_path / "rejects"
    write_messages(path, msgs, "mcap")
    r = analyze(path, "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["summary"]["rejections"] == {"non-finite value": 5}


def test_nothing_to_analyse_is_one_error_and_no_report(tmp_path, robot, gait):
    msgs, *_ = simulated_messages(robot, gait, seconds=1.0)
    path = tmp_path / "gait_only"
    write_messages(path, [m for m in msgs if m[0] != "/scalf/cylinder_states"], "mcap")
    r = analyze(path)
    assert r.returncode == 2 and len(lines(r, "error")) == 1, r.stderr
    assert "nothing to analyse" in lines(r, "error")[0]
    assert r.stdout.strip() == ""                                      # no all-zero report


def test_requested_topic_missing(plain):
    src, _ = plain
    r = analyze(src, "--topic", "/nope")
    assert r.returncode == 2 and r.stdout.strip() == "", r.stdout
    errors = lines(r, "error")
    assert len(errors) == 1 and "requested topic /nope is not in the bag" in errors[0], r.stderr


def test_joint_state_bag_is_analysed_as_the_live_path(tmp_path, robot, gait):
    """A bag of an electric robot: sensor_msgs/JointState with velocity and effort, and the
    package's own setpoints beside it (which must not be taken for measurements)."""
    from bag_helpers import stamp
    from scalf_energy_ros.bag.typestore import typestore
    from scalf_energy_ros.monitor.monitor import EnergyMonitorCore
    from scalf_energy_ros.model.sensing.sensors import simulate_sensors
    T = typestore().types
    t = np.arange(0.0, 3.0, 0.002)
    _, _, state = simulate_sensors(robot, gait, t)
    names = list(robot.joint_names_full)
    msgs = []
    for i in range(t.size):
        header = T["std_msgs/msg/Header"](stamp=stamp(T0 + t[i]), frame_id="")
        js = T["sensor_msgs/msg/JointState"](
            header=header, name=names, position=state.theta[i].ravel(),
            velocity=state.theta_dot[i].ravel(), effort=state.torque[i].ravel())
        log = int((T0 + t[i]) * 1e9) + 2
        msgs.append(("/joint_states", "sensor_msgs/msg/JointState", log, js))
        zero = T["sensor_msgs/msg/JointState"](header=header, name=names,
                                               position=np.zeros(8), velocity=np.ones(8),
                                               effort=np.full(8, 1e3))
        msgs.append(("/scalf/joint_setpoints", "sensor_msgs/msg/JointState", log + 1, zero))
    path = tmp_path / "electric"
    write_messages(path, msgs, "mcap")
    r = analyze(path, "--json")
    assert r.returncode == 0, r.stderr
    report = json.loads(r.stdout)
    assert report["topic"] == "/joint_states"
    core = EnergyMonitorCore(robot)
    for i in range(t.size):
        core.add_joint_state(T0 + t[i], names, state.theta_dot[i].ravel().tolist(),
                             state.torque[i].ravel().tolist())
    core.flush()
    assert report["summary"]["samples_used"] == t.size
    assert report["summary"]["energy_j"] == pytest.approx(core.snapshot()["energy"], rel=1e-12)


@pytest.mark.slow    # a twin walk or a long stream: over the fast lane's 2 s
def test_cylinders_silent_for_a_while_are_a_note_never_zero(tmp_path, robot, gait):
    """The rolling hips' cylinders drop out of 100 messages (a sensor board rebooting): those
    samples are rejected whole, the report names the cylinders, and the energy is that of the
    samples that had all twelve."""
    msgs, *_ = simulated_messages(robot, gait, seconds=2.0, odom=False)
    cyl = [i for i, m in enumerate(msgs) if m[0] == "/scalf/cylinder_states"]
    roll = [n for n in robot.actuator_names if n.endswith("roll_cylinder")]
    for i in cyl[300:400]:
        msg = msgs[i][3]
        keep = [k for k, n in enumerate(msg.name) if n not in roll]
        msg.name = [msg.name[k] for k in keep]
        msg.length, msg.force = msg.length[keep], msg.force[keep]
    path = tmp_path / "silent"
    write_messages(path, msgs, "mcap")
    r = analyze(path, "--json")
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)["summary"]
    assert summary["rejections"] == {"missing actuator": 100}
    assert summary["silent_actuator_names"] == sorted(roll) and len(roll) == 4
    assert summary["gaps"] == 1                 # the 0.1 s without them is not integrated
    text = analyze(path, "--out", tmp_path / "report")
    assert text.returncode == 0, text.stderr
    assert "note: silent cylinders " + ", ".join(sorted(roll)) in text.stdout
    assert "absent from 100 sample(s)" in (tmp_path / "report" / "report.md").read_text()
