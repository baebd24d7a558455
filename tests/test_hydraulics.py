"""Eq. 35 golden values, Eq. 36 <-> Eq. 42 round trip, torque/force (Eq. 44), stroke limits."""
import numpy as np
import pytest

from scalf_energy_ros.model.equations import hydraulics
from scalf_energy_ros.model.errors import StrokeLimitError

GOLDEN = [(0.01, 67.60251357097776), (-0.002, -65.38954586150572), (0.2, 94.00004858790376),
          (-0.18, -82.40000000013598), (0.0, 0.0)]


@pytest.mark.parametrize("v, expected", GOLDEN)
def test_friction_golden_values(robot, v, expected):
    """Same values as IHMC's AsymmetricCoulombViscousStribeckFrictionModel test."""
    assert float(hydraulics.friction_force(robot.friction, v)) == pytest.approx(expected, rel=1e-12, abs=1e-12)


def test_friction_power_never_negative(robot):
    v = np.linspace(-0.5, 0.5, 1001)
    assert np.all(hydraulics.friction_power(robot.friction, v) >= 0)


def test_eq36_and_eq42_are_inverses(planar_robot):
    act = planar_robot.actuator
    rng = np.random.default_rng(2)
    theta = rng.uniform([-1.2, 1.0], [-0.3, 2.2], (500, 2))
    c = hydraulics.cylinder_lengths(act, theta)
    np.testing.assert_allclose(hydraulics.joint_angles(act, c), theta, atol=1e-10)
    c_back = hydraulics.cylinder_lengths(act, hydraulics.joint_angles(act, c))
    np.testing.assert_allclose(c_back, c, atol=1e-12)


def test_torque_force_round_trip_and_virtual_work(planar_robot):
    act = planar_robot.actuator
    theta = np.array([-0.7, 1.8])
    theta_dot = np.array([1.5, -2.0])
    c = hydraulics.cylinder_lengths(act, theta)
    tau = np.array([-120.0, 300.0])
    f = hydraulics.cylinder_force_from_torque(act, c, tau)
    np.testing.assert_allclose(hydraulics.joint_torque_from_force(act, c, f), tau)
    c_dot = hydraulics.cylinder_velocity(act, theta, theta_dot)
    # power through the cylinder equals joint power: tau theta' = -f c' (f positive = tension)
    assert tau @ theta_dot == pytest.approx(-(f @ c_dot))


def test_lengths_outside_geometry_give_nan_angle(planar_robot):
    act = planar_robot.actuator
    theta = hydraulics.joint_angles(act, np.array([act.geometric_max[0] + 0.01, 0.28]))
    assert np.isnan(theta[0]) and np.isfinite(theta[1])


def test_stroke_check_names_cylinder_and_limit(planar_robot):
    act = planar_robot.actuator
    with pytest.raises(StrokeLimitError, match=r"knee cylinder at 0\.3300 m, outside its stroke"):
        hydraulics.check_stroke(act, np.array([[0.32, 0.33]]))
    hydraulics.check_stroke(act, np.array([[0.32, 0.28]]))


def test_the_rolling_hip_is_a_cylinder_of_the_same_triangle(robot):
    """SCalf's 3-DoF leg: Eq. 36 <-> Eq. 42 and Eq. 44's virtual work hold for the rolling
    hip's cylinder as for the pitch ones, and the pitch joints are the planar leg's."""
    act = robot.actuator
    assert act.n_joints == 3 and act.rolling_hip
    rng = np.random.default_rng(3)
    theta = rng.uniform([-0.4, -1.2, 1.0], [0.4, -0.3, 2.2], (500, 3))
    kind = robot.leg_kinds[0]
    c = hydraulics.cylinder_lengths(act, kind.mirror * theta)
    np.testing.assert_allclose(kind.mirror * hydraulics.joint_angles(act, c), theta, atol=1e-10)
    planar = robot.planar().actuator
    np.testing.assert_array_equal(c[:, 1:], hydraulics.cylinder_lengths(planar, theta[:, 1:]))
    # abduction (theta0 > 0) lengthens the rolling hip's cylinder: alpha0 + theta0
    assert np.all(np.diff(c[np.argsort(theta[:, 0]), 0]) > 0)
    eps = 1e-7
    th = np.array([0.2, -0.7, 1.8])
    dc = (hydraulics.cylinder_lengths(act, kind.mirror * (th + eps))
          - hydraulics.cylinder_lengths(act, kind.mirror * (th - eps))) / (2 * eps)
    arm = kind.mirror * hydraulics.moment_arm(act, hydraulics.cylinder_lengths(act, kind.mirror * th))
    np.testing.assert_allclose(-arm, dc, rtol=1e-7)     # x_p' = -(signed arm) theta_dot


def test_stroke_check_names_the_rolling_hip(robot):
    act = robot.actuator
    with pytest.raises(StrokeLimitError, match=r"rolling hip cylinder at 0\.2500 m"):
        hydraulics.check_stroke(act, np.array([[0.25, 0.32, 0.28]]))
