"""Eq. 38-41: Table 3 boundary conditions, continuity at both phase switches, height H."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from scalf_energy_ros.model.description.params import Gait
from scalf_energy_ros.model.equations.trajectory import body_velocity, foot_motion, leg_phases


def gaits():
    return st.builds(Gait, st.floats(0.1, 0.5), st.floats(0.3, 1.2), st.floats(0.0, 0.2),
                     st.floats(0.5, 0.7), st.floats(0.15, 0.85))


@settings(max_examples=100, deadline=None)
@given(g=gaits())
def test_table3_boundary_conditions(g):
    s, period, beta = g.step_length, g.gait_cycle, g.duty_cycle
    start = foot_motion(g, 0.0)
    end = foot_motion(g, beta)
    assert float(start.x) == pytest.approx(s / 2)
    assert float(end.x) == pytest.approx(-s / 2)
    for m in (start, end):
        assert float(m.z) == pytest.approx(-g.standing_height)
        assert float(m.x_dot) == pytest.approx(-s / (beta * period))
        assert float(m.z_dot) == pytest.approx(0.0)


@settings(max_examples=100, deadline=None)
@given(g=gaits())
def test_position_and_velocity_continuous_at_both_switches(g):
    eps = 1e-9
    for switch in (g.duty_cycle, 1.0):
        a = foot_motion(g, switch - eps)
        b = foot_motion(g, switch + eps)
        for f in ("x", "z"):
            assert float(getattr(b, f)) == pytest.approx(float(getattr(a, f)), abs=1e-6)
        # velocities: the swing cubic leaves and meets the stance slope (Eq. 41)
        assert float(b.x_dot) == pytest.approx(float(a.x_dot), rel=1e-5, abs=1e-5)
        assert float(b.z_dot) == pytest.approx(float(a.z_dot), abs=1e-5)


def test_velocity_is_derivative_of_position(gait):
    g = gait.replace(duty_cycle=0.35)
    phase = np.linspace(0.01, 0.99, 400)
    phase = phase[np.abs(phase - g.duty_cycle) > 0.01]
    h = 1e-6
    m, plus, minus = (foot_motion(g, p) for p in (phase, phase + h, phase - h))
    dt = 2 * h * g.gait_cycle
    np.testing.assert_allclose(m.x_dot, (plus.x - minus.x) / dt, atol=1e-5)
    np.testing.assert_allclose(m.z_dot, (plus.z - minus.z) / dt, atol=1e-5)
    np.testing.assert_allclose(m.x_ddot, (plus.x_dot - minus.x_dot) / dt, atol=1e-3)
    np.testing.assert_allclose(m.z_ddot, (plus.z_dot - minus.z_dot) / dt, atol=1e-3)


def test_height_h_at_mid_swing(gait):
    for beta in (0.2, 0.5, 0.7):
        g = gait.replace(duty_cycle=beta)
        m = foot_motion(g, 0.5 * (1 + beta))
        assert float(m.z) == pytest.approx(-g.standing_height + g.step_height)
        assert float(m.z_dot) == pytest.approx(0.0, abs=1e-12)


def test_velocity_eq38_and_trot_phasing(gait, robot):
    assert float(body_velocity(gait)) == pytest.approx(1.0)
    phases = leg_phases(robot.phase_offsets, np.array([0.0, 0.25]))
    np.testing.assert_allclose(phases[0], [0.0, 0.5, 0.5, 0.0])  # rf, lf, rh, lh
    np.testing.assert_allclose(phases[1], [0.25, 0.75, 0.75, 0.25])


def test_vectorised_over_gaits(gait):
    g = gait.replace(step_length=np.array([[0.2], [0.3]]))
    m = foot_motion(g, np.linspace(0, 1, 5, endpoint=False))
    assert m.x.shape == (2, 5)
    single = foot_motion(gait.replace(step_length=0.3), np.linspace(0, 1, 5, endpoint=False))
    np.testing.assert_allclose(m.x[1], single.x)
