"""Many messages of one type encoded at once: CDR by a template, numbers written with numpy.

A twin run writes tens of thousands of CylinderState and JointState messages that differ only
in their stamps and numbers: the names, frame ids and array sizes are the same in every one,
so every message has the same bytes except at fixed offsets. :class:`TemplateEncoder` has
rosbags serialize one message whose numbers are sentinels, finds each sentinel's offset, and
then writes the columns of N messages into N copies of the template in a few numpy
operations. The bytes equal rosbags' ``serialize_cdr`` of each message (tests/test_cdr_encode.py).
"""
from __future__ import annotations

from typing import Callable, Dict, List, Sequence, Tuple, Union

import numpy as np

# sentinels: bit patterns no name, length or CDR header of a template holds
_SEC, _NSEC = 0x6B8F1D37, 0x2C3D4E5F                  # int32 and uint32 (< 1e9 ns)
_FLOAT_BASE = np.uint64(0x0137_C0DE_0000_0000)        # a tiny float64; + index in the low bits


def _float_sentinels(first: int, count: int) -> np.ndarray:
    return (_FLOAT_BASE + np.arange(first, first + count, dtype=np.uint64)).view(np.float64)


class TemplateEncoder:
    """CDR of messages of ``msgtype`` built by ``build(stamp, **columns)`` from one row.

    Args:
        store: the rosbags type store that serializes the template.
        msgtype: e.g. ``scalf_energy_msgs/msg/CylinderState``.
        build: ``build(sec, nanosec, **fields) -> message`` for one row; every field a 1-D
            array of the size given in ``sizes``.
        sizes: field name -> number of float64 values (the same in every message), or
            ``(number, bool)`` for a bool array (a foot's contact flags).
    """

    def __init__(self, store, msgtype: str, build: Callable[..., object],
                 sizes: Dict[str, Union[int, Tuple[int, type]]]) -> None:
        self.msgtype = msgtype
        self.sizes = {name: n if isinstance(n, int) else n[0] for name, n in sizes.items()}
        self.bools = frozenset(name for name, n in sizes.items() if not isinstance(n, int))
        sentinels, first = {}, 0
        for name, n in self.sizes.items():
            if name in self.bools:
                sentinels[name] = np.zeros(n, dtype=bool)
            else:
                sentinels[name] = _float_sentinels(first, n)
                first += n

        def serialized(**fields) -> bytes:
            return bytes(store.serialize_cdr(build(_SEC, _NSEC, **fields), msgtype))

        template = serialized(**sentinels)
        self.template = np.frombuffer(template, dtype=np.uint8)
        self.sec_at = _only(template, np.int32(_SEC).tobytes(), "the stamp's sec")
        self.nsec_at = _only(template, np.uint32(_NSEC).tobytes(), "the stamp's nanosec")
        self.field_at: Dict[str, int] = {}
        for name, values in sentinels.items():
            if values.size == 0:
                continue
            if name in self.bools:   # no sentinel fits a byte: where all-true differs from all-false
                self.field_at[name] = _bools_at(template, serialized(
                    **{**sentinels, name: np.ones(values.size, dtype=bool)}), values.size, name)
                continue
            at = _only(template, values.tobytes(), f"field {name}")
            self.field_at[name] = at          # contiguous: the whole run of sentinels found

    def encode(self, stamp_ns: Sequence[int], **columns) -> List[bytes]:
        """The CDR bytes of N messages: ``stamp_ns`` (N,) int ns and each field (N, size)."""
        ns = np.asarray(stamp_ns, dtype=np.int64)
        n = ns.size
        out = np.tile(self.template, (n, 1))
        sec, nsec = np.divmod(ns, 1_000_000_000)
        out[:, self.sec_at:self.sec_at + 4] = sec.astype("<i4").view(np.uint8).reshape(n, 4)
        out[:, self.nsec_at:self.nsec_at + 4] = nsec.astype("<u4").view(np.uint8).reshape(n, 4)
        for name, at in self.field_at.items():
            size = self.sizes[name]
            if name in self.bools:
                out[:, at:at + size] = np.asarray(columns[name], dtype=bool).reshape(n, size)
                continue
            values = np.ascontiguousarray(np.asarray(columns[name], dtype="<f8").reshape(n, size))
            out[:, at:at + 8 * size] = values.view(np.uint8).reshape(n, 8 * size)
        width = self.template.size
        flat = out.tobytes()
        return [flat[i * width:(i + 1) * width] for i in range(n)]


def _only(template: bytes, pattern: bytes, what: str) -> int:
    at = template.find(pattern)
    if at < 0 or template.find(pattern, at + 1) >= 0:
        raise RuntimeError(f"cannot encode by template: {what} is not at one place")
    return at


def _bools_at(false: bytes, true: bytes, size: int, what: str) -> int:
    """Where a bool array of ``size`` is in a template: the one run of bytes that differs."""
    a, b = np.frombuffer(false, np.uint8), np.frombuffer(true, np.uint8)
    differ = np.flatnonzero(a != b) if a.size == b.size else np.empty(0, int)
    if differ.size != size or differ[-1] - differ[0] != size - 1:
        raise RuntimeError(f"cannot encode by template: field {what} is not at one place")
    return int(differ[0])
