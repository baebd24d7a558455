"""One recording, one answer: the twin demo's own bag (the recorder's file, real DDS timing)
rewritten by other writers in other layouts analyses to the same numbers, and ``recover`` of
that bag cut anywhere writes in log-time order.

Before the log-time merge the same 20 s recording gave 771.55 J/m as recorded, 801.80 J/m with
8 MiB chunks and 784.41 J/m converted to sqlite3: a cycle closed before its chunk's odometry
was read and silently took the gait's nominal distance."""
import subprocess
import sys

import pytest

pytest.importorskip("rclpy")

from bag_helpers import (compress_file_mode, convert_sqlite3, out_of_log_time_order,  # noqa: E402
                         rewrite_mcap)
from ros_harness import next_domain, ros_env  # noqa: E402
from scalf_energy_ros.bag import reader  # noqa: E402
from scalf_energy_ros.analysis.analyze import analyze_bag  # noqa: E402

pytestmark = pytest.mark.ros

LAYOUTS = {
    "chunks_64KiB": dict(chunk_size=64 << 10),
    "chunks_1MiB": dict(chunk_size=1 << 20),
    "chunks_8MiB": dict(chunk_size=8 << 20),
    "zstd_chunks": dict(chunk_size=256 << 10, compression="zstd"),
    "lz4_chunks": dict(chunk_size=512 << 10, compression="lz4"),
    "zstd_messages": dict(chunk_size=1 << 20, message_zstd=True),
    "unchunked": dict(chunk_size=None),        # every message a top-level record
}


@pytest.fixture(scope="module")
def twin_bag(tmp_path_factory):
    """The bag the demo's recorder wrote while the twin walked (8 s)."""
    out = tmp_path_factory.mktemp("twin_demo")
    r = subprocess.run([sys.executable, "-m", "scalf_energy_ros.cli", "demo", "--duration", "8",
                        "--out", str(out)], capture_output=True, text=True, timeout=240,
                       env=ros_env(next_domain()))
    assert r.returncode == 0, r.stdout + r.stderr
    return next(out.glob("bag_*"))


def _numbers(res):
    s = res.summary
    keys = ("samples_used", "energy_j", "distance_m", "whole_cycles", "energy_cost_j_per_m",
            "stance_energy_j", "swing_energy_j", "cycles_without_odometry")
    return ({k: s[k] for k in keys},
            [(c["start"], c["distance_m"], c["total_energy_j"]) for c in res.cycles])


def _same(a, b):
    (sa, ca), (sb, cb) = a, b
    assert sa.keys() == sb.keys()
    for k in sa:
        assert sa[k] == pytest.approx(sb[k], rel=1e-9, abs=1e-9), k
    assert len(ca) == len(cb)
    for x, y in zip(ca, cb):
        assert x == pytest.approx(y, rel=1e-9, abs=1e-9)


def test_one_recording_gives_one_answer_in_every_layout(twin_bag, tmp_path, robot):
    base = analyze_bag(twin_bag, robot)
    assert base.ok, base.problems
    expected = _numbers(base)
    assert expected[0]["whole_cycles"] >= 5 and expected[0]["cycles_without_odometry"] == 0
    assert all(c["distance_source"] == "odometry" for c in base.cycles)
    source = next(twin_bag.glob("*.mcap"))
    bags = {name: rewrite_mcap(source, tmp_path / name, **kw) for name, kw in LAYOUTS.items()}
    bags["sqlite3_rosbags_convert"] = convert_sqlite3(twin_bag, tmp_path / "sqlite3")
    bags["zstd_file_mode"] = compress_file_mode(twin_bag, tmp_path / "file_mode")
    bags["sqlite3_zstd_file_mode"] = compress_file_mode(bags["sqlite3_rosbags_convert"],
                                                        tmp_path / "sqlite3_file_mode")
    for name, bag in bags.items():
        res = analyze_bag(bag, robot)
        assert res.complete, (name, res.problems)
        _same(_numbers(res), expected)


def test_the_live_cycle_cost_is_the_offline_one_on_the_twin(twin_bag, robot):
    """The monitor's last energy cost over its last whole cycles equals the analysis' cost
    over the same cycles: both take a cycle's distance from odometry at its two boundaries,
    whatever order odometry and cylinder samples arrived in (it was 0.16-1 % apart)."""
    res = analyze_bag(twin_bag, robot)
    live = res.monitor
    assert live and live["gaps"] == 0 and res.summary["gaps"] == 0
    # the cycles the monitor had closed: a cycle ends a derivative window and an odometry
    # message before the monitor can close it, so its last estimate may be stamped just after
    # the end of a cycle it has not yet counted (one run: 2 ms after, 0.6 % off)
    done = [c for c in res.cycles if c["end"] <= live["cycle_end"] + 1e-9][-4:]
    assert len(done) == 4
    cost = sum(c["total_energy_j"] for c in done) / sum(c["distance_m"] for c in done)
    assert cost == pytest.approx(live["energy_cost"], rel=1e-6)


@pytest.mark.parametrize("chunk", [None, 8 << 20])
@pytest.mark.parametrize("cut", [0.3, 0.7, 0.95])
def test_recover_writes_a_cut_recording_in_log_time_order(twin_bag, tmp_path, chunk, cut):
    """The recorder's file (and the same recording with 8 MiB chunks, which the old bounded
    heap of 20,000 messages put 11 messages out of order at a 70 % cut) cut short, recovered:
    no message before an earlier one, checksums valid, every readable message kept."""
    source = next(twin_bag.glob("*.mcap"))
    if chunk is not None:
        source = next(rewrite_mcap(source, tmp_path / "big", chunk_size=chunk).glob("*.mcap"))
    data = source.read_bytes()
    killed = tmp_path / "killed"
    killed.mkdir()
    (killed / "killed_0.mcap").write_bytes(data[:int(len(data) * cut)])
    out = tmp_path / "recovered"
    r = subprocess.run([sys.executable, "-m", "scalf_energy_ros.cli", "recover", str(killed),
                        "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    with reader.BagReader(killed) as bag:
        readable = sum(len(b) for b in bag.batches())
    with reader.BagReader(source.parent) as bag:
        total = sum(len(b) for b in bag.batches())
    assert f"recovered {readable} messages" in r.stdout and readable > 0.5 * cut * total
    files = list(out.glob("*.mcap"))
    assert len(files) == 1 and out_of_log_time_order(files[0]) == 0
