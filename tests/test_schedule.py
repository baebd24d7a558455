"""The gait schedule behind the trajectory publisher and the monitor: a change begins at the
next cycle boundary, blends over a cycle with a smootherstep, and the blended trajectory is
continuous and differentiable (checked against numerical derivatives, not against itself)."""
import numpy as np
import pytest

from scalf_energy_ros.monitor.schedule import GaitSchedule, smootherstep

NEW = dict(step_length=0.3, duty_cycle=0.42, gait_cycle=0.6)


def test_smootherstep_ends_and_derivatives():
    s = np.linspace(0.0, 1.0, 20001)
    w, dw, ddw = smootherstep(s)
    assert (w[0], w[-1], dw[0], dw[-1], ddw[0], ddw[-1]) == (0.0, 1.0, 0.0, 0.0, 0.0, 0.0)
    inner = slice(1, -1)                               # central differences
    np.testing.assert_allclose(np.gradient(w, s)[inner], dw[inner], atol=1e-6)
    np.testing.assert_allclose(np.gradient(dw, s)[inner], ddw[inner], atol=1e-3)
    assert np.all(np.diff(w) >= 0)                     # monotone: no overshoot


def test_a_change_begins_at_the_next_boundary_and_replaces_a_waiting_one(robot, gait):
    sched = GaitSchedule(robot, gait, "paper", 0.0)
    seg = sched.request(gait.replace(**NEW), 0.73)
    assert seg.begin == pytest.approx(1.0)             # T = 0.5 s: boundaries 0.5, 1.0, ...
    assert seg.blend_duration == pytest.approx(0.6)    # one cycle of the new gait
    # later boundaries are on the new gait's grid, after its blend: 1.0 + k 0.6 >= 1.6
    assert sched.next_boundary(1.2) == pytest.approx(1.6)
    assert sched.next_boundary(1.7) == pytest.approx(2.2)
    again = sched.request(gait.replace(step_length=0.25), 0.8)
    assert len(sched.segments) == 2 and sched.current is again and again.begin == seg.begin


def test_before_and_after_the_blend_each_gait_alone(robot, gait):
    sched = GaitSchedule(robot, gait, "paper", 0.0)
    seg = sched.request(gait.replace(**NEW), 0.73)
    before = np.linspace(0.0, seg.begin - 1e-6, 300)
    after = np.linspace(seg.begin + seg.blend_duration, seg.begin + 3.0, 300)
    old_alone = GaitSchedule(robot, gait, "paper", 0.0).state_at(before)
    new_alone = GaitSchedule(robot, seg.gait, "paper", seg.begin).state_at(after)
    for got, want in ((sched.state_at(before), old_alone), (sched.state_at(after), new_alone)):
        np.testing.assert_allclose(got.motion.x, want.motion.x, atol=1e-12)
        np.testing.assert_allclose(got.theta, want.theta, atol=1e-12)
        np.testing.assert_allclose(got.torque, want.torque, rtol=1e-12, atol=1e-9)


def test_the_blend_is_continuous_and_its_derivatives_are_true(robot, gait):
    sched = GaitSchedule(robot, gait, "paper", 0.0)
    seg = sched.request(gait.replace(**NEW), 0.73)
    dt = 1e-5
    t = np.arange(seg.begin - 0.05, seg.begin + seg.blend_duration + 0.05, dt)
    m = sched.state_at(t).motion
    for pos, vel, acc in ((m.x, m.x_dot, m.x_ddot), (m.z, m.z_dot, m.z_ddot)):
        # no jump: the largest step between samples 10 us apart is that of a speed < 5 m/s
        assert np.abs(np.diff(pos, axis=0)).max() < 5.0 * dt
        # the published velocity and acceleration are the derivatives of the position,
        # also where the blend's weight changes (the chain rule of the blend)
        inner = slice(2, -2)
        np.testing.assert_allclose(np.gradient(pos, dt, axis=0)[inner], vel[inner], atol=2e-4)
        # accelerations jump where Eq. 41 switches stance/swing: leave out the samples
        # beside a jump, where a central difference averages the two sides
        jump = np.abs(np.diff(acc, axis=0)).max(axis=1) >= 0.05
        ok = np.ones(len(acc), dtype=bool)
        ok[:-1] &= ~jump
        ok[1:] &= ~jump
        ok[[0, -1]] = False
        assert ok.mean() > 0.99
        np.testing.assert_allclose(np.gradient(vel, dt, axis=0)[ok], acc[ok], atol=2e-2)


def test_travel_over_segments_is_each_at_its_velocity(robot, gait):
    sched = GaitSchedule(robot, gait, "paper", 10.0)
    seg = sched.request(gait.replace(**NEW), 10.73)
    v0, v1 = 2 * gait.step_length / gait.gait_cycle, 2 * NEW["step_length"] / NEW["gait_cycle"]
    assert sched.travel(10.5) == pytest.approx(0.5 * v0)
    assert sched.travel(13.0) == pytest.approx((seg.begin - 10.0) * v0 + (13.0 - seg.begin) * v1)


@pytest.mark.parametrize("rate", [80.0, 500.0, 1000.0])
def test_a_step_across_a_switch_is_split_at_it(robot, gait, rate):
    """Each leg's stance share of sample steps: 1 or 0 inside a phase, the exact share for a
    step across a touchdown or lift-off, and over whole cycles exactly beta of the time, at any
    sample rate (the end-of-step flag gave whole steps to the phase they end in)."""
    sched = GaitSchedule(robot, gait.replace(duty_cycle=0.4), "trunk", 0.0)
    t = np.arange(0, int(rate * gait.gait_cycle * 6) + 1) / rate + 0.3 / rate
    share = sched.stance_fractions(t[:-1], t[1:])
    flags = sched.stance_flags(t[1:])
    inside = flags == sched.stance_flags(t[:-1])
    np.testing.assert_array_equal(share[inside], flags[inside].astype(float))
    assert np.all((share[~inside] > 0) & (share[~inside] < 1))
    dt = np.diff(t)[:, None]
    np.testing.assert_allclose((share * dt).sum(0), 0.4 * (t[-1] - t[0]), atol=2.0 / rate)
    one = sched.stance_fractions(0.19, 0.21)            # RF lifts off at 0.4 x 0.5 s = 0.2 s
    assert one[0, 0] == pytest.approx(0.5)


# -- a walk's start ramp from standing ----------------------------------------------------------
def test_a_start_ramp_steps_in_place_then_walks_the_gait(robot, gait):
    """``start_cycles``: at the start the feet step in place (the gait at the rule table's
    least stride); after that many cycles the walk is the gait alone; the stance flags never
    change, and the ramp is as continuous as a change's blend."""
    ramped = GaitSchedule(robot, gait, "paper", 2.0, start_cycles=2.0)
    seg = ramped.current
    assert seg.blend_duration == pytest.approx(2 * gait.gait_cycle)
    in_place = GaitSchedule(robot, gait.replace(step_length=0.01), "paper", 2.0)
    alone = GaitSchedule(robot, gait, "paper", 2.0)
    start = np.linspace(1.5, 2.0, 50)
    np.testing.assert_allclose(ramped.state_at(start).theta, in_place.state_at(start).theta,
                               atol=1e-12)
    after = np.linspace(2.0 + seg.blend_duration, 5.0, 300)
    np.testing.assert_allclose(ramped.state_at(after).theta, alone.state_at(after).theta,
                               atol=1e-12)
    t = np.linspace(1.5, 5.0, 3001)
    np.testing.assert_array_equal(ramped.stance_flags(t), alone.stance_flags(t))
    dt = 1e-5
    t = np.arange(2.0, 2.0 + seg.blend_duration, dt)
    m = ramped.state_at(t).motion
    assert np.abs(np.diff(m.x, axis=0)).max() < 5.0 * dt
    np.testing.assert_allclose(np.gradient(m.x, dt, axis=0)[2:-2], m.x_dot[2:-2], atol=2e-4)
    # half-way through, the stride is between the two
    mid = ramped.state_at(np.array([2.0 + gait.gait_cycle]) + 0.25 * gait.gait_cycle).motion.x
    lo = in_place.state_at(np.array([2.0 + 1.25 * gait.gait_cycle])).motion.x
    hi = alone.state_at(np.array([2.0 + 1.25 * gait.gait_cycle])).motion.x
    assert np.all((np.minimum(lo, hi) <= mid + 1e-12) & (mid <= np.maximum(lo, hi) + 1e-12))


def test_a_start_ramps_travel_is_the_blended_velocity_integrated(robot, gait):
    ramped = GaitSchedule(robot, gait, "paper", 0.0, start_cycles=1.5)
    v = ramped.velocity(ramped.current)
    v0 = ramped.velocity(ramped.current.standing())
    D = ramped.current.blend_duration
    t = np.linspace(0.0, 3.0, 300001)
    from scalf_energy_ros.monitor.schedule import smootherstep
    speed = v0 + (v - v0) * smootherstep(t / D)[0]
    x = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(t))])
    for when in (0.1, 0.4, D, 2.0, 3.0):
        assert ramped.travel(when) == pytest.approx(np.interp(when, t, x), rel=1e-7)
    assert ramped.travel(3.0) == pytest.approx(3.0 * v - 0.5 * D * (v - v0))
    assert GaitSchedule(robot, gait, "paper", 0.0).travel(3.0) == pytest.approx(3.0 * v)


@pytest.mark.parametrize("bad", [-0.5, 3.5, float("nan"), "2"])
def test_a_start_ramp_outside_the_table_is_refused_in_its_words(robot, gait, bad):
    from scalf_energy_ros.model.errors import InvalidParameterError
    from scalf_energy_ros.model.ranges import RANGES
    with pytest.raises(InvalidParameterError) as exc:
        GaitSchedule(robot, gait, "paper", 0.0, start_cycles=bad)
    assert RANGES["start_cycles"].why_not(bad) in str(exc.value)


def test_the_start_ramp_ends_before_the_steady_walk_begins():
    from scalf_energy_ros.analysis.steady import SETTLE_CYCLES
    from scalf_energy_ros.model.ranges import RANGES
    assert RANGES["start_cycles"].hi <= SETTLE_CYCLES
