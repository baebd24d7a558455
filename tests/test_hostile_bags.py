"""Hostile bag files: each is read in a child process with a time limit and an address-space
limit, and gives one error line (or a clean partial result), never a hang, a traceback or
unbounded memory."""
import os
import pathlib
import resource
import sqlite3
import struct
import subprocess
import sys
import time

import pytest
import yaml
import zstandard

from bag_helpers import make_bag

REPO = pathlib.Path(__file__).resolve().parents[1]
LIMIT_S = 60
# the analyser's own footprint (Python, numpy, rosbags, matplotlib not loaded) is ~0.5 GiB of
# address space; a 1 GiB decompression bomb must not fit beside it
MEMORY_LIMIT = 1536 << 20


def run_limited(*args):
    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
    exe = [sys.executable, "-m", "scalf_energy_ros.cli", *map(str, args)]
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    start = time.monotonic()
    r = subprocess.run(exe, capture_output=True, text=True, timeout=LIMIT_S, cwd=REPO,
                       preexec_fn=limit, env=env)
    r.elapsed = time.monotonic() - start
    return r


def notes_of(r):
    return [line for line in r.stderr.splitlines() if line.startswith("scalf-energy: note:")]


def errors_of(r):
    assert "Traceback" not in r.stderr and "MemoryError" not in r.stderr, r.stderr[-2000:]
    return [line for line in r.stderr.splitlines() if line.startswith("scalf-energy: error:")]


@pytest.fixture(scope="module")
def sqlite_bag(tmp_path_factory, robot, gait):
    path = tmp_path_factory.mktemp("hostile") / "walk_sqlite"
    make_bag(path, robot, gait, "sqlite3", seconds=1.0, odom=False)
    return path


@pytest.fixture(scope="module")
def mcap_bag(tmp_path_factory, robot, gait):
    path = tmp_path_factory.mktemp("hostile") / "walk_mcap"
    make_bag(path, robot, gait, "mcap", seconds=1.0, odom=False)
    return path


def test_sqlite_ids_with_a_huge_hole(tmp_path, sqlite_bag):
    """Message ids 1 and 2^62: two rows, not 2^62 / 10,000 id ranges (it used to hang)."""
    bag = tmp_path / "holes"
    import shutil
    shutil.copytree(sqlite_bag, bag)
    db = next(bag.glob("*.db3"))
    conn = sqlite3.connect(db)
    n = conn.execute("SELECT COUNT(*) FROM messages").fetchone()[0]
    conn.execute("UPDATE messages SET id = id + ? WHERE id > 2", (2 ** 62,))
    conn.execute("UPDATE messages SET id = ? WHERE id = (SELECT MAX(id) FROM messages)",
                 (2 ** 63 - 1,))
    conn.commit()
    conn.close()
    runs = [run_limited(*cmd) for cmd in (["analyze", bag, "--json"],
                                          ["recover", bag, "--out", tmp_path / "rec"])]
    for r in runs:
        assert r.returncode == 0 and not errors_of(r), r.stderr
        assert r.elapsed < 30
    import json
    s = json.loads(runs[0].stdout)["summary"]
    assert s["samples_used"] == n - 1            # every message, the gait one aside


def _bomb_chunk(usize: int) -> bytes:
    """An MCAP chunk record whose zstd data decompresses to ``usize`` zero bytes."""
    data = zstandard.ZstdCompressor(level=19).compress(b"\0" * usize)
    compression = b"zstd"
    body = (struct.pack("<QQQI", 0, 0, usize, 0) + struct.pack("<I", len(compression))
            + compression + struct.pack("<Q", len(data)) + data)
    return b"\x06" + struct.pack("<Q", len(body)) + body


@pytest.mark.slow
def test_zstd_decompression_bomb(tmp_path, mcap_bag):
    src = next(mcap_bag.glob("*.mcap")).read_bytes()
    bomb = _bomb_chunk(1 << 30)
    assert len(bomb) < 64 << 10
    bag = tmp_path / "bomb.mcap"
    bag.write_bytes(src[:8] + bomb + src[8:])     # right after the magic
    r = run_limited("analyze", bag, "--json")
    errs = errors_of(r)
    assert r.returncode == 2
    assert any("decompression bomb" in e and str(bag) in e for e in errs), errs
    import json
    assert json.loads(r.stdout)["summary"]["samples_used"] > 400   # the rest is analysed


@pytest.mark.parametrize("entry", ["/etc/passwd", "../outside.mcap", "../../x.db3"])
def test_metadata_paths_outside_the_bag_are_ignored(tmp_path, mcap_bag, entry):
    import shutil
    bag = tmp_path / "escape" / "bag"
    shutil.copytree(mcap_bag, bag)
    (tmp_path / "escape" / "outside.mcap").write_bytes(next(bag.glob("*.mcap")).read_bytes())
    meta = bag / "metadata.yaml"
    doc = yaml.safe_load(meta.read_text())
    doc["rosbag2_bagfile_information"]["relative_file_paths"].insert(0, entry)
    meta.write_text(yaml.safe_dump(doc))
    r = run_limited("analyze", bag, "--json")
    assert r.returncode == 0 and not errors_of(r), r.stderr
    assert any("outside the bag directory" in e for e in notes_of(r)), r.stderr
    import json
    s = json.loads(r.stdout)["summary"]
    assert s["samples_used"] == 495  # 1 s at 500 Hz from 10.7 ms: ceil(989.3 / 2)                # the bag's own file, read once


def test_duplicate_metadata_paths_read_once(tmp_path, mcap_bag):
    import shutil
    bag = tmp_path / "dups"
    shutil.copytree(mcap_bag, bag)
    meta = bag / "metadata.yaml"
    doc = yaml.safe_load(meta.read_text())
    name = doc["rosbag2_bagfile_information"]["relative_file_paths"][0]
    doc["rosbag2_bagfile_information"]["relative_file_paths"] = [name, "./" + name] * 1000
    meta.write_text(yaml.safe_dump(doc))
    r = run_limited("analyze", bag, "--json")
    assert r.returncode == 0, r.stderr
    assert r.elapsed < 30
    import json
    assert json.loads(r.stdout)["summary"]["samples_used"] == 495  # 1 s at 500 Hz from 10.7 ms: ceil(989.3 / 2)


@pytest.mark.parametrize("text", ["rosbag2_bagfile_information: 5\n", "[1, 2]\n",
                                  "rosbag2_bagfile_information:\n  relative_file_paths: 7\n",
                                  "rosbag2_bagfile_information: {relative_file_paths: [[a]]}\n",
                                  "a: &a [*a]\n"])
def test_malformed_metadata_reported_and_storage_found_by_name(tmp_path, mcap_bag, text):
    import shutil
    bag = tmp_path / "meta"
    shutil.copytree(mcap_bag, bag)
    (bag / "metadata.yaml").write_text(text)
    r = run_limited("analyze", bag, "--json")
    assert r.returncode == 0 and not errors_of(r), r.stderr       # read by name: complete
    assert any("metadata.yaml is unreadable" in e for e in notes_of(r)), r.stderr


def test_fifo_is_not_opened(tmp_path):
    fifo = tmp_path / "bag.mcap"
    os.mkfifo(fifo)
    r = run_limited("analyze", fifo)          # opening a FIFO for reading would block forever
    errs = errors_of(r)
    assert r.returncode == 2 and errs == [f"scalf-energy: error: {fifo}: not a regular file or "
                                          "directory (a FIFO, socket or device?)"]


def test_huge_record_length_is_skipped(tmp_path, mcap_bag):
    """A chunk record that claims 10 GiB (a flipped length byte) is reported, not read."""
    src = next(mcap_bag.glob("*.mcap")).read_bytes()
    bad = tmp_path / "huge.mcap"
    bad.write_bytes(src[:8] + b"\x06" + struct.pack("<Q", 10 << 30) + src[8:])
    r = run_limited("analyze", bad)
    errs = errors_of(r)
    assert r.returncode == 2 and any("more than 64 MiB: skipped" in e for e in errs), errs
