"""Process tuning: the allocator thresholds (CLI) and the frozen start-up heap (nodes)."""
import gc
import subprocess
import sys

import pytest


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
