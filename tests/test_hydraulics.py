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


def test_eq36_and_eq42_are_inverses(robot):
    act = robot.actuator
    rng = np.random.default_rng(2)
    theta = rng.uniform([-1.2, 1.0], [-0.3, 2.2], (500, 2))
    c = hydraulics.cylinder_lengths(act, theta)
    np.testing.assert_allclose(hydraulics.joint_angles(act, c), theta, atol=1e-10)
    c_back = hydraulics.cylinder_lengths(act, hydraulics.joint_angles(act, c))
    np.testing.assert_allclose(c_back, c, atol=1e-12)


def test_torque_force_round_trip_and_virtual_work(robot):
    act = robot.actuator
    theta = np.array([-0.7, 1.8])
    theta_dot = np.array([1.5, -2.0])
    c = hydraulics.cylinder_lengths(act, theta)
    tau = np.array([-120.0, 300.0])
    f = hydraulics.cylinder_force_from_torque(act, c, tau)
    np.testing.assert_allclose(hydraulics.joint_torque_from_force(act, c, f), tau)
    c_dot = hydraulics.cylinder_velocity(act, theta, theta_dot)
    # power through the cylinder equals joint power: tau theta' = -f c' (f positive = tension)
    assert tau @ theta_dot == pytest.approx(-(f @ c_dot))


def test_lengths_outside_geometry_give_nan_angle(robot):
    act = robot.actuator
    theta = hydraulics.joint_angles(act, np.array([act.geometric_max[0] + 0.01, 0.28]))
    assert np.isnan(theta[0]) and np.isfinite(theta[1])


def test_stroke_check_names_cylinder_and_limit(robot):
    act = robot.actuator
    with pytest.raises(StrokeLimitError, match=r"knee cylinder at 0\.3300 m, outside its stroke"):
        hydraulics.check_stroke(act, np.array([[0.32, 0.33]]))
    hydraulics.check_stroke(act, np.array([[0.32, 0.28]]))
