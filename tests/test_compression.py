"""rosbag2's zstd compression, in this process: the bounds and the faults of bag/compression.py
(the whole-bag tests in test_analyze_inputs.py run `analyze` as a child process)."""
import os
import pathlib

import numpy as np
import pytest

zstandard = pytest.importorskip("zstandard")

from scalf_energy_ros.bag import compression  # noqa: E402
from scalf_energy_ros.bag.batch import RawBatch  # noqa: E402


def _temp_files() -> set:
    import tempfile
    return set(pathlib.Path(tempfile.gettempdir()).glob("scalf_bag_*"))


def test_file_mode_gives_the_bytes_and_removes_its_copy(tmp_path):
    data = os.urandom(3 << 20)                      # several read blocks
    src = tmp_path / "walk_0.mcap.zstd"
    src.write_bytes(zstandard.ZstdCompressor().compress(data))
    before = _temp_files()
    with compression.decompressed_file(src) as plain:
        assert plain.suffix == ".mcap" and plain.read_bytes() == data
    assert not plain.exists() and _temp_files() == before


def test_file_mode_corrupt_stream_is_an_error_after_what_it_could_read(tmp_path):
    good = zstandard.ZstdCompressor().compress(b"x" * 100_000)
    src = tmp_path / "bad.mcap.zstd"
    src.write_bytes(good[:len(good) // 2] + b"\x00" * 64)
    before = _temp_files()
    with pytest.raises(compression.CompressionError, match="corrupted zstd data after"):
        with compression.decompressed_file(src) as plain:
            assert plain.stat().st_size < 100_000   # what was decompressed is still given
    assert _temp_files() == before


def test_file_mode_bomb_stops_at_its_bound(tmp_path, monkeypatch):
    """The bound is MAX_RATIO x the compressed size + 64 MiB: 80 MiB of zeros compress to a few
    kB, so with a ratio of 1 the copy stops at 64 MiB and the error says so."""
    monkeypatch.setattr(compression, "MAX_RATIO", 1)
    cctx = zstandard.ZstdCompressor().compressobj()
    body = b"".join(cctx.compress(bytes(1 << 20)) for _ in range(80)) + cctx.flush()
    src = tmp_path / "bomb.db3.zstd"
    src.write_bytes(body)
    limit = len(body) + (64 << 20)
    with pytest.raises(compression.CompressionError, match="decompresses to more than 64 MiB"):
        with compression.decompressed_file(src) as plain:
            assert limit - (1 << 20) <= plain.stat().st_size <= limit
            assert plain.suffix == ".db3"


def _batch(messages):
    sizes = np.array([len(m) for m in messages], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
    return RawBatch("/scalf/cylinder_states", "scalf_energy_msgs/msg/CylinderState",
                    np.arange(len(messages), dtype=np.int64) * 2_000_000, offsets, sizes,
                    b"".join(messages))


def test_message_mode_decompresses_each_and_drops_the_corrupt_one():
    plain = [os.urandom(n) for n in (40, 300, 7, 1000)]
    frames = [zstandard.ZstdCompressor().compress(m) for m in plain]
    frames[2] = frames[2][:4] + b"\xff" * 12            # the magic, then garbage
    batch = _batch(frames)
    assert compression.is_message_compressed(batch)
    out, bad = compression.decompress_messages(batch)
    assert bad == 1 and len(out) == 3
    assert [out.message(i) for i in range(3)] == [plain[0], plain[1], plain[3]]
    np.testing.assert_array_equal(out.log_time, batch.log_time[[0, 1, 3]])


def test_message_mode_bound_per_message(monkeypatch):
    monkeypatch.setattr(compression, "MAX_MESSAGE_BYTES", 1000)
    frames = [zstandard.ZstdCompressor(write_content_size=False).compress(bytes(n))
              for n in (999, 5000)]
    out, bad = compression.decompress_messages(_batch(frames))
    assert bad == 1 and len(out) == 1 and out.message(0) == bytes(999)


def test_plain_and_empty_batches_are_not_compressed():
    assert not compression.is_message_compressed(_batch([]))
    assert not compression.is_message_compressed(_batch([b"\x00\x01\x00\x00" + b"\x00" * 20]))
    assert compression.inner_suffix(pathlib.Path("a.mcap.zstd")) == ".mcap"
    assert compression.inner_suffix(pathlib.Path("a.db3")) == ".db3"
