"""The rearranged element-wise kernels equal the paper's form."""

import numpy as np

from scalf_energy_ros.model.equations import hydraulics


def _lengths(robot, n=2000, seed=4):
    act = robot.actuator
    return np.random.default_rng(seed).uniform(act.geometric_min + 1e-4,
                                               act.geometric_max - 1e-4, (n, act.n_joints))


def test_joint_angle_equals_eq42_as_printed(planar_robot):
    act = planar_robot.actuator
    c = _lengths(planar_robot)
    a, b = act.a, act.b
    paper = np.pi * np.array([0.5, 1.0]) - np.arccos((a**2 + b**2 - c**2) / (2 * a * b)) \
        - act.angle_offsets
    np.testing.assert_allclose(hydraulics.joint_angles_in_range(act, c), paper,
                               rtol=0, atol=1e-9)


def test_the_rolling_hip_angle_is_its_triangle(robot):
    """The rolling hip's Eq. 42 analogue: theta0 = alpha0 - arccos(...), read with its sign
    (mirror -1: alpha = alpha0 + theta0)."""
    act = robot.actuator
    lengths = _lengths(robot)
    c = lengths[:, 0]
    a, b = act.a[0], act.b[0]
    alpha = np.arccos((a**2 + b**2 - c**2) / (2 * a * b))
    got = hydraulics.joint_angles_in_range(act, lengths)[:, 0]
    np.testing.assert_allclose(got, act.roll_mount_angle - alpha, rtol=0, atol=1e-9)
    assert robot.leg_kinds[0].mirror[0] == -1.0


def test_moment_arm_equals_corrected_eq44(robot):
    act = robot.actuator
    c = _lengths(robot)
    a, b = act.a, act.b
    cos_psi = (a**2 + c**2 - b**2) / (2 * a * c)
    np.testing.assert_allclose(hydraulics.moment_arm_in_range(act, c),
                               a * np.sqrt(1 - cos_psi**2), rtol=1e-9, atol=1e-12)


def test_friction_power_sign_form_equals_eq35_times_velocity(robot):
    v = np.concatenate([np.linspace(-0.5, 0.5, 2001), [0.0, 1e-9, -1e-9, 3.0, -3.0]])
    np.testing.assert_allclose(hydraulics.friction_power(robot.friction, v),
                               hydraulics.friction_force(robot.friction, v) * v,
                               rtol=1e-12, atol=1e-15)
    assert hydraulics.friction_power(robot.friction, np.array([0.0]))[0] == 0.0


