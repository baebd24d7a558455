"""Process-level tuning for the array-heavy commands (analysis, sweeps); no physics here.

numpy allocates a new buffer for every temporary. With glibc's default thresholds, buffers of
a few hundred kB are mapped and unmapped (or the heap top trimmed) over and over, and every
reuse pays page faults again; on a VM those faults cost more than the arithmetic. Raising the
thresholds once keeps freed buffers in the process for reuse. Peak memory is unchanged in
kind: what is kept is what the process already needed at its peak.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import sys

# mallopt(3) parameters
_M_TRIM_THRESHOLD = -1
_M_TOP_PAD = -2
_M_MMAP_THRESHOLD = -3

_done = {"tuned": None}


def tune_allocator(mmap_threshold: int = 32 << 20, trim_threshold: int = 128 << 20,
                   top_pad: int = 16 << 20) -> bool:
    """Keep freed numpy temporaries for reuse (glibc only; elsewhere a no-op). True if tuned."""
    if _done["tuned"] is not None:
        return _done["tuned"]
    ok = False
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
            mallopt = libc.mallopt
            mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
            ok = bool(mallopt(_M_MMAP_THRESHOLD, mmap_threshold)
                      and mallopt(_M_TRIM_THRESHOLD, trim_threshold)
                      and mallopt(_M_TOP_PAD, top_pad))
        except (OSError, AttributeError):
            ok = False
    _done["tuned"] = ok
    return ok
