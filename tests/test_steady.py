"""The steady walk: a twin measurement set against the model leaves the start-up cycles out, by
the rule the energy seekers use after each gait change (analysis/steady.py)."""
from __future__ import annotations

import math

import pytest

from scalf_energy_ros.analysis.steady import SETTLE_CYCLES, steady_walk
from scalf_energy_ros.seek.evaluation import EvaluationRule, judge
from scalf_energy_ros.seek.twin import cycles_of


def rows(n, energy=100.0, distance=0.5, period=0.5, supply=1000.0):
    """``n`` whole-cycle rows as the analysis writes them, cycle k dearer by k J."""
    return [{"start": k * period, "end": (k + 1) * period, "total_energy_j": energy + k,
             "distance_m": distance, "supply_energy_j": supply, "distance_source": "odometry"}
            for k in range(n)]


def test_the_steady_walk_is_the_cycles_after_the_start_up():
    walk = steady_walk(rows(7))
    assert (walk.cycles, walk.settle_cycles) == (4, SETTLE_CYCLES)
    assert walk.energy == pytest.approx(sum(100.0 + k for k in range(3, 7)))
    assert walk.energy_cost == pytest.approx(walk.energy / 2.0)
    assert walk.supply_energy_cost == pytest.approx(4000.0 / 2.0)
    assert walk.velocity == pytest.approx(1.0)
    assert steady_walk(rows(7), settle=0).cycles == 7


def test_too_short_a_walk_has_no_steady_walk_and_a_missing_pump_is_nan():
    assert steady_walk(rows(SETTLE_CYCLES)) is None and steady_walk([]) is None
    partial = rows(5)
    partial[4]["supply_energy_j"] = None
    walk = steady_walk(partial)
    assert math.isfinite(walk.energy_cost) and math.isnan(walk.supply_energy_cost)
    still = [dict(r, distance_m=0.0) for r in rows(5)]
    assert math.isnan(steady_walk(still).energy_cost) and steady_walk(still).velocity == 0.0


def test_the_seekers_and_the_sweep_measure_by_one_rule():
    """tune and the optimizer node judge the same cycles the sweep and simulate call steady."""
    assert EvaluationRule().settle_cycles == SETTLE_CYCLES
    cycles = rows(9)
    walk = steady_walk(cycles)
    ev = judge(cycles_of(cycles), 1.0, EvaluationRule(eval_cycles=walk.cycles))
    assert ev.valid and ev.cycles == walk.cycles
    assert ev.energy_cost == pytest.approx(walk.energy_cost, rel=1e-15)
    assert ev.supply_energy_cost == pytest.approx(walk.supply_energy_cost, rel=1e-15)
    assert ev.velocity == pytest.approx(walk.velocity, rel=1e-15)


@pytest.mark.slow     # a 10 s twin walk
def test_the_start_up_is_not_the_steady_walk(robot, tmp_path):
    """β 0.55, T 0.8 s at 1 m/s on the rig: the walk from standing settles over several cycles
    (its first whole cycle costs about 1.5 times the model's steady prediction). Over every
    whole cycle it measured 1.10 times the prediction; its steady walk is within 5 %."""
    pytest.importorskip("mujoco")
    from scalf_energy_ros.model.description.config import gait_from_params, load_params
    from scalf_energy_ros.model.equations.support import step_length_for
    from scalf_energy_ros.physics.measure import measure_gait
    from scalf_energy_ros.physics.params import physics_from_params
    params = load_params()
    gait = gait_from_params(params).replace(duty_cycle=0.55, gait_cycle=0.8)
    gait = gait.replace(step_length=float(step_length_for(robot, "trunk", 1.0, 0.8, 0.55,
                                                          gait.standing_height)))
    _, s = measure_gait(robot, physics_from_params(params), gait, "trunk", 10.0,
                        tmp_path / "bag", start=1.8e9, length_noise=1e-5, force_noise=20.0)
    predicted = s["predicted_energy_cost_j_per_m"]
    first = s["cycles"][0]
    assert first["total_energy_j"] / first["distance_m"] > 1.3 * predicted
    assert s["steady_cycles"] == len(s["cycles"]) - SETTLE_CYCLES >= 6
    assert s["steady_over_predicted"] == pytest.approx(1.0, abs=0.05)
    assert s["measured_over_predicted"] > s["steady_over_predicted"] + 0.04
    assert s["steady_velocity_m_s"] > s["velocity_m_s"]
    assert s["steady_over_predicted_supply"] == pytest.approx(1.0, abs=0.05)
