"""Eq. 1-4: FK(IK(p)) = p, the knee branch, the Jacobian against finite differences."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from scalf_energy_ros.model.equations import kinematics
from scalf_energy_ros.model.errors import UnreachableError


@settings(max_examples=200, deadline=None)
@given(x=st.floats(-0.3, 0.3), z=st.floats(-0.8, -0.35))
def test_fk_of_ik_is_identity(robot, x, z):
    t1, t2 = kinematics.inverse_kinematics(robot.leg, x, z)
    fx, fz = kinematics.forward_kinematics(robot.leg, t1, t2)
    assert fx == pytest.approx(x, abs=1e-12)
    assert fz == pytest.approx(z, abs=1e-12)
    assert 0.0 <= t2 <= np.pi  # the branch of Eq. 2


def test_ik_vectorised_matches_scalar(robot):
    x = np.linspace(-0.2, 0.2, 7)
    z = np.linspace(-0.7, -0.5, 7)
    t1, t2 = kinematics.inverse_kinematics(robot.leg, x, z)
    for i in range(7):
        s1, s2 = kinematics.inverse_kinematics(robot.leg, x[i], z[i])
        assert t1[i] == pytest.approx(float(s1), abs=1e-15)
        assert t2[i] == pytest.approx(float(s2), abs=1e-15)


def test_jacobian_matches_finite_differences(robot):
    rng = np.random.default_rng(1)
    for _ in range(20):
        q = rng.uniform([-1.2, 0.3], [0.2, 2.3])
        jac = kinematics.jacobian(robot.leg, q[0], q[1])
        h = 1e-6
        num = np.empty((2, 2))
        for j in range(2):
            dq = np.zeros(2)
            dq[j] = h
            plus = np.array(kinematics.forward_kinematics(robot.leg, *(q + dq)))
            minus = np.array(kinematics.forward_kinematics(robot.leg, *(q - dq)))
            num[:, j] = (plus - minus) / (2 * h)
        np.testing.assert_allclose(jac, num, atol=1e-8)


def test_joint_motion_recovers_joint_rates(robot):
    """theta_dot = J^-1 p_dot and theta_ddot from p_ddot - J_dot theta_dot."""
    q = np.array([-0.8, 1.8])
    qd = np.array([1.3, -2.1])
    qdd = np.array([-5.0, 7.0])
    jac = kinematics.jacobian(robot.leg, *q)
    p = np.array(kinematics.forward_kinematics(robot.leg, *q))
    pd = jac @ qd
    pdd = jac @ qdd + kinematics.jacobian_dot_qdot(robot.leg, q[0], q[1], qd[0], qd[1])
    theta, theta_dot, theta_ddot, _ = kinematics.joint_motion(robot.leg, p, pd, pdd)
    np.testing.assert_allclose(theta, q, atol=1e-12)
    np.testing.assert_allclose(theta_dot, qd, atol=1e-10)
    np.testing.assert_allclose(theta_ddot, qdd, atol=1e-8)


@pytest.mark.parametrize("x, z", [(0.0, -0.95), (0.9, -0.5), (0.0, 0.1), (np.nan, -0.6)])
def test_unreachable_positions_raise(robot, x, z):
    with pytest.raises(UnreachableError, match="unreachable"):
        kinematics.inverse_kinematics(robot.leg, x, z)


@pytest.mark.parametrize("knee", [1.0, -1.0])
def test_the_float_forms_are_the_array_forms(robot, knee):
    """The twin's per-tick controllers use Eq. 1-3 in Python floats: the same numbers as the
    array forms the model uses, on both knee branches, and no answer above the hip."""
    leg = robot.leg
    rng = np.random.default_rng(3)
    x = rng.uniform(-0.3, 0.3, 50)
    z = rng.uniform(-0.9, -0.45, 50)
    t1, t2 = kinematics.inverse_kinematics(leg, x, z, check=False, knee=knee)
    fx, fz = kinematics.forward_kinematics(leg, t1, t2)
    for i in range(x.size):
        a1, a2 = kinematics.inverse_kinematics_float(leg, float(x[i]), float(z[i]), knee)
        assert (a1, a2) == pytest.approx((t1[i], t2[i]), abs=1e-12)
        assert kinematics.forward_kinematics_float(leg, a1, a2) == pytest.approx(
            (fx[i], fz[i]), abs=1e-12)
    assert all(np.isnan(kinematics.inverse_kinematics_float(leg, 0.1, -leg.hip_length, knee)))
