"""The paper's Tables 5-8 and trends of Sec. 5.2 (support model 'paper')."""
import numpy as np
import pytest

from scalf_energy_ros.model.prediction.energy import predict_energy
from scalf_energy_ros.studies import paper_data
from scalf_energy_ros.studies.reproduce import reproduce, table_error_summary


@pytest.fixture(scope="module")
def rows(robot, gait):
    return reproduce(robot, gait)


def test_tables_5_to_8_within_tolerance(rows):
    summary = table_error_summary(rows)
    assert summary["n"] == 22
    assert summary["mean_abs_error_pct"] <= 1.2
    assert summary["max_abs_error_pct"] <= 6.0


def test_every_trend_of_section_5_2(rows):
    verdicts = {r.table: r.trend_ok for r in rows if r.trend_ok is not None}
    assert verdicts == {"Table 5": True, "Table 6": True, "Table 7": True, "Table 8": True}


def test_energy_and_cost_trends_direct(robot, gait):
    """Energy and E_cost rise with H and S, fall with H0 and T."""
    for name, values, sign in (("step_height", [0.04, 0.12, 0.2], 1),
                               ("step_length", [0.15, 0.3, 0.5], 1),
                               ("standing_height", [0.5, 0.6, 0.7], -1),
                               ("gait_cycle", [0.5, 0.75, 1.0], -1)):
        p = predict_energy(robot, gait.replace(**{name: np.array(values)}), samples_per_cycle=800)
        assert np.all(sign * np.diff(p.total_energy) > 0), name
        assert np.all(sign * np.diff(p.energy_cost) > 0), name
    # Fig. 13: E_cost grows more slowly than E with S
    p = predict_energy(robot, gait.replace(step_length=np.array(paper_data.FIG13_STEP_LENGTHS)),
                       samples_per_cycle=800)
    assert p.energy_cost[-1] / p.energy_cost[0] < p.total_energy[-1] / p.total_energy[0]


def test_paper_model_best_duty_cycle_is_0_4(robot, gait):
    betas = np.array([0.2, 0.3, 0.4, 0.5, 0.6, 0.7])
    p = predict_energy(robot, gait.replace(duty_cycle=betas))
    assert betas[np.argmin(p.energy_cost)] == pytest.approx(0.4)


def test_physical_model_moves_best_duty_cycle_to_0_3_or_below(robot, gait):
    betas = np.array([0.2, 0.3, 0.4, 0.5, 0.6, 0.7])
    p = predict_energy(robot, gait.replace(duty_cycle=betas), "physical")
    assert betas[np.argmin(p.energy_cost)] <= 0.3


def test_beta_04_split(robot, gait):
    p = predict_energy(robot, gait.replace(duty_cycle=0.4)).as_dict()
    assert p["total_energy_j"] == pytest.approx(paper_data.BETA_04["total_energy_j"], rel=0.03)
    assert p["stance_energy_j"] == pytest.approx(paper_data.BETA_04["stance_energy_j"], rel=0.03)
    assert p["swing_energy_j"] == pytest.approx(paper_data.BETA_04["swing_energy_j"], rel=0.03)
    # step height has no influence on the stance phase (Sec. 5.2.2)
    q = predict_energy(robot, gait.replace(duty_cycle=0.4, step_height=0.16)).as_dict()
    assert q["stance_energy_j"] == pytest.approx(p["stance_energy_j"], rel=1e-9)


def test_ecost_is_robot_energy_over_2s_for_paper(robot, gait):
    p = predict_energy(robot, gait.replace(duty_cycle=0.4))
    assert float(p.energy_cost) == pytest.approx(float(p.total_energy) / (2 * gait.step_length))
    assert float(p.total_energy) == pytest.approx(4 * float(p.leg_energy[p.leg("rf")]))


def test_quadrature_converged(robot, gait):
    coarse = predict_energy(robot, gait, samples_per_cycle=1000).energy_cost
    fine = predict_energy(robot, gait, samples_per_cycle=8000).energy_cost
    assert float(coarse) == pytest.approx(float(fine), rel=2e-4)


def test_sweep_is_one_vectorised_call_equal_to_single_calls(robot, gait):
    values = np.array([0.3, 0.45, 0.6])
    sweep = predict_energy(robot, gait.replace(duty_cycle=values), samples_per_cycle=500)
    for i, v in enumerate(values):
        one = predict_energy(robot, gait.replace(duty_cycle=float(v)), samples_per_cycle=500)
        assert float(sweep.energy_cost[i]) == pytest.approx(float(one.energy_cost), rel=1e-12)
    grid = predict_energy(robot, gait.replace(step_length=np.array([[0.2], [0.3]]),
                                              duty_cycle=np.array([[0.4, 0.5]])),
                          samples_per_cycle=500)
    assert grid.energy_cost.shape == (2, 2)


def test_infeasible_gaits_marked_not_dropped(robot, gait):
    p = predict_energy(robot, gait.replace(standing_height=np.array([0.6, 0.9])), check=False)
    assert p.extras["feasible"].tolist() == [True, False]
    assert np.isfinite(p.energy_cost[0]) and np.isnan(p.energy_cost[1])
