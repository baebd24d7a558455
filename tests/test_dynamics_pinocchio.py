"""Eq. 5-16 against Pinocchio's RNEA on the same planar two-link leg (independent reference).

The leg is built in Pinocchio from Table 1: two revolute joints about the hip frame's y axis
(theta positive turns the foot backwards, -x, as in Eq. 1), each link's COM at l_m along the
link rotated by epsilon, inertia about the COM (the errata's reading), gravity -z. The foot
force enters as an external force on the shank at the foot point.
"""
import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from scalf_energy_ros.model.equations import dynamics, kinematics  # noqa: E402
from pinocchio_leg import build_leg, rnea  # noqa: E402


@pytest.fixture(scope="module")
def pin_leg(robot):
    return build_leg(robot.leg, robot.gravity)


def test_the_variants_hind_leg_matches_rnea_on_both_knee_branches(robot):
    """The hind leg of config/variant.yaml (other links and masses, the knee bent backward):
    Eq. 5-16 with the foot force against Pinocchio's RNEA of that leg, on its own branch."""
    from conftest import REPO
    from scalf_energy_ros.model.description.config import load_params, robot_from_params
    variant = robot_from_params(load_params(REPO / "config" / "variant.yaml"))
    hind = variant.leg_kinds[variant.leg_names.index("hl")]
    assert hind.knee == -1.0 and hind.leg != robot.leg
    model, data, knee = build_leg(hind.leg, variant.gravity)
    for q, qd, qdd, force in random_states(seed=13, q_lo=[-1.0, -2.6], q_hi=[1.5, -0.3]):
        jac = kinematics.jacobian(hind.leg, q[0], q[1])
        ours = dynamics.joint_torques(hind.leg, q, qd, qdd, variant.gravity, jac=jac,
                                      foot_force=force)
        ref = rnea(model, data, knee, hind.leg, q, qd, qdd, foot_force=force)
        np.testing.assert_allclose(ours, ref, atol=1e-9, rtol=0)


def test_pinocchio_leg_has_the_papers_kinematics(robot, pin_leg):
    model, data, knee = pin_leg
    q = np.array([-0.7, 1.6])
    pin.forwardKinematics(model, data, q)
    foot = data.oMi[knee].act(np.array([0.0, 0.0, -robot.leg.shank_length]))
    x, z = kinematics.forward_kinematics(robot.leg, q[0], q[1])
    assert foot[0] == pytest.approx(float(x), abs=1e-12)
    assert foot[2] == pytest.approx(float(z), abs=1e-12)


def random_states(seed, q_lo, q_hi, n=200):
    """n random (q, q', q'', foot force) of one leg; a force is drawn for every state."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        q = rng.uniform(q_lo, q_hi)
        qd = rng.normal(0.0, 4.0, 2)
        qdd = rng.normal(0.0, 40.0, 2)
        yield q, qd, qdd, rng.normal([0.0, 900.0], [150.0, 300.0])


def test_free_leg_torques_match_rnea(robot, pin_leg):
    model, data, knee = pin_leg
    for q, qd, qdd, _ in random_states(seed=7, q_lo=[-1.5, 0.0], q_hi=[1.0, 2.8]):
        ours = dynamics.joint_torques(robot.leg, q, qd, qdd, robot.gravity)
        ref = rnea(model, data, knee, robot.leg, q, qd, qdd)
        np.testing.assert_allclose(ours, ref, atol=1e-9, rtol=0)


def test_stance_leg_torques_with_foot_force_match_rnea(robot, pin_leg):
    """Corrected Eq. 16: tau = D q'' + H q' + G - J^T F with F the ground force on the foot."""
    model, data, knee = pin_leg
    for q, qd, qdd, force in random_states(seed=11, q_lo=[-1.5, 0.3], q_hi=[1.0, 2.6]):
        jac = kinematics.jacobian(robot.leg, q[0], q[1])
        ours = dynamics.joint_torques(robot.leg, q, qd, qdd, robot.gravity, jac=jac,
                                      foot_force=force)
        ref = rnea(model, data, knee, robot.leg, q, qd, qdd, foot_force=force)
        np.testing.assert_allclose(ours, ref, atol=1e-9, rtol=0)


@pytest.mark.parametrize("config", ["scalf.yaml", "variant.yaml"])
def test_the_whole_robots_wrench_is_rneas_hip_reactions(config):
    """The trunk model's ground wrench (model/equations/whole_body.py) against Pinocchio: the
    force and moment each hip must give its leg (RNEA's joint force of the hip pitch joint,
    moved to the body origin), plus the trunk's weight and bounce, for random joint motions of
    four legs (the variant's legs of two kinds, knees both ways)."""
    from conftest import REPO
    from scalf_energy_ros.model.description.config import load_params, robot_from_params
    from scalf_energy_ros.model.equations.whole_body import ground_wrench
    robot = robot_from_params(load_params(REPO / "config" / config))
    rng = np.random.default_rng(5)
    n_legs = len(robot.leg_names)
    theta = rng.uniform([-0.8, 0.3], [0.8, 2.2], (20, n_legs, 2))
    theta[..., 1] *= np.array([k.knee for k in robot.leg_kinds])[:, None][..., 0]
    theta_dot = rng.uniform(-6, 6, theta.shape)
    theta_ddot = rng.uniform(-200, 200, theta.shape)
    body_z_ddot = rng.uniform(-9.0, 20.0, 20)
    ours = ground_wrench(robot, theta, theta_dot, theta_ddot, body_z_ddot)
    for s in range(20):
        # the trunk's vertical acceleration is an added gravity for every body on it
        total = np.array([robot.body_mass * robot.body_acceleration,
                          robot.body_mass * (robot.gravity + body_z_ddot[s]), 0.0])
        for i, kind in enumerate(robot.leg_kinds):
            model, data, _ = build_leg(kind.leg, robot.gravity + body_z_ddot[s])
            q, qd, qdd = theta[s, i], theta_dot[s, i], theta_ddot[s, i]
            pin.rnea(model, data, q, qd, qdd)
            pin.forwardKinematics(model, data, q)     # the joint's placement (RNEA leaves it)
            f = data.oMi[1].act(data.f[1])            # on the leg from the hip, in {O_h}
            hip = np.array([robot.hip_x[i], 0.0, robot.hip_offset_z])
            moment = f.angular + np.cross(hip, f.linear)          # about the body origin
            total += np.array([f.linear[0], f.linear[2], moment[1]])
        np.testing.assert_allclose(ours[s], total, rtol=1e-9, atol=1e-7)
