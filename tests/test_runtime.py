"""Process tuning: one BLAS thread and no progress-bar library where nothing is drawn (the
executables), the allocator thresholds (CLI) and the frozen start-up heap (nodes)."""
import gc
import os
import subprocess
import sys

import pytest

from bag_helpers import make_long_bag
from scalf_energy_ros.cli.progress import terminal_bar


def _fresh(code: str, **env) -> str:
    """``code`` run by a fresh interpreter with ``env`` added (a value None removes the name)."""
    environ = {k: v for k, v in os.environ.items() if k not in env}
    environ.update({k: v for k, v in env.items() if v is not None})
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60, check=True, env=environ).stdout.split()


@pytest.mark.parametrize("package", ["cli.main", "nodes"])
def test_the_executables_start_numpy_with_one_blas_thread(package):
    """OpenBLAS starts a thread a core when numpy is imported; the executables' packages ask
    for one first (the package's linear algebra is tiny matrices), so numpy comes up without a
    pool, and their children inherit the setting."""
    code = (f"import os, scalf_energy_ros.{package}, numpy; "
            "print(os.environ['OPENBLAS_NUM_THREADS'], len(os.listdir('/proc/self/task')))")
    value, threads = _fresh(code, OPENBLAS_NUM_THREADS=None, MKL_NUM_THREADS=None)
    assert value == "1"
    if package == "cli.main" and sys.platform.startswith("linux"):
        assert threads == "1"                       # the interpreter's own thread alone


def test_a_blas_thread_count_the_user_set_is_kept():
    code = "import os, scalf_energy_ros.cli.main; print(os.environ['OPENBLAS_NUM_THREADS'])"
    assert _fresh(code, OPENBLAS_NUM_THREADS="2") == ["2"]


def test_no_progress_bar_is_drawn_or_imported_where_stderr_is_no_terminal(tmp_path, robot,
                                                                            gait):
    """A run in a pipeline, a log or a test has no terminal: tqdm (50 ms of a command's start)
    is not imported, and the command's output is what it is on a terminal (the tests of Ctrl-C
    at a terminal watch the bars draw)."""
    bag = tmp_path / "bag"
    make_long_bag(bag, robot, gait, 2_000)
    code = "\n".join([
        "import contextlib, io, json, sys",
        "from scalf_energy_ros.cli.main import main",
        "out = io.StringIO()",
        "with contextlib.redirect_stdout(out):",
        f"    status = main(['analyze', {str(bag)!r}, '--json'])",
        "print(status, 'tqdm' in sys.modules, json.loads(out.getvalue())['summary']['samples_used'])"])
    assert _fresh(code) == ["0", "False", "2000"]
    bar = terminal_bar(total=7, unit="bag")        # this process's stderr is pytest's capture
    bar.update(3)
    assert (bar.n, bar.total) == (3, 7)
    bar.set_postfix_str("1 msg/s"), bar.set_description_str("x"), bar.refresh(), bar.close()


def test_tune_allocator_in_a_fresh_process():
    code = ("from scalf_energy_ros.runtime import tune_allocator as t; "
            "a = t(); b = t(); print(a, b)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, check=True).stdout.split()
    expected = "True" if sys.platform.startswith("linux") else "False"
    assert out == [expected, expected]          # applied once, then remembered


def test_settle_gc_freezes_what_start_up_made():
    pytest.importorskip("rclpy")
    from scalf_energy_ros.nodes.process import settle_gc
    before = gc.get_freeze_count()
    try:
        settle_gc()
        assert gc.get_freeze_count() > before
    finally:
        gc.unfreeze()
