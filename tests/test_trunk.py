"""The ``trunk`` support model: the trunk's bounce over a trot with flight phases, the feet
following it, the whole robot's weight on the ground, and the twin walking it as predicted."""
from __future__ import annotations

import numpy as np
import pytest

from scalf_energy_ros.model.description.params import Gait
from scalf_energy_ros.model.equations.trunk import vertical_motion
from scalf_energy_ros.model.prediction.energy import predict_energy
from scalf_energy_ros.model.prediction.robot_model import robot_state

G = 9.80665


@pytest.mark.parametrize("beta,period", [(0.35, 1.0), (0.45, 0.45), (0.2, 0.6), (0.49, 0.8)])
def test_the_bounce_is_the_trunks_equation_of_motion(beta, period):
    """Periodic every half cycle, zero height at touchdown and lift-off, the velocity the
    derivative of the height and the acceleration that of the velocity, the ground's impulse
    over a half cycle the robot's weight for it, no pull and a free fall in flight."""
    n = 200_001
    phase = np.linspace(0.0, 1.0, n)
    m = vertical_motion(beta, period, phase, G)
    t = phase * period
    np.testing.assert_allclose(np.gradient(m.dz, t), m.dz_dot, atol=2e-4)
    inner = slice(1, -1)
    dd = np.gradient(m.dz_dot, t)
    u = np.mod(phase, 0.5)
    smooth = (np.abs(u - beta) > 1e-3) & (u > 1e-3) & (u < 0.5 - 1e-3)   # away from the switches
    np.testing.assert_allclose(dd[inner][smooth[inner]], m.dz_ddot[inner][smooth[inner]],
                               atol=5e-3)
    for switch in (0.0, beta, 0.5, 0.5 + beta):            # the feet meet the ground at -H0
        one = vertical_motion(beta, period, switch, G)
        assert abs(float(one.dz)) < 1e-12
    mid = (np.arange(100_000) + 0.5) / 100_000 * 0.5         # midpoints of a half cycle
    impulse = vertical_motion(beta, period, mid, G).load.mean() * period / 2   # in M g s
    assert impulse == pytest.approx(period / 2, rel=1e-6)
    assert m.load.min() >= -1e-12
    flight = (np.mod(phase, 0.5) > beta + 1e-9)
    np.testing.assert_allclose(m.dz_ddot[flight], -G)
    assert m.dz[np.mod(phase, 0.5) < beta].max() <= 1e-12   # the legs shorten in stance
    np.testing.assert_allclose(vertical_motion(beta, period, phase + 0.5, G).dz, m.dz,
                               atol=1e-12)


def test_the_bounce_vanishes_with_the_flight(robot, gait):
    """As beta rises to 0.5 the flight and the bounce vanish: the energy tends to the level
    stance's, with no jump at beta = 0.5."""
    betas = np.array([0.49, 0.499, 0.4999, 0.5])
    cost = predict_energy(robot, gait.replace(duty_cycle=betas, step_length=betas * 0.5),
                          "trunk").energy_cost
    jumps = np.abs(np.diff(cost)) / cost[-1]
    assert jumps[0] > jumps[1] > jumps[2] and jumps[2] < 1e-3
    near, nearer = (vertical_motion(b, 0.5, np.linspace(0, 1, 1001), G) for b in (0.499, 0.4999))
    assert np.abs(nearer.dz).max() < 0.11 * np.abs(near.dz).max() < 1e-3   # linear in the flight
    assert np.abs(nearer.load - 1.0).max() < 1e-3


def _impulses(robot, gait, n=4000):
    """The ground's impulse on the feet over one cycle (F_x, F_z, T_y), by the midpoint rule."""
    phase = (np.arange(n) + 0.5) / n
    state = robot_state(robot, gait, phase, "trunk")
    f = state.foot_force
    x = robot.hip_x + state.motion.x
    z = robot.hip_offset_z + state.motion.z
    period = float(gait.gait_cycle)
    return (f[..., 0].sum(-1).mean() * period, f[..., 1].sum(-1).mean() * period,
            (z * f[..., 0] - x * f[..., 1]).sum(-1).mean() * period), state


@pytest.mark.parametrize("beta", [0.35, 0.45, 0.5, 0.6, 0.75])
def test_the_ground_carries_the_whole_robot_over_a_cycle(robot, gait, beta):
    """Over a cycle the robot's momentum returns: the feet's vertical impulse is the whole
    robot's weight times T (trunk and legs, 225.36 kg) and the horizontal impulse is zero. At
    beta >= 0.5 the trunk does not bounce: the feet move as the physical model's. Below, the
    legs' motion relative to the trunk in flight is not in the bounce (docs/model.md): the
    vertical impulse falls short by what it would have carried, under 3 %."""
    g = gait.replace(duty_cycle=beta, step_length=beta * 0.5)
    (fx, fz, ty), state = _impulses(robot, g)
    weight = (robot.body_mass + robot.legs_mass) * robot.gravity
    # the whole robot's wrench over the cycle, flight included, returns its momentum exactly
    from scalf_energy_ros.model.equations.trunk import vertical_motion as bounce
    from scalf_energy_ros.model.equations.whole_body import ground_wrench
    sag = robot.sagittal
    lift = bounce(beta, 0.5, state.motion.phase[..., 0], robot.gravity).dz_ddot
    wrench = ground_wrench(robot, state.theta[..., sag], state.theta_dot[..., sag],
                           state.theta_ddot[..., sag], lift)
    whole = wrench.mean(0) * 0.5
    assert whole[1] == pytest.approx(weight * 0.5, rel=1e-4) and abs(whole[0]) < 1e-3 * weight
    flight = ~state.stance.any(-1)
    if beta >= 0.5:
        assert not flight.any()
        assert fz == pytest.approx(weight * 0.5, rel=1e-4) and abs(fx) < 1e-3 * weight
    else:                        # what the feet cannot give in flight, they do not
        dropped = wrench[flight].sum(0) * 0.5 / len(flight)
        np.testing.assert_allclose([fx, fz], whole[:2] - dropped[:2], atol=1e-6 * weight)
        assert abs(dropped[1]) < 0.03 * weight * 0.5
    if beta >= 0.5:
        level = robot_state(robot, g, state.motion.phase[..., 0], "physical")
        np.testing.assert_array_equal(state.theta, level.theta)


def test_the_legs_inertia_moves_the_load(robot, gait):
    """At a short cycle the swing legs' accelerations load the stance feet: the trunk model's
    vertical forces differ from the weight's lever rule by more than 10 % of a foot's load, and
    their sum by more than 5 % of the weight, while a long cycle is near the lever rule."""
    fast = gait.replace(gait_cycle=0.45, step_length=0.6 * 0.5 * 0.45)
    phase = np.linspace(0.0, 1.0, 400, endpoint=False)
    for g, big in ((fast, True), (fast.replace(gait_cycle=1.0, step_length=0.3), False)):
        trunk = robot_state(robot, g, phase, "trunk").foot_force[..., 1]
        level = robot_state(robot, g, phase, "physical").foot_force[..., 1]
        level = level * (robot.body_mass + robot.legs_mass) / robot.body_mass
        share = np.abs(trunk - level).max() / level.max()
        total = np.abs(trunk.sum(-1) / level.sum(-1) - 1.0).max()
        assert (share > 0.10 and total > 0.05) if big else (share < 0.10 and total < 0.05), (
            share, total)


def test_the_feet_follow_the_bounce_and_carry_nothing_in_flight(robot, gait):
    """beta 0.35: every foot's height in the hip frame is the trajectory's minus the bounce,
    and no foot carries force in flight."""
    g = gait.replace(duty_cycle=0.35, gait_cycle=0.8, step_length=0.6 * 0.35 * 0.8)
    phase = np.linspace(0.0, 1.0, 400, endpoint=False)
    state = robot_state(robot, g, phase, "trunk")
    level = robot_state(robot, g, phase, "physical")
    bounce = vertical_motion(0.35, 0.8, phase, robot.gravity)
    np.testing.assert_allclose(state.motion.z, level.motion.z - bounce.dz[:, None], atol=1e-12)
    np.testing.assert_allclose(state.motion.z_dot, level.motion.z_dot - bounce.dz_dot[:, None],
                               atol=1e-12)
    flight = ~state.stance.any(-1)
    assert flight.sum() > 40
    assert np.all(state.foot_force[flight] == 0.0)


def test_the_bounce_costs_energy_and_the_distance_is_the_stance_speeds(robot, gait):
    """Below beta 0.5 the legs absorb and give back the trunk's fall every stance: the trunk
    model's energy is well above the level models'; its distance per cycle is (S + r dphi) /
    beta, the level models' S / beta plus the round feet's roll."""
    from scalf_energy_ros.model.equations.support import stance_roll
    g = gait.replace(duty_cycle=0.35, gait_cycle=0.8, step_length=0.6 * 0.35 * 0.8)
    trunk, physical = predict_energy(robot, g, "trunk"), predict_energy(robot, g, "physical")
    assert float(trunk.total_energy) > 2.0 * float(physical.total_energy)
    roll = float(stance_roll(robot, g))
    assert 0.02 < roll / float(g.step_length) < 0.04
    assert float(physical.distance) == pytest.approx(float(g.step_length) / 0.35)
    assert float(trunk.distance) == pytest.approx((float(g.step_length) + roll) / 0.35)
    assert float(physical.velocity) == pytest.approx(0.6)
    assert float(trunk.velocity) == pytest.approx(0.6 * (1.0 + roll / float(g.step_length)))


@pytest.mark.slow
@pytest.mark.parametrize("beta,period", [(0.35, 0.8), (0.45, 1.0)])
def test_the_twin_walks_the_bounce_the_model_predicts(robot, beta, period):
    """The twin (rig, default gains and noise) walking the trunk model's setpoints at 0.6 m/s
    uses the energy the model predicts within 10 % and walks within 5 % of the speed (the
    level models were 1.5-5x off the twin below beta 0.5)."""
    from scalf_energy_ros.model.description.config import load_params
    from scalf_energy_ros.model.sensing.sensors import process_batch
    from scalf_energy_ros.physics.offline import run_twin
    from scalf_energy_ros.physics.params import physics_from_params
    from scalf_energy_ros.model.equations.support import step_length_for
    physics = physics_from_params(dict(load_params(None)))
    g = Gait(step_length=float(step_length_for(robot, "trunk", 0.6, period, beta, 0.6)),
             gait_cycle=period, step_height=0.08, standing_height=0.6, duty_cycle=beta)
    run = run_twin(robot, physics, g, "trunk", 7 * period, length_noise=1e-5, force_noise=20.0)
    assert run.fell is None
    start, end = 2 * period, 7 * period - 1e-9               # five whole cycles after two
    keep = (run.t >= start - 1e-9) & (run.t <= end)
    est = process_batch(robot, run.t[keep], run.length[keep], run.force[keep]).estimate
    energy = float((est.power * np.gradient(est.t)[:, None, None]).sum()) / 5
    body = (run.body_t >= start) & (run.body_t <= end)
    x, tb = run.body_position[body, 0], run.body_t[body]
    velocity = (x[-1] - x[0]) / (tb[-1] - tb[0])
    assert velocity == pytest.approx(0.6, rel=0.05)
    measured_cost = energy / (velocity * period)
    predicted = float(predict_energy(robot, g, "trunk").energy_cost)
    assert measured_cost == pytest.approx(predicted, rel=0.10)


@pytest.mark.slow
@pytest.mark.parametrize("step_length,standing_height", [(0.25, 0.6), (0.15, 0.7)])
def test_the_twin_walks_the_round_feet_law(robot, step_length, standing_height):
    """The twin's feet are spheres of robot.foot_radius: over a stance its shank turns by
    dphi and the contact rolls r dphi forward, so the trunk walks (S + r dphi) / (beta T).
    On the rig at beta 0.5 (no flight) it does so within 1 %, where the point feet's
    S / (beta T) is 3 % slow (docs/model.md, "The round feet")."""
    from scalf_energy_ros.model.description.config import load_params
    from scalf_energy_ros.model.equations.support import law_velocity
    from scalf_energy_ros.physics.offline import run_twin
    from scalf_energy_ros.physics.params import physics_from_params
    physics = physics_from_params(dict(load_params(None)))
    g = Gait(step_length=step_length, gait_cycle=0.5, step_height=0.08,
             standing_height=standing_height, duty_cycle=0.5)
    run = run_twin(robot, physics, g, "trunk", 4.0, length_noise=0.0, force_noise=0.0)
    assert run.fell is None
    body = (run.body_t >= 1.0) & (run.body_t <= 4.0)          # six whole cycles after two
    x, tb = run.body_position[body, 0], run.body_t[body]
    velocity = (x[-1] - x[0]) / (tb[-1] - tb[0])
    law = float(law_velocity(robot, "trunk", g))
    point_feet = float(g.stance_velocity())
    assert law / point_feet - 1.0 > 0.025
    assert velocity == pytest.approx(law, rel=0.01), (velocity, law, point_feet)
