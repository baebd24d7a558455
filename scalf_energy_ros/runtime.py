"""Process-level tuning for the package's executables (the CLI, the nodes); no physics here.

**BLAS threads.** numpy's OpenBLAS starts a pool of threads, one per core, when numpy is
imported. The package's linear algebra is many tiny matrices (2x2 and 3x3 Jacobians, batched
least squares), which BLAS runs on one thread anyway, so the pool only costs CPU: 65-90 ms
at every process start on this project's 2-core machine (docs/performance.md).
:func:`single_threaded_blas` asks for one thread (``OPENBLAS_NUM_THREADS``, and
``MKL_NUM_THREADS`` for an MKL numpy, where not already set): it must run before numpy is
imported, so the executables' packages (``cli``, ``nodes``) call it first. A value the user
set is kept.

**The allocator.** numpy allocates a new buffer for every temporary. With glibc's default
thresholds, buffers of a few hundred kB are mapped and unmapped (or the heap top trimmed) over
and over, and every reuse pays page faults again; on a VM those faults cost more than the
arithmetic. Raising the thresholds once keeps freed buffers in the process for reuse. Peak
memory is unchanged in kind: what is kept is what the process already needed at its peak.
"""
from __future__ import annotations

import os
import sys

BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")

# mallopt(3) parameters
_M_TRIM_THRESHOLD = -1
_M_TOP_PAD = -2
_M_MMAP_THRESHOLD = -3

_done = {"tuned": None}


def single_threaded_blas() -> None:
    """One BLAS thread for this process and its children, unless the user chose (see above).
    numpy reads the variables when it is first imported: afterwards this changes only the
    children's."""
    for name in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(name, "1")


def tune_allocator(mmap_threshold: int = 32 << 20, trim_threshold: int = 128 << 20,
                   top_pad: int = 16 << 20) -> bool:
    """Keep freed numpy temporaries for reuse (glibc only; elsewhere a no-op). True if tuned."""
    if _done["tuned"] is not None:
        return _done["tuned"]
    ok = False
    if sys.platform.startswith("linux"):
        try:
            import ctypes                # here, not at import: 20 ms a process that never tunes
            libc = ctypes.CDLL(None)     # the process's own symbols: glibc's mallopt, if any
            mallopt = libc.mallopt
            mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
            ok = bool(mallopt(_M_MMAP_THRESHOLD, mmap_threshold)
                      and mallopt(_M_TRIM_THRESHOLD, trim_threshold)
                      and mallopt(_M_TOP_PAD, top_pad))
        except (OSError, AttributeError):
            ok = False
    _done["tuned"] = ok
    return ok
