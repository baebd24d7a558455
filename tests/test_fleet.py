"""Fleet analysis on Dask: the same bytes as the serial run, whatever runs the tasks; a worker
killed mid-bag, a corrupt bag among good ones, an existing cluster, Ctrl-C; the fleet table."""
from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

pytest.importorskip("distributed")
pytestmark = pytest.mark.slow            # local Dask clusters: not in the fast lane
pq = pytest.importorskip("pyarrow.parquet")

from proc_helpers import stop_all
from bag_helpers import T0, make_long_bag  # noqa: E402
from scalf_energy_ros.fleet.table import COLUMNS  # noqa: E402

DAY = 86_400.0
# (robot, day, storage, changes to the default gait)
FLEET = [("robot1", 0, "mcap", {}), ("robot1", 1, "sqlite3", {"duty_cycle": 0.4}),
         ("robot2", 0, "mcap", {"gait_cycle": 0.6}), ("robot2", 1, "sqlite3", {}),
         ("robot3", 0, "mcap", {"duty_cycle": 0.6}),
         ("robot3", 2, "sqlite3", {"step_length": 0.3})]


def cli(*args, timeout=300, **kw):
    return subprocess.run([sys.executable, "-m", "scalf_energy_ros.cli", *args],
                          capture_output=True, text=True, timeout=timeout, **kw)


@pytest.fixture(scope="module")
def fleet(tmp_path_factory, robot, gait):
    """fleet/<robot>/<date>/bag_<k>: 6 bags of 20,000 samples, MCAP and sqlite3, 4 gaits,
    each robot's topics in its own namespace."""
    root = tmp_path_factory.mktemp("fleet")
    for k, (name, day, storage, change) in enumerate(FLEET):
        date = time.strftime("%Y-%m-%d", time.gmtime(T0 + day * DAY))
        make_long_bag(root / name / date / f"bag_{k}", robot, gait.replace(**change), 20_000,
                      storage, start=T0 + day * DAY + k, namespace=f"/{name}")
    return root


@pytest.fixture(scope="module")
def long_bag(tmp_path_factory, robot, gait):
    """One bag long enough (400,000 samples, ~150 MB, about a second to analyse) to be killed
    in the middle of."""
    path = tmp_path_factory.mktemp("long") / "long"
    make_long_bag(path, robot, gait, 400_000)
    return path


def test_workers_give_the_serial_bytes(fleet, tmp_path):
    """--workers 2: JSON, CSV, summary.csv, cycles.csv, report.md and fleet.parquet equal to
    the serial run's, in the order given."""
    runs = {}
    for name, extra in (("serial", []), ("dask", ["--workers", "2"])):
        j = cli("analyze", str(fleet), "--json", "--out", str(tmp_path / name), *extra)
        c = cli("analyze", str(fleet), "--csv", *extra)
        assert j.returncode == 0 and c.returncode == 0, j.stderr + c.stderr
        assert "Traceback" not in j.stderr + c.stderr
        runs[name] = (j.stdout, c.stdout)
    assert runs["serial"] == runs["dask"]
    report = json.loads(runs["serial"][0])
    assert [r["bag"] for r in report] == sorted(r["bag"] for r in report)  # the walk's order
    assert len(report) == 6 and {r["storage"] for r in report} == {"mcap", "sqlite3"}
    for f in ("summary.csv", "cycles.csv", "report.md", "report.json"):
        assert (tmp_path / "serial" / f).read_text() == (tmp_path / "dask" / f).read_text(), f
    a = pq.read_table(tmp_path / "serial" / "fleet.parquet")
    b = pq.read_table(tmp_path / "dask" / "fleet.parquet")
    assert a.equals(b)
    md = (tmp_path / "serial" / "report.md").read_text()
    assert "# Fleet" in md and "## By robot" in md and "## By date" in md
    assert (tmp_path / "serial" / "fleet_cost_velocity.png").read_bytes()[:4] == b"\x89PNG"


def test_fleet_parquet_reads_back(fleet, tmp_path):
    r = cli("analyze", str(fleet), "--out", str(tmp_path), "--group-by", "robot,date,gait",
            "--path-pattern", "{robot}/{date}/*")
    assert r.returncode == 0, r.stderr
    import pandas as pd
    df = pd.read_parquet(tmp_path / "fleet.parquet")
    joints = ["hip_roll_energy_j", "hip_pitch_energy_j", "knee_pitch_energy_j"]   # SCalf's
    assert list(df.columns) == [c for c, _ in COLUMNS] + joints and len(df) == 6
    np.testing.assert_allclose(df[joints].sum(axis=1), df["energy_j"], rtol=1e-9)
    assert df["robot"].tolist() == [f[0] for f in FLEET]
    assert df["date"].tolist() == [time.strftime("%Y-%m-%d", time.gmtime(T0 + f[1] * DAY))
                                   for f in FLEET]
    assert df["analysed"].dtype == bool and df["analysed"].all()
    assert str(df["samples_used"].dtype) == "int64" and (df["samples_used"] == 20_000).all()
    assert str(df["energy_cost_j_per_m"].dtype) == "float64"
    assert df["duty_cycle"].tolist() == [0.5, 0.4, 0.5, 0.5, 0.6, 0.5]
    assert df["gait"].nunique() == 5 and df["error"].isna().all()
    # the namespace gives the same robots when no pattern is given
    r = cli("analyze", str(fleet), "--out", str(tmp_path / "ns"))
    assert pd.read_parquet(tmp_path / "ns" / "fleet.parquet")["robot"].tolist() == \
        df["robot"].tolist()
    import dask.dataframe as dd
    ddf = dd.read_parquet(str(tmp_path / "fleet.parquet"))
    per_robot = ddf.groupby("robot")["energy_j"].sum().compute()
    assert per_robot.sum() == pytest.approx(df["energy_j"].sum(), rel=1e-12)
    md = (tmp_path / "report.md").read_text()
    assert "## By gait" in md and "| robot3 | 2 |" in md


def test_a_corrupt_bag_among_good_ones(fleet, tmp_path):
    bad = tmp_path / "bad.mcap"
    good = sorted(fleet.glob("*/*/bag_*"))[:4]
    data = bytearray((good[0] / f"{good[0].name}_0.mcap").read_bytes()[:200_000])
    data[:64] = os.urandom(64)                         # its magic and header overwritten
    bad.write_bytes(bytes(data))
    r = cli("analyze", *map(str, good[:2]), str(bad), *map(str, good[2:]), "--workers", "2",
            "--json", "--out", str(tmp_path / "out"))
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    errors = [ln for ln in r.stderr.splitlines() if ln.startswith("scalf-energy: error:")]
    assert errors and all(str(bad) in ln for ln in errors), r.stderr
    assert len(json.loads(r.stdout)) == 4
    import pandas as pd
    df = pd.read_parquet(tmp_path / "out" / "fleet.parquet")
    assert df["bag"].tolist() == [*map(str, good[:2]), str(bad), *map(str, good[2:])]
    assert df["analysed"].tolist() == [True, True, False, True, True]
    assert df["error"].notna().tolist() == [False, False, True, False, False]
    assert "## Not analysed" in (tmp_path / "out" / "report.md").read_text()


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def cluster():
    """A Dask cluster of the test's own: `dask scheduler` and two `dask worker` processes on
    127.0.0.1 (ended by their PIDs)."""
    from distributed import Client
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = os.path.join(os.path.dirname(sys.executable), "dask")
    procs = [subprocess.Popen([dask,
                               "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--no-dashboard"], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)]
    client = None
    try:
        for _ in range(2):
            procs.append(subprocess.Popen(
                [dask, "worker", address,
                 "--nthreads", "1", "--nworkers", "1", "--host", "127.0.0.1",
                 "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        deadline = time.monotonic() + 90
        while client is None:
            try:
                client = Client(address, timeout="5s")
            except OSError:
                if time.monotonic() > deadline:
                    raise
        client.wait_for_workers(2, timeout=90)
        yield address, client
    finally:
        if client is not None:
            client.close()
        stop_all(procs, timeout=20)


def test_scheduler_gives_the_serial_bytes(fleet, cluster):
    address, _ = cluster
    serial = cli("analyze", str(fleet), "--json")
    remote = cli("analyze", str(fleet), "--json", "--scheduler", address)
    assert remote.returncode == 0, remote.stderr
    assert remote.stdout == serial.stdout


def test_a_worker_killed_mid_bag_is_retried_elsewhere(long_bag, cluster):
    """SIGKILL to the worker process analysing the long bag: the scheduler runs the task on
    the other worker and the result is the serial one."""
    address, client = cluster
    serial = cli("analyze", str(long_bag), "--json")
    assert serial.returncode == 0, serial.stderr
    for attempt in range(3):                 # the kill must land while the bag is analysed
        client.wait_for_workers(2, timeout=90)       # the nanny restarts a killed worker
        pids = client.run(os.getpid)                 # {worker address: its process}
        run = subprocess.Popen([sys.executable, "-m", "scalf_energy_ros.cli", "analyze",
                                str(long_bag), "--json", "--scheduler", address],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        killed = None
        try:
            deadline = time.monotonic() + 60
            while killed is None and run.poll() is None and time.monotonic() < deadline:
                for worker, keys in client.processing().items():
                    if any(str(k).startswith("scalf-analyze-") for k in keys):
                        pid = pids[worker]
                        os.kill(pid, signal.SIGKILL)
                        killed = (worker, pid, [str(k) for k in keys][0])
                        break
                time.sleep(0.01)
            out, err = run.communicate(timeout=120)
        finally:
            if run.poll() is None:
                run.kill()
                run.wait()
        if killed is None:
            continue
        story = client.story(killed[2])
        processing = [s for s in story if "processing" in map(str, s)]
        if len(processing) < 2:
            continue                         # it had finished before the signal: try again
        assert run.returncode == 0, err
        assert "Traceback" not in err
        assert out == serial.stdout
        print(f"killed worker PID {killed[1]} while it analysed the bag; the scheduler ran it "
              f"again ({len(processing)} transitions to processing); result = serial")
        client.wait_for_workers(2, timeout=90)       # the nanny restarts the killed worker
        return
    pytest.fail("the worker could not be killed while it analysed the bag (3 attempts)")


def interrupted(bags, ready) -> tuple:
    """Run ``analyze BAGS --workers 2`` in a session of its own, wait until ``ready(workers)``,
    send SIGINT to its process group (a terminal's Ctrl-C); (exit status, stdout, stderr,
    workers)."""
    import psutil
    run = subprocess.Popen([sys.executable, "-m", "scalf_energy_ros.cli", "analyze",
                            *map(str, bags), "--workers", "2"], stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True, start_new_session=True)
    me = psutil.Process(run.pid)
    children = []
    try:
        deadline = time.monotonic() + 60
        while not (children and ready(children)) and time.monotonic() < deadline \
                and run.poll() is None:
            children = [c for c in me.children(recursive=True) if c.is_running()]
            time.sleep(0.01)
        assert children, "the local cluster's workers never started"
        os.killpg(run.pid, signal.SIGINT)
        out, err = run.communicate(timeout=120)
    finally:
        if run.poll() is None:
            run.kill()
            run.wait()
    return run.returncode, out, err, children


def no_process_left(children) -> None:
    import psutil
    _, alive = psutil.wait_procs(children, timeout=20)
    assert not alive, f"left behind: {[p.pid for p in alive]}"


def test_ctrl_c_stops_the_cluster_it_started(long_bag, tmp_path):
    """SIGINT to the command's process group (what a terminal's Ctrl-C sends) while its local
    cluster works: exit 130, no traceback, none of its processes left."""
    import psutil

    def busy(children):
        """A worker has one of the bags open: a task runs, so the cluster has started (a
        Ctrl-C while it starts is ignored, and CPU time alone cannot tell the workers'
        imports from their work)."""
        for c in children:
            try:
                if any(f.path.startswith(str(tmp_path)) for f in c.open_files()):
                    return True
            except (psutil.NoSuchProcess, psutil.AccessDenied):
                continue
        return False

    copies = []                              # four bags of the long one (hard links: no
    for k in range(4):                       # disk), several seconds of work for two workers
        d = tmp_path / f"long_{k}"
        d.mkdir()
        for f in long_bag.iterdir():
            os.link(f, d / f.name)
        copies.append(d)
    status, _, err, children = interrupted(copies, busy)
    assert status == 130, err
    assert "Traceback" not in err, err
    no_process_left(children)


@pytest.mark.parametrize("args, words", [
    (["--workers", "0"], "--workers"),
    (["--group-by", "robot,moon"], "--group-by"),
    (["--path-pattern", "{robot}/{week}"], "--path-pattern"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "not allowed with"),
])
def test_fleet_options_are_checked(fleet, args, words):
    r = cli("analyze", str(fleet), *args, timeout=60)
    assert r.returncode == 2 and words in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_an_unreachable_scheduler_is_one_line(fleet):
    r = cli("analyze", str(fleet), "--scheduler", f"tcp://127.0.0.1:{free_port()}", timeout=120)
    assert r.returncode == 2 and "cannot reach the Dask scheduler" in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_ctrl_c_while_the_cluster_starts_leaves_no_traceback(fleet):
    """SIGINT to the process group the moment the workers are spawned (still importing): the
    workers ignore it, the command finishes or stops (a Ctrl-C during the start is ignored),
    and nothing prints a traceback or stays behind."""
    bags = sorted(fleet.glob("*/*/bag_*"))[:2]     # an mcap and a sqlite3 bag: the start is
    status, out, err, children = interrupted(bags, lambda children: True)   # what is tested
    assert "Traceback" not in err, err
    # which of the two happens is a race between the signal and the cluster's start; each
    # outcome has its own complete form
    if status == 0:          # the Ctrl-C fell in the start and was ignored: every bag analysed
        assert out.count("whole cycles, energy cost") == len(bags), out
    else:                    # it came after the start: stopped as a Ctrl-C, silently
        assert status == 130 and not out.strip(), (status, out, err)
    no_process_left(children)
