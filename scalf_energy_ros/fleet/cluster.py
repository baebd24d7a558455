"""The bags' tasks on Dask: a ``LocalCluster`` of worker processes on 127.0.0.1, or an existing
scheduler. Each bag is one task (``task.analyze_one``); results come back in the order given,
whatever finishes first. Dask does the scheduling and the fault handling: a task whose worker
dies is run again on another (the scheduler's ``allowed-failures``, 3 by default; after that its
row says so); a bag that makes a worker fail is reported in its row like any bad bag.
"""
from __future__ import annotations

import contextlib
import logging
import signal
import time
from typing import Callable, List, Optional

from ..errors import ScalfError
from ..model.description.params import RobotParameters
from .inputs import BagRef
from .task import Outcome, Window, analyze_one

CONNECT_TIMEOUT = "10s"      # reaching a --scheduler


class ClusterError(ScalfError):
    """The cluster could not be started or reached (one line, exit 2)."""


def run_on_dask(bags: List[BagRef], robot: RobotParameters, window: Window, *,
                workers: Optional[int] = None, scheduler: Optional[str] = None,
                figures_to: Optional[str] = None, stems: Optional[List[str]] = None,
                progress: Optional[Callable[[int, int, int], None]] = None) -> List[Outcome]:
    """Analyse ``bags`` on ``workers`` local worker processes or on the cluster at
    ``scheduler``; ``progress(done, total, messages)`` after each bag.

    Raises:
        ClusterError: Dask is missing, the local cluster did not start, the scheduler is
            unreachable.
    """
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise ClusterError("--workers/--scheduler need Dask: pip install 'dask[distributed]' "
                           "(requirements.lock pins it)") from None
    stems = stems or ["bag"] * len(bags)
    cluster = client = None
    try:
        try:
            if scheduler is None:
                with _sigint_ignored():
                    # no dashboard; its HTTP server (health, metrics) on a free loopback port
                    # rather than a fixed 8787 another cluster may hold
                    cluster = LocalCluster(n_workers=workers, threads_per_worker=1,
                                           processes=True, host="127.0.0.1",
                                           dashboard_address="127.0.0.1:0",
                                           silence_logs=logging.CRITICAL)
                    client = Client(cluster, set_as_default=False)
            else:
                client = Client(scheduler, timeout=CONNECT_TIMEOUT, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            where = f"the Dask scheduler at {scheduler}" if scheduler else "a local Dask cluster"
            raise ClusterError(f"cannot reach {where}: {exc}") from None
        return _gather(client, bags, robot, window, figures_to, stems, progress)
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()


@contextlib.contextmanager
def _sigint_ignored():
    """SIGINT ignored while the local cluster starts its worker processes, which inherit the
    ignored disposition through exec (POSIX; a blocked mask does not survive Python's spawn):
    a terminal's Ctrl-C reaches the whole process group, and the workers must not die mid-task
    with tracebacks of their own; the command closes them. A Ctrl-C in that second is lost
    (press it again); after it the command stops the cluster cleanly."""
    try:
        old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:              # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


def _gather(client, bags, robot, window, figures_to, stems, progress) -> List[Outcome]:
    """Submit a task per bag; the outcomes in the order of ``bags``."""
    from dask.distributed import as_completed
    futures = [client.submit(analyze_one, bag, robot, window, figures_to=figures_to,
                             stem=stem, key=f"scalf-analyze-{i}-{time.monotonic_ns()}",
                             pure=False)
               for i, (bag, stem) in enumerate(zip(bags, stems))]
    index = {f.key: i for i, f in enumerate(futures)}
    outcomes: List[Optional[Outcome]] = [None] * len(bags)
    messages = 0
    for done, future in enumerate(as_completed(futures, loop=client.loop), 1):
        i = index[future.key]
        outcomes[i] = _collect(future, bags[i])
        messages += outcomes[i].messages
        if progress is not None:
            progress(done, len(bags), messages)
    return outcomes


def _collect(future, bag: BagRef) -> Outcome:
    """The task's outcome; a task Dask gave up on (its worker died again and again, or the
    analysis raised) is the bag's error line."""
    from distributed import KilledWorker
    try:
        return future.result()
    except KilledWorker:
        why = ("the worker analysing it died each time it was tried (killed, or out of "
               "memory?)")
    except Exception as exc:          # a defect in the analysis: the bag's row says which
        first = (str(exc).strip().splitlines() or [""])[0]
        why = f"the analysis failed on a worker: {type(exc).__name__}: {first}"
    out = Outcome(bag, failed=True)
    out.lines.append(("error", f"{bag.name}: {why}"))
    return out
