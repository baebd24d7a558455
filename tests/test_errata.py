"""Every correction of docs/errata.md has a test: the printed form is wrong, ours is right."""
import numpy as np
import pytest

from scalf_energy_ros.model.equations import dynamics, hydraulics, kinematics
from scalf_energy_ros.model.equations.trajectory import foot_motion


def test_table1_inertias_are_about_the_com(robot):
    """About the joint shafts, I - m l_m^2 would be a negative COM inertia."""
    leg = robot.leg
    assert leg.thigh_inertia - leg.thigh_mass * leg.thigh_com_distance ** 2 < 0
    assert leg.shank_inertia - leg.shank_mass * leg.shank_com_distance ** 2 < 0
    # and D22 (Eq. 9) carries the parallel-axis term m2 l_m2^2 + I2 explicitly
    d = dynamics.inertia_matrix(leg, np.array([0.0, 1.0]))
    assert d[1, 1] == pytest.approx(leg.shank_mass * leg.shank_com_distance ** 2 + leg.shank_inertia)


def test_eq10_coriolis_layout_conserves_energy(robot):
    """With H = [[H11, H12], [H21, H22]], D' - 2H is skew: q'(D' - 2H)q' = 0. As printed
    (transposed), the first row of H q' would vanish identically."""
    leg = robot.leg
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.uniform(-1, 2, 2)
        qd = rng.normal(0, 3, 2)
        h = dynamics.coriolis_matrix(leg, q, qd)
        eps = 1e-7
        d_dot = (dynamics.inertia_matrix(leg, q + eps * qd) - dynamics.inertia_matrix(leg, q - eps * qd)) / (2 * eps)
        assert qd @ (d_dot - 2 * h) @ qd == pytest.approx(0.0, abs=1e-6)
    q, qd = np.array([0.3, 1.2]), np.array([2.0, -1.0])
    printed_first_row = dynamics.coriolis_matrix(leg, q, qd).T[0] @ qd
    ours_first_row = dynamics.coriolis_matrix(leg, q, qd)[0] @ qd
    assert abs(ours_first_row) > 0.1
    # printed [[H11, H21], ...] row 1 = H11 q1' + H21 q2' = (-q2' q1' + q1' q2') h = 0
    assert printed_first_row == pytest.approx(0.0, abs=1e-12)


def test_eq15_knee_gravity_uses_sin(robot):
    """A hanging leg (COM straight below the joints) needs no knee torque."""
    leg = robot.leg
    theta1 = -leg.thigh_com_angle
    theta2 = -leg.shank_com_angle - theta1  # shank COM straight below the knee
    g = dynamics.gravity_vector(leg, np.array([theta1, theta2]), robot.gravity)
    assert g[1] == pytest.approx(0.0, abs=1e-12)
    printed = leg.shank_mass * robot.gravity * leg.shank_com_distance * np.cos(theta1 + theta2 + leg.shank_com_angle)
    assert printed == pytest.approx(leg.shank_mass * robot.gravity * leg.shank_com_distance)


def test_eq16_foot_force_sign_supports_the_body(robot):
    """With the ground pushing up on the foot, a straight-ish standing leg needs a knee torque
    that resists folding: tau = ... - J^T F. Checked by virtual work: tau . q' = -F . p'."""
    leg = robot.leg
    q = np.array([-0.8, 1.7])
    qd = np.array([0.4, -0.9])
    jac = kinematics.jacobian(leg, *q)
    f = np.array([0.0, 1000.0])
    tau_contact = dynamics.joint_torques(leg, q, qd, np.zeros(2), 0.0, jac=jac, foot_force=f) \
        - dynamics.joint_torques(leg, q, qd, np.zeros(2), 0.0)
    assert tau_contact @ qd == pytest.approx(-(f @ (jac @ qd)), rel=1e-12)


def test_eq40_swing_period_is_one_minus_beta_times_t(gait):
    """As printed (1 - beta T) the foot would jump at lift-off; corrected z is continuous."""
    beta, period, h = 0.3, gait.gait_cycle, gait.step_height
    g = gait.replace(duty_cycle=beta)
    eps = 1e-9
    before = foot_motion(g, beta - eps)
    after = foot_motion(g, beta + eps)
    assert after.z == pytest.approx(before.z, abs=1e-6)
    t = beta * period
    printed = -g.standing_height + h / 2 * (1 - np.cos(2 * np.pi * t / (1 - beta * period)
                                                   - 2 * np.pi * beta / (1 - beta)))
    assert abs(printed - before.z) > 0.03


def test_eq44_moment_arm_is_a_sin_psi(planar_robot):
    """tau = f a sin(psi) equals the virtual-work arm |dc/dtheta|; printed sqrt(1 - cos psi) is
    ~0.19 m, beyond the mount distance b."""
    act = planar_robot.actuator
    theta = np.array([-0.8, 1.8])
    eps = 1e-7
    dc = (hydraulics.cylinder_lengths(act, theta + eps) - hydraulics.cylinder_lengths(act, theta - eps)) / (2 * eps)
    c = hydraulics.cylinder_lengths(act, theta)
    np.testing.assert_allclose(hydraulics.moment_arm(act, c), np.abs(dc), rtol=1e-7)
    cos_psi = (act.a ** 2 + c ** 2 - act.b ** 2) / (2 * act.a * c)
    printed = act.a * np.sqrt(1 - np.cos(cos_psi))
    assert np.all(printed > 0.15) and np.all(hydraulics.moment_arm(act, c) < act.b + 1e-12)


def test_table3_stance_z_is_minus_h0(gait):
    m = foot_motion(gait, np.array([0.0, gait.duty_cycle]))
    np.testing.assert_allclose(m.z, -gait.standing_height)


def test_table2_angles_read_in_degrees(robot, config_path):
    from scalf_energy_ros.model.description.config import load_params, robot_from_params
    params = load_params(config_path)
    assert params["robot.actuator.angle_unit"] == "degrees"
    assert robot.actuator.angles[1] == pytest.approx(np.radians(0.96))
    params["robot.actuator.angle_unit"] = "radians"
    params["robot.actuator.roll_mount_angle"] = np.radians(params["robot.actuator.roll_mount_angle"])
    assert robot_from_params(params).actuator.angles[1] == pytest.approx(0.96)
