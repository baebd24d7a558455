"""scalf_sim + energy_monitor over real DDS: the monitored energy cost equals `predict`."""
import json
import math
import subprocess
import sys

import pytest

pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from scalf_energy_msgs.msg import EnergyEstimate  # noqa: E402

from ros_harness import NodeProcess  # noqa: E402

pytestmark = pytest.mark.ros


def predict(**gait):
    args = [sys.executable, "-m", "scalf_energy_ros.cli", "predict", "--json"]
    for k, v in gait.items():
        args += [f"--{k.replace('_', '-')}", str(v)]
    out = subprocess.run(args, capture_output=True, text=True, timeout=120, check=True)
    return json.loads(out.stdout)


@pytest.mark.parametrize("gait", [{}, {"duty_cycle": 0.4}, {"duty_cycle": 0.4, "support_model": "physical"}],
                         ids=["default", "beta0.4", "beta0.4-physical"])
def test_monitored_energy_cost_equals_predict(domain, probe, gait, support):
    support = gait.get("support_model", support)      # the config's, unless the case sets one
    pub_params = {"publish_rate": 100.0, **gait}
    energy = probe.collect(EnergyEstimate, "/scalf/energy")
    diags = probe.collect(DiagnosticArray, "/diagnostics")
    with NodeProcess("energy_monitor", domain) as mon, \
            NodeProcess("scalf_sim", domain, {"rate": 500.0}) as sim, \
            NodeProcess("trajectory_publisher", domain, pub_params) as pub:
        procs = [mon, sim, pub]
        # a whole cycle the monitor heard sample for sample (250 at 500 Hz, one either way where
        # a boundary sample's float time falls in the next cycle): a burst lost shorter than
        # max_gap is bridged, not a gap (one CI run, on the SingleThreadedExecutor beside busy
        # loops: stance 262.7 J of 272.5 with no gap)
        probe.wait_for(lambda: _clean_cycle(energy, 6) is not None, 120,
                       "six whole cycles in /scalf/energy, the last heard sample for sample", procs)
        probe.wait_for(lambda: diags, 10, "/diagnostics", procs)
    m = _clean_cycle(energy, 6)
    expected = predict(support=support, **{k: v for k, v in gait.items() if k != "support_model"})
    assert m.predicted_energy_cost == pytest.approx(expected["energy_cost_j_per_m"], rel=1e-6)
    assert m.energy_cost == pytest.approx(expected["energy_cost_j_per_m"], rel=0.02)
    # the ratio against `predict` (another process, the command line), not against the node
    assert m.energy_cost_ratio == pytest.approx(
        m.energy_cost / expected["energy_cost_j_per_m"], rel=1e-6)
    assert m.distance_source == "odometry"          # scalf_sim publishes scalf/odom
    # the last whole cycle against the model's robot energy per cycle (sum of the legs), and its
    # stance/swing split against the model's; one cycle is 250 samples, so a few samples lost on
    # a loaded machine move it by a per cent
    legs = expected["legs"].values()
    assert m.cycle_total_energy == pytest.approx(sum(v["total_energy_j"] for v in legs), rel=0.03)
    assert m.cycle_stance_energy == pytest.approx(sum(v["stance_energy_j"] for v in legs),
                                                  rel=0.03)
    assert m.cycle_swing_energy == pytest.approx(sum(v["swing_energy_j"] for v in legs),
                                                 rel=0.05)
    assert m.samples_used > 1000 and m.samples_rejected == 0
    assert list(m.leg_name) == ["rf", "lf", "rh", "lh"]
    for msg in (x for _, x in energy):
        for field in ("total_power", "energy", "distance", "energy_cost", "mean_power"):
            assert math.isfinite(getattr(msg, field))
        assert all(math.isfinite(v) for v in msg.leg_total_power)


def _clean_cycle(energy, at_least: int, samples_per_cycle: int = 250):
    """The latest estimate of at least ``at_least`` whole cycles whose last cycle has every
    sample (T x rate: 0.5 s at 500 Hz) and no gap since the cycle before it (None: none yet)."""
    gaps_at = {}                                   # cycles completed -> gaps when first seen
    for _, m in energy:
        gaps_at.setdefault(m.cycles_completed, m.gaps)
    for _, m in reversed(energy):
        c = m.cycles_completed
        if c >= at_least and abs(m.cycle_samples - samples_per_cycle) <= 1 \
                and c - 2 in gaps_at and gaps_at[c - 2] == m.gaps:
            return m
    return None


def test_demo_command_runs_and_reports(tmp_path, domain):
    """`scalf-energy demo --robot kinematic` (the model's own replay) on a test-chosen domain:
    measured equals the model."""
    from ros_harness import ros_env
    exe = [sys.executable, "-m", "scalf_energy_ros.cli", "demo", "--duration", "5",
           "--robot", "kinematic", "--out", str(tmp_path)]
    r = subprocess.run(exe, capture_output=True, text=True, timeout=120, env=ros_env(domain))
    assert r.returncode == 0, r.stdout + r.stderr
    assert f"ROS domain {domain}" in r.stdout and "summary" in r.stdout
    data = json.loads((tmp_path / "demo_summary.json").read_text())
    assert data["summary"]["energy_cost_ratio"] == pytest.approx(1.0, abs=0.03)
    assert (tmp_path / "demo_power.png").read_bytes()[:4] == b"\x89PNG"
