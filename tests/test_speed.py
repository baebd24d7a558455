"""/cmd_vel to step length (monitor/speed.py): the support model's own velocity, the feasible grid
built once per gait, clamping to what is feasible."""
import pytest

from scalf_energy_ros.monitor.speed import GRID_STEP, StepLengthForSpeed
from scalf_energy_ros.model.errors import ModelError
from scalf_energy_ros.model.prediction.feasibility import check_feasible


@pytest.mark.slow
def test_speed_by_each_support_models_velocity(robot, gait):
    speed = StepLengthForSpeed(robot, 0.01, 1.0)
    # paper: v = 2S/T -> 1.2 m/s at T = 0.5 s is S = 0.3 m
    assert speed.step_length(1.2, gait, "paper") == pytest.approx(0.3)
    # physical: v = S/(beta T) -> 1 m/s at beta 0.4, T 0.5 s is S = 0.2 m
    g = gait.replace(duty_cycle=0.4)
    assert speed.step_length(1.0, g, "physical") == pytest.approx(0.2)
    assert speed.rebuilds == 2


@pytest.mark.slow
def test_grid_built_once_per_gait_and_clamped_to_feasible(robot, gait):
    speed = StepLengthForSpeed(robot, 0.01, 1.0)
    for v in (0.2, 0.4, 0.6, 0.8, 1.0):
        speed.step_length(v, gait.replace(step_length=0.1 + v / 10), "paper")  # S ignored
    assert speed.rebuilds == 1                          # only S changed: one grid
    top = speed.step_length(50.0, gait, "paper", rate=500.0)
    assert 0.3 < top < 1.0
    check_feasible(robot, gait.replace(step_length=top), "paper", rate=500.0)
    with pytest.raises(ModelError):                     # one grid step further is not
        check_feasible(robot, gait.replace(step_length=top + GRID_STEP), "paper", rate=500.0)
    assert speed.step_length(-3.0, gait, "paper") == pytest.approx(0.01)   # never backwards


@pytest.mark.slow
def test_no_feasible_step_length(robot, gait):
    speed = StepLengthForSpeed(robot, 0.01, 1.0)
    assert speed.step_length(1.0, gait.replace(standing_height=0.95), "paper") is None
