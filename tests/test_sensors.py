"""The sensor path: simulated sensors -> Eq. 42-44 -> energy; the monitor's blocks equal batch."""
import numpy as np
import pytest

from scalf_energy_ros.model.prediction.energy import predict_energy
from scalf_energy_ros.model.sensing.sensors import (REJECT_NONFINITE, REJECT_RANGE, REJECT_TIME,
                                            SensorPathConfig, local_slope, process_batch,
                                            simulate_sensors)
from scalf_energy_ros.monitor.monitor import EnergyMonitorCore, MonitorConfig


def model_energy(robot, g, cycles, support="paper"):
    return cycles * float(predict_energy(robot, g, support).leg_energy.sum())


@pytest.mark.parametrize("beta", [0.5, 0.4])
def test_sensor_path_energy_at_1khz_within_half_percent(robot, gait, beta):
    g = gait.replace(duty_cycle=beta)
    t = np.arange(0, 4 * g.gait_cycle + 1e-9, 1e-3)
    length, force, _ = simulate_sensors(robot, g, t)
    result = process_batch(robot, t, length, force)
    assert result.check.valid.all()
    assert result.energy == pytest.approx(model_energy(robot, g, 4), rel=5e-3)


@pytest.mark.parametrize("beta", [0.5, 0.4])
def test_sensor_path_energy_at_80hz_within_one_and_a_half_percent(robot, gait, beta):
    g = gait.replace(duty_cycle=beta)
    t = np.arange(0, 5 * g.gait_cycle + 1e-9, 1 / 80)
    length, force, _ = simulate_sensors(robot, g, t)
    result = process_batch(robot, t, length, force)
    assert result.energy == pytest.approx(model_energy(robot, g, 5), rel=1.5e-2)


def test_sensor_path_recovers_model_angles_rates_torques(robot, gait):
    t = np.arange(0, 1.0, 1e-3)
    length, force, state = simulate_sensors(robot, gait, t)
    # each sample's own torque (Eq. 44) is the model's exactly
    own = process_batch(robot, t, length, force, SensorPathConfig(torque_half_window=0))
    np.testing.assert_allclose(own.estimate.torque, state.torque, atol=1e-8)
    r = process_batch(robot, t, length, force)
    np.testing.assert_allclose(r.estimate.theta, state.theta, atol=1e-10)
    # the line fit's torque (+-3 ms) follows it: exact where the torque is a line, and away
    # from the model's steps at the phase switches within a fraction of a per cent
    err = np.abs(r.estimate.torque - state.torque)
    assert np.median(err) < 1e-3 * np.abs(state.torque).max()
    inner = slice(5, -5)
    err = np.abs(r.estimate.theta_dot[inner] - state.theta_dot[inner])
    assert np.median(err) < 1e-3  # rad/s, away from the phase switches


def test_irregular_time_stamps(robot, gait):
    rng = np.random.default_rng(4)
    t = np.cumsum(rng.uniform(0.5e-3, 1.5e-3, 2000))
    length, force, _ = simulate_sensors(robot, gait, t)
    r = process_batch(robot, t, length, force)
    expected = model_energy(robot, gait, 1) * (t[-1] - t[0]) / gait.gait_cycle
    assert r.energy == pytest.approx(expected, rel=1e-2)


def test_local_slope_exact_on_lines_with_irregular_stamps():
    t = np.array([0.0, 0.001, 0.0035, 0.004, 0.006])
    y = 3.0 * t - 1.0
    np.testing.assert_allclose(local_slope(t, y, np.zeros(5, dtype=np.int64), 1), 3.0)
    np.testing.assert_allclose(local_slope(t, y, np.zeros(5, dtype=np.int64), 2), 3.0)


FITS = {"central": dict(derivative_half_window=1, torque_half_window=0),
        "3/2": dict(derivative_half_window=3, torque_half_window=2),
        # the defaults on stamps 1-3 ms apart: the half widths cut windows of every size
        "default": {}}


@pytest.mark.parametrize("fit", FITS)
def test_the_monitor_in_blocks_of_any_size_equals_batch(robot, gait, fit):
    """The live monitor, fed one sample at a time and taking its blocks at random sizes (as
    its timer and its block limit cut them), gives the batch form's rows and rejections."""
    rng = np.random.default_rng(9)
    t = np.cumsum(rng.uniform(1e-3, 3e-3, 600))
    t[300:] += 0.5  # a gap
    length, force, _ = simulate_sensors(robot, gait, t, noise_length=1e-5, noise_force=5.0,
                                        rng=rng)
    length[50, 0, 1] = np.nan       # rejected: non-finite
    length[60, 1, 0] = 0.5          # rejected: out of range
    t[70] = t[69]                   # rejected: duplicate stamp
    cfg = SensorPathConfig(max_gap=0.1, **FITS[fit])
    batch = process_batch(robot, t, length, force, cfg)
    core = EnergyMonitorCore(robot, MonitorConfig(sensor=cfg))
    cuts = set(np.cumsum(rng.integers(1, 40, 60)).tolist())
    for i in range(t.size):
        core.add_cylinder_state(t[i], robot.actuator_names, length[i].ravel(), force[i].ravel())
        if i in cuts:
            core.process()
    core.flush()
    assert core.samples_used == int(batch.check.valid.sum())
    assert core.rejections == {REJECT_NONFINITE: 1, REJECT_RANGE: 1, REJECT_TIME: 1}
    assert core.path.gaps == batch.gaps == 1
    np.testing.assert_allclose(core.acc.energy_actuator, batch.energy_steps.sum(0),
                               rtol=1e-12, atol=1e-12)
    assert core.acc.energy == pytest.approx(batch.energy, rel=1e-12)
    last = batch.estimate
    np.testing.assert_allclose(core.acc.last_row.theta_dot, last.theta_dot[-1], rtol=1e-12)
    np.testing.assert_allclose(core.acc.last_row.torque, last.torque[-1], rtol=1e-12)


def test_gap_is_not_integrated(robot, gait):
    t = np.arange(0, 1.0, 2e-3)
    length, force, _ = simulate_sensors(robot, gait, t)
    keep = (t < 0.3) | (t > 0.6)
    full = process_batch(robot, t, length, force)
    gapped = process_batch(robot, t[keep], length[keep], force[keep], SensorPathConfig(max_gap=0.05))
    assert gapped.gaps == 1
    first_after = np.flatnonzero(t > 0.6)[0]
    last_before = np.flatnonzero(t < 0.3)[-1]
    missing = full.energy_steps[last_before + 1:first_after + 1].sum()
    # equal up to the one-sided derivative windows at the two new segment ends
    assert gapped.energy == pytest.approx(full.energy - missing, rel=1e-2)
    # one stretched step over the gap would have added energy instead
    stretched = process_batch(robot, t[keep], length[keep], force[keep], SensorPathConfig(max_gap=1.0))
    assert stretched.energy > gapped.energy + 1.0


def test_backwards_time_rejected_not_integrated(robot, gait):
    t = np.arange(0, 0.2, 2e-3)
    length, force, _ = simulate_sensors(robot, gait, t)
    t2 = t.copy()
    t2[40] = t2[10]
    r = process_batch(robot, t2, length, force)
    assert not r.check.valid[40] and r.check.reason[40] == REJECT_TIME
    assert np.all(np.diff(r.estimate.t) > 0)


@pytest.mark.parametrize("fit, block", [("central", 333), ("3/2", 50), ("default", 77),
                                        ("default", 100_000)])
def test_block_path_equals_batch(robot, gait, fit, block):
    """The bag analyser's block form gives the rows of the batch form, whatever the blocks."""
    from scalf_energy_ros.model.sensing.sensors import BlockSensorPath
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(1e-3, 3e-3, 2000))
    t[1000:] += 0.5
    length, force, _ = simulate_sensors(robot, gait, t, noise_length=1e-5, rng=rng)
    length[100, 0, 0] = np.nan
    t[200] = t[199]
    cfg = SensorPathConfig(**FITS[fit])
    batch = process_batch(robot, t, length, force, cfg)
    path = BlockSensorPath(robot, cfg)
    out = [path.push(t[i:i + block], length[i:i + block], force[i:i + block])
           for i in range(0, t.size, block)] + [path.finish()]
    steps = np.concatenate([o.energy_steps for o in out])
    np.testing.assert_allclose(steps, batch.energy_steps, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(np.concatenate([o.estimate.theta_dot for o in out]),
                               batch.estimate.theta_dot, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(np.concatenate([o.estimate.torque for o in out]),
                               batch.estimate.torque, rtol=1e-12, atol=1e-9)
    split = sum(o.mechanical_steps.sum() + o.friction_steps.sum() for o in out)
    assert split == pytest.approx(batch.energy, rel=1e-12)
    assert path.gaps == batch.gaps == 1 and path.samples_rejected == 2
