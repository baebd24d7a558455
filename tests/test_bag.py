"""rosbag2 bags: write real bags (MCAP, sqlite3), analyse them, and every kind of bad bag."""
import json
import math
import pathlib
import shutil
import subprocess
import sys

import pytest

from bag_helpers import T0, make_bag, simulated_messages
from scalf_energy_ros.analysis.analyze import analyze_bag
from scalf_energy_ros.bag.writer import DurableBagWriter, write_messages
from scalf_energy_ros.cli.main import main
from scalf_energy_ros.monitor.monitor import EnergyMonitorCore
from scalf_energy_ros.monitor.schedule import GaitSegment
from scalf_energy_ros.model.prediction.energy import predict_energy

REPO = pathlib.Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def mcap_bag(tmp_path_factory, robot, gait):
    path = tmp_path_factory.mktemp("bags") / "walk"
    make_bag(path, robot, gait, "mcap")
    return path


def live_core(robot, gait, t, length, force):
    core = EnergyMonitorCore(robot)
    core.set_gait(GaitSegment(gait, "paper", T0, 0.0))
    for i in range(t.size):
        core.add_cylinder_state(t[i], list(robot.actuator_names), length[i].ravel(),
                                force[i].ravel())
    core.flush()
    return core


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_analysis_equals_the_live_monitor_code(tmp_path, robot, gait, storage):
    t, length, force = make_bag(tmp_path / "b", robot, gait, storage, odom=False)
    res = analyze_bag(tmp_path / "b", robot)
    assert res.ok, res.problems
    core = live_core(robot, gait, t, length, force)
    snap = core.snapshot()
    assert res.summary["samples_used"] == t.size
    assert res.summary["energy_j"] == pytest.approx(snap["energy"], rel=1e-9)
    assert res.summary["energy_cost_last_cycles_j_per_m"] == pytest.approx(snap["energy_cost"], rel=1e-9)
    assert res.summary["whole_cycles"] == snap["cycles_completed"] == 4
    pred = predict_energy(robot, gait)
    assert res.prediction["energy_cost_j_per_m"] == pytest.approx(float(pred.energy_cost))
    assert res.cycles[0]["total_energy_j"] == pytest.approx(float(pred.leg_energy.sum()), rel=5e-3)
    assert sum(v["energy_j"] for v in res.joints.values()) == pytest.approx(res.summary["energy_j"], rel=1e-9)
    assert res.summary["stance_energy_j"] + res.summary["swing_energy_j"] == pytest.approx(res.summary["energy_j"])
    assert res.gait["duty_cycle"] == gait.duty_cycle


def test_odometry_from_the_bag(mcap_bag, robot):
    res = analyze_bag(mcap_bag, robot)
    assert res.summary["distance_source"] == "odometry"
    assert res.cycles[0]["distance_m"] == pytest.approx(0.5, rel=1e-6)


def test_time_window(mcap_bag, robot):
    full = analyze_bag(mcap_bag, robot)
    part = analyze_bag(mcap_bag, robot, start=1.0, end=2.0)
    assert part.summary["integrated_time_s"] == pytest.approx(1.0, abs=0.01)
    assert part.summary["energy_j"] == pytest.approx(full.summary["energy_j"] / full.summary["integrated_time_s"], rel=0.02)


def test_reader_needs_no_ros(mcap_bag):
    """The analyser runs in a process that cannot import rclpy or compiled messages."""
    code = ("import sys\n"
            "class Block:\n"
            "    def find_spec(self, name, path=None, target=None):\n"
            "        if name.split('.')[0] in ('rclpy', 'scalf_energy_msgs', 'std_msgs', 'rosidl_runtime_py'):\n"
            "            raise ImportError('blocked ' + name)\n"
            "sys.meta_path.insert(0, Block())\n"
            "from scalf_energy_ros.cli.main import main\n"
            f"raise SystemExit(main(['analyze', {str(mcap_bag)!r}, '--json']))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                       cwd=REPO)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["summary"]["samples_used"] > 1000


@pytest.mark.slow
def test_cli_reports_and_plots(tmp_path, mcap_bag, capsys):
    other = tmp_path / "beta04"
    from scalf_energy_ros.model.description.config import load_config
    robot, gait, _ = load_config()
    make_bag(other, robot, gait.replace(duty_cycle=0.4), "sqlite3")
    out = tmp_path / "report"
    assert main(["analyze", str(mcap_bag), str(other), "--out", str(out), "--csv"]) == 0
    rows = capsys.readouterr().out.strip().splitlines()
    assert rows[0].startswith("bag,storage,topic") and len(rows) == 3
    report = json.loads((out / "report.json").read_text())
    assert len(report) == 2 and report[1]["gait"]["duty_cycle"] == 0.4
    for key in ("summary", "legs", "joints", "phases", "cycles", "prediction"):
        assert key in report[0]
    md = (out / "report.md").read_text()
    assert md.count("| bag |") == 1 and str(other) in md
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs == sorted([f"{stem}_{kind}.png" for stem in (mcap_bag.name, other.name)
                           for kind in ("rf_leg", "cycles", "energy_flow")]
                          + ["fleet_cost_velocity.png", "fleet_ratio.png"])
    for png in pngs:
        assert (out / png).read_bytes()[:4] == b"\x89PNG" and f"]({png})" in md
    assert (out / "cycles.csv").read_text().count("\n") > 5


def _cut(src: pathlib.Path, dst: pathlib.Path, frac: float) -> pathlib.Path:
    shutil.copytree(src, dst)
    mcap = next(dst.glob("*.mcap"))
    data = mcap.read_bytes()
    mcap.write_bytes(data[:int(len(data) * frac)])
    return dst


def run_analyze(*args):
    exe = [sys.executable, "-m", "scalf_energy_ros.cli", "analyze", *map(str, args)]
    return subprocess.run(exe, capture_output=True, text=True, timeout=120, cwd=REPO)


def assert_note(r, *needles):
    """A complete analysis with something to say: exit 0, the notes listed, no error line."""
    assert r.returncode == 0, r.stdout + r.stderr
    assert "Traceback" not in r.stderr and "scalf-energy: error:" not in r.stderr, r.stderr
    notes = [line for line in r.stderr.splitlines() if line.startswith("scalf-energy: note:")]
    for needle in needles:
        assert any(needle in line for line in notes), (needle, notes)


def assert_clean_error(r, *needles):
    assert r.returncode == 2, r.stdout + r.stderr
    assert "Traceback" not in r.stderr
    errors = [line for line in r.stderr.splitlines() if line.startswith("scalf-energy: error:")]
    assert errors, r.stderr
    for needle in needles:
        assert any(needle in line for line in errors), (needle, errors)


def test_truncated_mcap_mid_chunk(tmp_path, mcap_bag, robot):
    bad = _cut(mcap_bag, tmp_path / "cut", 0.6)
    r = run_analyze(bad, "--json")
    assert_clean_error(r, "truncated in the middle of a chunk", str(next(bad.glob("*.mcap"))))
    part = json.loads(r.stdout)["summary"]
    full = analyze_bag(mcap_bag, robot).summary
    assert 0.2 * full["samples_used"] < part["samples_used"] < full["samples_used"]


def test_corrupted_bytes_found_by_the_chunk_crc(tmp_path, mcap_bag):
    """The package's MCAP writer stores chunk CRCs: a smashed chunk is reported and skipped
    (rosbags' writer leaves them 0, and smashed bytes there changed results with exit 0)."""
    bad = tmp_path / "corrupt"
    shutil.copytree(mcap_bag, bad)
    mcap = next(bad.glob("*.mcap"))
    data = bytearray(mcap.read_bytes())
    mid = len(data) // 2
    data[mid] ^= 0x01                             # one flipped bit in the chunk
    mcap.write_bytes(bytes(data))
    r = run_analyze(bad, "--json")
    assert_clean_error(r, "checksum mismatch", str(mcap))


def test_corrupted_bytes_without_crc(tmp_path, robot, gait):
    """A bag whose chunks have no CRC (rosbags' writer): smashed bytes inside a chunk are
    found by the record structure; the rest is analysed."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from scalf_energy_ros.bag.typestore import typestore
    msgs, *_ = simulated_messages(robot, gait, seconds=3.0)
    path = tmp_path / "nocrc"
    store = typestore()
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conns = {}
        for topic, msgtype, stamp, msg in msgs:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, msgtype, typestore=store)
            w.write(conns[topic], stamp, bytes(store.serialize_cdr(msg, msgtype)))
    mcap = next(path.glob("*.mcap"))
    data = bytearray(mcap.read_bytes())
    mid = len(data) // 2
    data[mid:mid + 64] = b"\xff" * 64
    mcap.write_bytes(bytes(data))
    r = run_analyze(path, "--json")
    assert_clean_error(r, "corrupted", str(mcap))
    assert json.loads(r.stdout)["summary"]["samples_used"] > 100


def test_missing_metadata_yaml(tmp_path, mcap_bag):
    bad = tmp_path / "nometa"
    shutil.copytree(mcap_bag, bad)
    (bad / "metadata.yaml").unlink()
    r = run_analyze(bad, "--json")
    assert_note(r, "metadata.yaml is missing", str(bad))
    assert json.loads(r.stdout)["summary"]["samples_used"] > 1000


def test_unknown_message_type(tmp_path, robot, gait):
    msgs, *_ = simulated_messages(robot, gait, seconds=1.0, odom=False)
    path = tmp_path / "unknown"
    w = DurableBagWriter(path, "mcap")
    w.add_topic("/mystery", "mystery_msgs/msg/Thing", msgdef="not a msg {{{",
                rihs01="RIHS01_" + "0" * 64)
    w.write("/mystery", int(T0 * 1e9), b"\x00\x01\x00\x00garbage")
    from scalf_energy_ros.bag.typestore import typestore
    for topic, msgtype, stamp, msg in msgs:
        w.add_topic(topic, msgtype)
        w.write(topic, stamp, bytes(typestore().serialize_cdr(msg, msgtype)))
    w.close()
    r = run_analyze(path, "--json")
    assert_note(r, "unknown message type", "/mystery")
    assert json.loads(r.stdout)["summary"]["samples_used"] > 100


def test_no_cylinder_topic(tmp_path, robot, gait):
    msgs, *_ = simulated_messages(robot, gait, seconds=0.5)
    path = tmp_path / "nocyl"
    write_messages(path, [m for m in msgs if m[0] != "/scalf/cylinder_states"], "mcap")
    r = run_analyze(path)
    assert_clean_error(r, "no CylinderState topic", str(path))


def test_messages_out_of_time_order(tmp_path, robot, gait):
    msgs, *_ = simulated_messages(robot, gait, seconds=1.0, odom=False)
    cyl = [i for i, m in enumerate(msgs) if m[0] == "/scalf/cylinder_states"]
    for a, b in ((cyl[100], cyl[300]), (cyl[200], cyl[250])):
        ta, tb = msgs[a], msgs[b]
        msgs[a] = (ta[0], ta[1], ta[2], tb[3])   # swap contents, keep receive times
        msgs[b] = (tb[0], tb[1], tb[2], ta[3])
    path = tmp_path / "order"
    write_messages(path, msgs, "sqlite3")
    r = run_analyze(path, "--json")
    assert_note(r, "out of time order", str(path))
    s = json.loads(r.stdout)["summary"]
    # Message 100 carries the stamp of 300 (0.4 s ahead, inside max_future): accepted after a
    # gap; the 9 messages after it are behind that stamp and rejected, the 10th
    # (clock_jump_samples) re-bases the stream; message 300 (stamped as 100) is then behind:
    # 9 + 1. Message 200 carries the stamp of 250 (0.1 s ahead): the same again, 9 + 1. The
    # old rule (a stamp must exceed the largest seen) rejected 200 messages here.
    assert s["rejections"]["time stamp not increasing"] == 20
    assert s["samples_used"] == len(cyl) - 20
    assert s["clock_jumps"] >= 2          # the two re-basings back, at least


@pytest.mark.parametrize("make, words", [
    ("empty_dir", "not a rosbag2 bag, nor a directory of bags"),
    ("random_file", "not a rosbag2 bag, nor a directory of bags"),
    ("missing", "no such file or directory"),
    ("text_mcap", "not an MCAP file (bad magic)")])
def test_not_a_bag(tmp_path, make, words):
    path = tmp_path / "x"
    if make == "empty_dir":
        path.mkdir()
    elif make == "random_file":
        path.mkdir()
        (path / "notes.txt").write_text("hello")
    elif make == "text_mcap":
        path = tmp_path / "x.mcap"
        path.write_text("definitely not mcap")
    r = run_analyze(path)
    assert_clean_error(r, str(path))
    assert words in r.stderr, r.stderr


def test_corrupted_sqlite(tmp_path, robot, gait):
    make_bag(tmp_path / "s", robot, gait, "sqlite3", seconds=0.5)
    db = next((tmp_path / "s").glob("*.db3"))
    data = bytearray(db.read_bytes())
    data[100:4000] = b"\x00" * 3900
    db.write_bytes(bytes(data))
    r = run_analyze(tmp_path / "s")
    assert_clean_error(r, str(db))


def test_a_bag_with_several_gaits_reports_each(tmp_path, robot, gait):
    """Two gait messages (the second from 1.5 s, as energy_optimizer or an operator makes
    them): each whole cycle counts for the gait in force at its start, and each gait's cost is
    its cycles' energy over their distance."""
    from bag_helpers import T0, gait_msg, simulated_messages
    from scalf_energy_ros.bag.typestore import GAIT_PARAMETERS
    from scalf_energy_ros.bag.writer import write_messages
    msgs, *_ = simulated_messages(robot, gait, seconds=4.0)
    second = gait.replace(step_length=0.2)
    at = int((T0 + 1.5) * 1e9)
    msgs.append(("/scalf/gait_parameters", GAIT_PARAMETERS, at, gait_msg(second, begin=T0 + 1.5)))
    msgs.sort(key=lambda m: m[2])
    write_messages(tmp_path / "two", msgs, "mcap")
    res = analyze_bag(tmp_path / "two", robot)
    assert [g["step_length"] for g in res.gaits] == [gait.step_length, 0.2]
    assert sum(g["whole_cycles"] for g in res.gaits) == res.summary["whole_cycles"]
    for g in res.gaits:
        mine = [c for c in res.cycles if (c["start"] >= T0 + 1.5) == (g["step_length"] == 0.2)]
        assert g["whole_cycles"] == len(mine)
        assert g["energy_cost_j_per_m"] == pytest.approx(
            sum(c["total_energy_j"] for c in mine) / sum(c["distance_m"] for c in mine))
        # its steady walk: the cycles after its first three (analysis/steady.py)
        steady = mine[3:]
        assert g["steady_cycles"] == len(steady)
        if steady:
            assert g["steady_energy_cost_j_per_m"] == pytest.approx(
                sum(c["total_energy_j"] for c in steady) / sum(c["distance_m"] for c in steady))
        else:                         # the first gait: 1.5 s, no whole cycle after three
            assert math.isnan(g["steady_energy_cost_j_per_m"])
    assert [g["steady_cycles"] > 0 for g in res.gaits] == [False, True]
    from scalf_energy_ros.analysis.report import as_dict
    assert len(as_dict(res)["gaits"]) == 2
