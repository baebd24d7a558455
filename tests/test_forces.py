"""Eq. 17-33: minimum-norm foot forces; closed form against numpy.linalg.pinv."""
import numpy as np
import pytest

from scalf_energy_ros.model.equations.forces import (balance_matrix, body_wrench, minimum_norm_forces,
                                           two_leg_forces)
from scalf_energy_ros.model.equations.support import equivalent_legs, foot_forces


def test_closed_form_eq23_32_equals_pseudo_inverse():
    rng = np.random.default_rng(5)
    x = rng.uniform(-1, 1, (100, 2))
    z = rng.uniform(-0.9, -0.4, (100, 2))
    v = rng.normal(0, 500, (100, 3))
    closed = two_leg_forces(x[:, 0], z[:, 0], x[:, 1], z[:, 1], v).reshape(100, 4)
    ref = np.einsum("nij,nj->ni", np.linalg.pinv(balance_matrix(x, z)), v)
    np.testing.assert_allclose(closed, ref, atol=1e-9)


def test_minimum_norm_any_stance_set_equals_pinv():
    rng = np.random.default_rng(6)
    x = rng.uniform(-1, 1, (50, 4))
    z = rng.uniform(-0.9, -0.4, (50, 4))
    stance = rng.random((50, 4)) < 0.6
    v = body_wrench(200.0, 9.81, 0.3)
    ours = minimum_norm_forces(x, z, v, stance).reshape(50, 8)
    ref = np.einsum("nij,j->ni", np.linalg.pinv(balance_matrix(x, z, stance)), v)
    np.testing.assert_allclose(ours, ref, atol=1e-8)
    assert np.all(ours.reshape(50, 4, 2)[~stance] == 0.0)


def test_forces_balance_the_body(robot):
    v = body_wrench(robot.body_mass, robot.gravity)
    f = two_leg_forces(0.8, -0.75, -0.56, -0.75, v)
    b = balance_matrix(np.array([0.8, -0.56]), np.array([-0.75, -0.75]))
    np.testing.assert_allclose(b @ f.reshape(4), v, atol=1e-9)
    assert f[:, 1].sum() == pytest.approx(robot.weight)  # sum f_z = +M g: force ON the feet


@pytest.mark.parametrize("support", ["paper", "physical"])
@pytest.mark.parametrize("beta", [0.3, 0.5, 0.65])
def test_symmetric_legs_have_equal_energy(robot, gait, support, beta):
    """The predictor evaluates RF and LH only; the full four-leg evaluation agrees."""
    from scalf_energy_ros.model.prediction.energy import cycle_quadrature, joint_power
    from scalf_energy_ros.model.prediction.robot_model import robot_state
    g = gait.replace(duty_cycle=beta)
    phase, weight = cycle_quadrature(robot, g, 4000)
    state = robot_state(robot, g, phase, support)
    mech, fric = joint_power(robot, state)
    per_leg = ((mech + fric).sum(-1) * weight[..., None]).sum(-2) * g.gait_cycle
    reps, mapping = equivalent_legs(robot)
    assert reps == [0, 2] and mapping == [0, 0, 1, 1]
    np.testing.assert_allclose(per_leg[0], per_leg[1], rtol=1e-3)
    np.testing.assert_allclose(per_leg[2], per_leg[3], rtol=1e-3)
    # the predictor takes the representatives from the four-leg state when it evaluates the
    # pump's side too: the same as evaluating them alone
    alone, taken = robot_state(robot, g, phase, support, legs=reps), state.of_legs(reps)
    for name in ("theta", "theta_dot", "theta_ddot", "foot_force", "torque", "cylinder_length",
                 "cylinder_velocity", "cylinder_force"):
        np.testing.assert_allclose(getattr(taken, name), getattr(alone, name), rtol=1e-13,
                                   atol=1e-9, err_msg=name)
    np.testing.assert_array_equal(taken.stance, alone.stance)
    np.testing.assert_array_equal(taken.motion.x, alone.motion.x)


def test_physical_support_carries_the_weight_on_average(robot, gait):
    """Vertical impulse over a cycle is M g T for every beta (flight phases included)."""
    from scalf_energy_ros.model.prediction.energy import cycle_quadrature
    from scalf_energy_ros.model.prediction.robot_model import robot_state
    for beta in (0.25, 0.5, 0.7):
        g = gait.replace(duty_cycle=beta)
        phase, weight = cycle_quadrature(robot, g, 4000)
        state = robot_state(robot, g, phase, "physical")
        mean_fz = (state.foot_force[..., 1].sum(-1) * weight).sum()
        assert mean_fz == pytest.approx(robot.weight, rel=1e-9)
        paper = robot_state(robot, g, phase, "paper")
        mean_paper = (paper.foot_force[..., 1].sum(-1) * weight).sum()
        assert mean_paper == pytest.approx(2 * beta * robot.weight, rel=1e-9)


def test_support_forces_zero_in_swing(robot, gait):
    fx = np.array([[0.8, 0.7, -0.6, -0.5]])
    fz = np.full((1, 4), -0.75)
    stance = np.array([[True, False, False, True]])
    f = foot_forces(robot, "paper", fx, fz, stance, 0.5)
    assert np.all(f[0, [1, 2]] == 0.0)
    assert f[0, :, 1].sum() == pytest.approx(robot.weight)
