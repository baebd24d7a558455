"""Layouts that real tools write (rosbag2's own test bags were studied; each layout is rebuilt
here with the writers we have): WAL-mode sqlite3 on read-only storage, paths with ``#?%`` and
spaces, a folder of separate single-file bags, metadata without its files, listed paths with a
subfolder or the bag's own name (metadata versions 1-9), an unknown serialization format, and
decompression bombs whose frame states its own size. Every one analyses, or exits 2 with one
true error line that is the last line; none writes beside the bag."""
import json
import os
import pathlib
import shutil
import sqlite3
import struct
import subprocess
import sys
import threading
import tracemalloc

import numpy as np
import pytest
import yaml

from bag_helpers import make_bag
from scalf_energy_ros.bag import compression, reader
from scalf_energy_ros.analysis.analyze import analyze_bag
from scalf_energy_ros.bag.errors import BagError

CLI = [sys.executable, "-m", "scalf_energy_ros.cli"]


def run_measured(cmd, timeout=120):
    """A command's status, output and peak RSS in MB (its own, from wait4)."""
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    out, err = [], []
    t1 = threading.Thread(target=lambda: out.append(p.stdout.read()))
    t2 = threading.Thread(target=lambda: err.append(p.stderr.read()))
    t1.start(), t2.start()
    _, status, usage = os.wait4(p.pid, 0)
    t1.join(timeout), t2.join(timeout)
    p.returncode = os.waitstatus_to_exitcode(status)
    return p.returncode, out[0].decode(), err[0].decode(), usage.ru_maxrss / 1024


def analyze_with_peak(bag, tmp_path):
    """``scalf-energy analyze BAG`` in a child that reports its own peak RSS (VmHWM, MB) at exit
    (wait4's ru_maxrss would include the parent's memory at the fork: pytest's, ~400 MB)."""
    report = tmp_path / "vmhwm"
    code = ("import atexit, sys\n"
            f"def hwm():\n    open({str(report)!r}, 'w').write(next(l for l in "
            "open('/proc/self/status') if l.startswith('VmHWM:')).split()[1])\n"
            "atexit.register(hwm)\n"
            "from scalf_energy_ros.cli.main import main\n"
            f"raise SystemExit(main(['analyze', {str(bag)!r}]))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    return r.returncode, r.stdout, r.stderr, int(report.read_text()) / 1024.0


def one_error_last(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    errors = [line for line in lines if line.startswith("scalf-energy: error:")]
    assert len(errors) == 1 and lines[-1] == errors[0], err
    assert "Traceback" not in err
    return errors[0]


def listing(directory: pathlib.Path):
    return sorted(p.name for p in directory.iterdir())


@pytest.fixture(scope="module")
def sqlite_bag(tmp_path_factory, robot, gait):
    path = tmp_path_factory.mktemp("db") / "walk"
    make_bag(path, robot, gait, "sqlite3", seconds=3.0)
    return path


@pytest.fixture(scope="module")
def expected(sqlite_bag, robot):
    return analyze_bag(sqlite_bag, robot).summary


# -- sqlite3: WAL mode, read-only storage, odd paths ----------------------------------------------
def _wal(db: pathlib.Path) -> None:
    with sqlite3.connect(db) as c:
        assert c.execute("PRAGMA journal_mode=WAL").fetchone()[0] == "wal"
    for extra in ("-wal", "-shm"):
        db.with_name(db.name + extra).unlink(missing_ok=True)


@pytest.mark.parametrize("name", ["run#1.db3", "what?.db3", "100%.db3", "my run.db3"])
def test_wal_file_with_an_odd_name_reads_and_writes_nothing_beside(tmp_path, sqlite_bag, robot,
                                                                   expected, name):
    """Before: the URI was cut at '#' or '?' (an empty file 'run' appeared beside 'run#1.db3'
    and a false 'no CylinderState' followed), and a WAL-mode file got -shm/-wal beside it."""
    db = tmp_path / name
    shutil.copyfile(next(sqlite_bag.glob("*.db3")), db)
    _wal(db)
    before = listing(tmp_path)
    res = analyze_bag(db, robot)
    assert listing(tmp_path) == before
    assert res.complete, res.problems
    assert res.summary["energy_j"] == pytest.approx(expected["energy_j"], rel=1e-12)


@pytest.mark.skipif(os.geteuid() != 0 or shutil.which("unshare") is None,
                    reason="a read-only bind mount needs root (CI runs as root)")
def test_wal_bag_on_a_read_only_mount(tmp_path, sqlite_bag, expected):
    """Before: 'unable to open database file', then a false 'no CylinderState topic'."""
    bag = tmp_path / "bag"
    shutil.copytree(sqlite_bag, bag)
    _wal(next(bag.glob("*.db3")))
    mnt = tmp_path / "ro"
    mnt.mkdir()
    script = (f"mount --bind -o ro '{bag}' '{mnt}' && touch '{mnt}/probe' 2>/dev/null && exit 9; "
              f"exec {sys.executable} -m scalf_energy_ros.cli analyze --json '{mnt}'")
    r = subprocess.run(["unshare", "--mount", "sh", "-c", script], capture_output=True,
                       text=True, timeout=120)
    if r.returncode == 9:
        pytest.fail("the bind mount was writable")
    if "mount:" in r.stderr and r.returncode not in (0, 2):
        pytest.skip(f"no mount namespace here: {r.stderr.strip()}")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["summary"]["energy_j"] == pytest.approx(expected["energy_j"])
    assert listing(bag) == listing(sqlite_bag)


def test_a_write_ahead_log_left_by_a_kill_is_read(tmp_path, sqlite_bag, robot, expected):
    """A recording killed in WAL mode has its last messages in <file>-wal only: they are read
    (from a private copy, with a note), and nothing is written beside the bag."""
    bag = tmp_path / "bag"
    shutil.copytree(sqlite_bag, bag)
    db = next(bag.glob("*.db3"))
    live = tmp_path / "live.db3"
    shutil.copyfile(db, live)
    conn = sqlite3.connect(live)
    conn.execute("PRAGMA journal_mode=WAL")
    conn.execute("PRAGMA wal_autocheckpoint=0")
    rows = conn.execute("SELECT topic_id, timestamp, data FROM messages ORDER BY id").fetchall()
    conn.execute("DELETE FROM messages")
    conn.commit()
    conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")        # the file holds no message ...
    conn.executemany("INSERT INTO messages (topic_id, timestamp, data) VALUES (?, ?, ?)", rows)
    conn.commit()                                          # ... the log holds them all
    shutil.copyfile(live, db)
    shutil.copyfile(live.with_name("live.db3-wal"), db.with_name(db.name + "-wal"))
    conn.close()
    before = listing(bag)
    res = analyze_bag(bag, robot)
    assert listing(bag) == before
    assert any("write-ahead log" in str(p) and not p.fatal for p in res.problems)
    assert res.summary["energy_j"] == pytest.approx(expected["energy_j"], rel=1e-12)


# -- a folder of bags, metadata and its files ----------------------------------------------------
def test_a_folder_of_separate_bags_is_never_merged(tmp_path, robot, gait):
    """Before: two complete bags copied into one folder were read as one unfinished recording
    (exit 0 and a cost that was neither bag's)."""
    import dataclasses
    slow = dataclasses.replace(gait, gait_cycle=0.6)
    make_bag(tmp_path / "a", robot, gait, seconds=3.0)
    make_bag(tmp_path / "b", robot, slow, seconds=3.0)
    flat = tmp_path / "flat"
    flat.mkdir()
    for b in ("a", "b"):
        shutil.copyfile(tmp_path / b / f"{b}_0.mcap", flat / f"{b}_0.mcap")
    with pytest.raises(BagError, match="2 separate bags"):
        reader.open_bag(flat)
    status, out, err, _ = run_measured(CLI + ["analyze", "--json", str(flat)])
    assert status == 0, err
    got = {pathlib.Path(r["bag"]).name: r["summary"]["energy_cost_j_per_m"]
           for r in json.loads(out)}
    alone = {f"{b}_0.mcap": analyze_bag(tmp_path / b, robot).summary["energy_cost_j_per_m"]
             for b in ("a", "b")}
    assert got == pytest.approx(alone) and alone["a_0.mcap"] != pytest.approx(alone["b_0.mcap"])


def test_the_parts_of_one_killed_recording_are_still_one(tmp_path, robot, gait):
    make_bag(tmp_path / "run", robot, gait, seconds=2.0)
    killed = tmp_path / "killed"
    killed.mkdir()
    data = (tmp_path / "run" / "run_0.mcap").read_bytes()
    (killed / "killed_0.mcap").write_bytes(data)
    (killed / "killed_1.mcap").write_bytes(data[:len(data) // 2])
    bag = reader.open_bag(killed)
    assert [f.name for f in bag.files] == ["killed_0.mcap", "killed_1.mcap"]
    assert any("metadata.yaml is missing" in str(p) for p in bag.problems)


def _set_listed(bag: pathlib.Path, paths, version=9):
    meta = bag / "metadata.yaml"
    doc = yaml.safe_load(meta.read_text())
    doc["rosbag2_bagfile_information"]["relative_file_paths"] = paths
    doc["rosbag2_bagfile_information"]["version"] = version
    meta.write_text(yaml.safe_dump(doc))


def test_metadata_without_its_files_names_the_missing_file(tmp_path, robot, gait):
    """Before: reported as 'no metadata.yaml'."""
    make_bag(tmp_path / "b", robot, gait, seconds=1.0)
    (tmp_path / "b" / "b_0.mcap").unlink()
    status, out, err, _ = run_measured(CLI + ["analyze", str(tmp_path / "b")])
    line = one_error_last(err)
    assert status == 2 and "lists 1 storage file, and none is there" in line
    assert str(tmp_path / "b" / "b_0.mcap") in line


def test_a_listed_file_that_is_missing_is_one_error_line(tmp_path, robot, gait):
    """Before: two error lines. Now the file that is there is analysed and the missing one
    is named, resolved as rosbag2 resolves it, in one line, the last."""
    make_bag(tmp_path / "b", robot, gait, seconds=1.0)
    _set_listed(tmp_path / "b", ["b_0.mcap", "b_1.mcap"])
    status, out, err, _ = run_measured(CLI + ["analyze", str(tmp_path / "b")])
    line = one_error_last(err)
    assert status == 2 and "missing: " + str(tmp_path / "b" / "b_1.mcap") in line
    assert "energy cost" in out


@pytest.mark.parametrize("version, listed", [
    (4, "sub/b_0.mcap.zstd"),      # humble's reindexed file-compression bag
    (3, "b/b_0.mcap.zstd"),        # before version 4: relative to the bag's parent
    (9, "b_0.mcap.zstd"),
    (5, "b_0.mcap.zstd"), (6, "b_0.mcap.zstd"), (7, "b_0.mcap.zstd"), (8, "b_0.mcap.zstd"),
    (1, "b/b_0.mcap.zstd"),
])
def test_listed_paths_resolve_as_rosbag2_and_rosbags_do(tmp_path, robot, gait, version, listed):
    """Before: a humble file-compressed bag listing 'file_compression/x_0.db3.zstd' was
    reported missing a file that is there (rosbags reads all its messages)."""
    make_bag(tmp_path / "plain", robot, gait, seconds=1.0)
    bag = tmp_path / "b"
    bag.mkdir()
    with open(tmp_path / "plain" / "plain_0.mcap", "rb") as fi, \
            open(bag / "b_0.mcap.zstd", "wb") as fo:
        import zstandard
        zstandard.ZstdCompressor().copy_stream(fi, fo)
    shutil.copyfile(tmp_path / "plain" / "metadata.yaml", bag / "metadata.yaml")
    _set_listed(bag, [listed], version)
    opened = reader.open_bag(bag)
    assert opened.files == [(bag / "b_0.mcap.zstd").resolve()] and not opened.problems
    res = analyze_bag(bag, robot)
    assert res.complete and res.summary["samples_used"] > 100


def test_nothing_to_analyse_names_what_the_bag_has(tmp_path):
    from scalf_energy_ros.bag.writer import write_messages
    from bag_helpers import odom_msg
    write_messages(tmp_path / "odom_only", [("/odom", "nav_msgs/msg/Odometry", 1_000,
                                             odom_msg(1.0, 0.0))])
    status, out, err, _ = run_measured(CLI + ["analyze", str(tmp_path / "odom_only")])
    line = one_error_last(err)
    assert status == 2 and "it has: /odom (nav_msgs/msg/Odometry)" in line


def test_an_unknown_serialization_format_is_a_note(tmp_path, robot, gait):
    make_bag(tmp_path / "b", robot, gait, seconds=1.0)
    meta = tmp_path / "b" / "metadata.yaml"
    doc = yaml.safe_load(meta.read_text())
    for t in doc["rosbag2_bagfile_information"]["topics_with_message_count"]:
        t["topic_metadata"]["serialization_format"] = "wrong_format"
    meta.write_text(yaml.safe_dump(doc))
    res = analyze_bag(tmp_path / "b", robot)
    notes = [p for p in res.problems if "serialization_format" in str(p)]
    assert len(notes) == 1 and not notes[0].fatal and "'wrong_format'" in str(notes[0])


# -- decompression bombs whose frame states its own size -----------------------------------------
GIB = 1 << 30


def _zstd_bomb(size=GIB) -> bytes:
    import zstandard
    c = zstandard.ZstdCompressor().compressobj(size=size)
    zero = bytes(1 << 20)
    return b"".join([c.compress(zero) for _ in range(size >> 20)] + [c.flush()])


def _lz4_bomb(size=GIB) -> bytes:
    import lz4.frame
    c = lz4.frame.LZ4FrameCompressor(content_checksum=False)
    zero = bytes(1 << 20)
    parts = [c.begin(source_size=size)] + [c.compress(zero) for _ in range(size >> 20)]
    return b"".join(parts + [c.flush()])


def _record(op: int, body: bytes) -> bytes:
    return bytes([op]) + struct.pack("<Q", len(body)) + body


def _s(text: str) -> bytes:
    return struct.pack("<I", len(text)) + text.encode()


def _mcap_with_chunk(path: pathlib.Path, kind: str, frame: bytes, declared: int) -> None:
    """An MCAP whose one chunk declares ``declared`` bytes but holds ``frame``."""
    body = (struct.pack("<QQQI", 0, 0, declared, 0) + _s(kind) + struct.pack("<Q", len(frame))
            + frame)
    magic = b"\x89MCAP0\r\n"
    path.write_bytes(magic + _record(0x01, _s("ros2") + _s("tests")) + _record(0x06, body)
                     + _record(0x02, struct.pack("<QQI", 0, 0, 0)) + magic)


@pytest.mark.parametrize("kind", ["zstd", "lz4"])
def test_a_chunk_bomb_that_states_its_size_costs_nothing(tmp_path, kind):
    """Before: a 32 kB file whose chunk declares 100 bytes and whose zstd frame states 1 GiB
    made analyze allocate 1 GiB (peak RSS 1,092 MB): zstandard ignores max_output_size for
    a frame that states its content size."""
    frame = _zstd_bomb() if kind == "zstd" else _lz4_bomb()
    assert len(frame) < 5 << 20
    bomb = tmp_path / "bomb.mcap"
    _mcap_with_chunk(bomb, kind, frame, 100)
    status, out, err, peak = analyze_with_peak(bomb, tmp_path)
    line = one_error_last(err)
    assert status == 2 and "unreadable chunk" in line and "more than 100 bytes" in line
    assert peak < 400, f"peak RSS {peak:.0f} MB"


@pytest.mark.parametrize("kind", ["zstd", "lz4"])
def test_bounded_decompression_allocates_no_more_than_its_bound(kind):
    frame = _zstd_bomb(256 << 20) if kind == "zstd" else _lz4_bomb(256 << 20)
    tracemalloc.start()
    try:
        with pytest.raises(compression.CompressionError, match="more than 1000 bytes"):
            compression.decompress_bounded(frame, kind, 1000)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < len(frame) + (8 << 20)
    with pytest.raises(compression.CompressionError, match="truncated"):
        compression.decompress_bounded(frame[:len(frame) // 2], kind, 512 << 20)


def test_a_message_bomb_is_dropped_within_its_bound(monkeypatch):
    monkeypatch.setattr(compression, "MAX_MESSAGE_BYTES", 1 << 20)
    frame = _zstd_bomb(64 << 20)
    batch = reader.RawBatch("/scalf/cylinder_states", "x", np.array([1]), np.array([0]),
                            np.array([len(frame)]), frame)
    tracemalloc.start()
    try:
        out, bad = compression.decompress_messages(batch)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert bad == 1 and len(out) == 0 and peak < 16 << 20
