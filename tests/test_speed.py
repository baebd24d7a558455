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


@pytest.mark.slow
@pytest.mark.parametrize("support", ["paper", "trunk"])
def test_judging_only_what_the_answer_needs_gives_the_whole_grids_answer(robot, gait, support):
    """The map judges the force limit from the wanted step length down, a batch at a time; its
    answers are those of the rule over the whole grid (the largest feasible step length not
    above the wanted one, else the smallest feasible), and a command near the configured gait
    judges one batch, not the 199 points (3 s of CPU in the publisher's callback, once)."""
    import numpy as np
    from scalf_energy_ros.model.equations.support import step_length_for
    from scalf_energy_ros.model.prediction.energy import predict_energy
    from scalf_energy_ros.monitor.speed import BATCH
    speed = StepLengthForSpeed(robot, 0.01, 1.0)
    assert speed.step_length(1.2, gait, support, rate=50.0) is not None
    assert speed.judged <= BATCH
    whole = predict_energy(robot, gait.replace(step_length=speed.grid), support, check=False,
                           rate=50.0)
    ok = speed.grid[np.asarray(whole.extras["feasible"], dtype=bool)]
    for v in [50.0, -3.0, 0.0] + list(np.random.default_rng(3).uniform(-0.5, 4.0, 25)):
        wanted = float(step_length_for(robot, support, v, gait.gait_cycle, gait.duty_cycle,
                                       gait.standing_height))
        below = ok[ok <= wanted + 1e-12]
        expected = float(below[-1]) if below.size else float(ok[0])
        assert speed.step_length(v, gait, support, rate=50.0) == expected, v
    assert speed.rebuilds == 1 and speed.judged < speed.grid.size
