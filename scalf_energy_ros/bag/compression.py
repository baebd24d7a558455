"""rosbag2's compressed bags (zstd, the one compressor Jazzy ships), read with bounded memory.

* ``file`` mode: each storage file is one zstd stream (``walk_0.mcap.zstd``; rosbag2 writes
  one frame, pzstd or ``cat a.zst b.zst`` several, all read). It is decompressed, streaming,
  into a temporary file (``$TMPDIR``) that is read like any bag file and removed afterwards;
  the output may be at most :data:`MAX_RATIO` times the compressed size (plus 64 MiB), so a
  small hostile file cannot fill the disk.
* ``message`` mode: each message's bytes are one zstd frame. A batch whose messages start with
  the zstd magic is decompressed message by message, each to at most
  :data:`MAX_MESSAGE_BYTES`, into one new buffer; the rest of the analysis never knows.

Every in-memory decompression (an MCAP chunk, zstd or lz4; a message) goes through
:func:`decompress_bounded`, which stops at its bound whatever the frame's header declares
(zstandard's own ``max_output_size`` is ignored for a frame that states its content size: a
32 kB chunk declaring 1 GiB allocated 1 GiB).
"""
from __future__ import annotations

import contextlib
import io
import os
import pathlib
import tempfile
from typing import Iterator, Tuple

import numpy as np

from ..errors import ScalfError

ZSTD_MAGIC = b"\x28\xb5\x2f\xfd"
FORMATS = ("zstd",)
MAX_RATIO = 200                    # decompressed / compressed size allowed in file mode
MAX_MESSAGE_BYTES = 16 << 20       # one decompressed message
_READ = 1 << 20


class CompressionError(ScalfError):
    """A compressed file or message that cannot be decompressed within its bounds."""


def inner_suffix(path: pathlib.Path) -> str:
    """The storage suffix of a file-compressed storage file (``.mcap`` of ``x.mcap.zstd``)."""
    return pathlib.Path(path.stem).suffix if path.suffix == ".zstd" else path.suffix


@contextlib.contextmanager
def decompressed_file(path: pathlib.Path) -> Iterator[pathlib.Path]:
    """A temporary, decompressed copy of a file-compressed storage file (removed on exit).

    Raises:
        CompressionError: not zstd, corrupt, or larger than the bound when decompressed (what
            was decompressed before the fault is still given).
    """
    import zstandard
    limit = MAX_RATIO * max(1, path.stat().st_size) + (64 << 20)
    fd, name = tempfile.mkstemp(prefix="scalf_bag_", suffix=inner_suffix(path))
    out_path = pathlib.Path(name)
    error = None
    try:
        with os.fdopen(fd, "wb") as out, path.open("rb") as src:
            reader = zstandard.ZstdDecompressor().stream_reader(src, read_across_frames=True)
            written = 0
            try:
                while True:
                    block = reader.read(_READ)
                    if not block:
                        break
                    written += len(block)
                    if written > limit:
                        error = CompressionError(
                            f"decompresses to more than {limit >> 20} MiB ({MAX_RATIO}x its "
                            "size): the rest is not read")
                        break
                    out.write(block)
            except zstandard.ZstdError as exc:
                error = CompressionError(f"corrupted zstd data after {written} bytes "
                                         f"decompressed: {exc}")
        yield out_path
    finally:
        out_path.unlink(missing_ok=True)
    if error is not None:
        raise error


def decompress_bounded(data, fmt: str, limit: int, exact: bool = False) -> bytes:
    """``data`` (one zstd or lz4 frame) decompressed to at most ``limit`` bytes; with
    ``exact``, to exactly ``limit`` bytes (an MCAP chunk's declared size).

    Raises:
        CompressionError: corrupt or truncated, or more than ``limit`` bytes (nothing larger
            is allocated), or with ``exact`` fewer.
    """
    try:
        if fmt == "zstd":
            import zstandard
            with zstandard.ZstdDecompressor().stream_reader(io.BytesIO(data)) as reader:
                out = reader.read(limit + 1)
            # the reader ends quietly at garbage or a cut: check that the frame was complete
            # (its output is bounded now: at most ``limit`` bytes, as just read)
            complete = exact or len(out) > limit or _zstd_complete(data)
        elif fmt == "lz4":
            import lz4.frame
            dec = lz4.frame.LZ4FrameDecompressor()
            out = dec.decompress(bytes(data), max_length=limit + 1)
            complete = exact or len(out) > limit or dec.eof
        else:
            raise CompressionError(f"unsupported compression {fmt!r}")
    except CompressionError:
        raise
    except Exception as exc:  # noqa: BLE001 - zstandard.ZstdError, lz4's RuntimeError
        raise CompressionError(f"corrupted {fmt} data: {exc}") from None
    if len(out) > limit:
        raise CompressionError(f"decompresses to more than {limit} bytes")
    if not complete or (exact and len(out) != limit):
        raise CompressionError(f"corrupted or truncated {fmt} data ({len(out)} bytes "
                               "decompressed)")
    return out


def _zstd_complete(data) -> bool:
    import zstandard
    dec = zstandard.ZstdDecompressor().decompressobj()
    dec.decompress(bytes(data))
    return dec.eof


def is_message_compressed(batch) -> bool:
    """Whether a batch's first message is a zstd frame (message-mode compression)."""
    if len(batch) == 0:
        return False
    o = int(batch.offset[0])
    return bytes(batch.buffer[o:o + 4]) == ZSTD_MAGIC


def decompress_messages(batch) -> Tuple[object, int]:
    """The batch with every message decompressed; and how many could not be (dropped)."""
    parts, keep, bad = [], [], 0
    for i in range(len(batch)):
        try:
            parts.append(decompress_bounded(batch.message(i), "zstd", MAX_MESSAGE_BYTES))
            keep.append(i)
        except CompressionError:
            bad += 1
    sizes = np.fromiter((len(p) for p in parts), dtype=np.int64, count=len(parts))
    offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
    keep = np.asarray(keep, dtype=np.int64)
    out = type(batch)(batch.topic, batch.msgtype, batch.log_time[keep], offsets, sizes,
                      b"".join(parts), batch.group)
    return out, bad
