"""The energy monitor's bookkeeping (monitor.monitor) against the model, and every bad input."""
import math

import numpy as np
import pytest

from scalf_energy_ros.monitor.monitor import EnergyMonitorCore, MonitorConfig
from scalf_energy_ros.monitor.schedule import GaitSegment
from scalf_energy_ros.model.prediction.energy import predict_energy
from scalf_energy_ros.model.sensing.sensors import SensorPathConfig, simulate_sensors


def feed(core, robot, t, length, force, names=None):
    names = list(names or robot.actuator_names)
    reasons = []
    for i in range(len(t)):
        reasons.append(core.add_cylinder_state(t[i], names, length[i].ravel(), force[i].ravel()))
    return reasons


@pytest.fixture
def stream(robot, gait):
    t = np.arange(0.0107, 5.0, 0.002)
    length, force, _ = simulate_sensors(robot, gait, t)
    return t, length, force


def make_core(robot, gait, support="paper", **cfg):
    core = EnergyMonitorCore(robot, MonitorConfig(sensor=SensorPathConfig(**cfg)))
    core.set_gait(GaitSegment(gait, support, 0.0, 0.0))
    return core


def assert_no_nan(snap):
    for key, value in snap.items():
        if isinstance(value, float):
            assert math.isfinite(value), key
        elif isinstance(value, list) and value and isinstance(value[0], float):
            assert all(math.isfinite(v) for v in value), key


def test_energy_cost_and_cycles_match_the_model(robot, gait, stream):
    # the central difference and each sample's own torque: the model's torque and velocity step
    # at the phase switches, and a wider line fit spreads a step across the stance/swing
    # boundary (the defaults' cycle total is the next test's)
    core = make_core(robot, gait, derivative_half_window=1, torque_half_window=0)
    assert all(r is None for r in feed(core, robot, *stream))
    snap = core.snapshot()
    pred = predict_energy(robot, gait)
    per_cycle = float(pred.leg_energy.sum())
    assert snap["cycle_total_energy"] == pytest.approx(per_cycle, rel=5e-3)
    # the paper's distance per cycle: 2S (Eq. 38, the `paper` support model)
    assert snap["energy_cost"] == pytest.approx(per_cycle / (2 * gait.step_length), rel=5e-3)
    assert snap["predicted_energy_cost"] == pytest.approx(float(pred.energy_cost))
    # [0, 0.5) began before monitoring, [4.5, 5) is not finished: 8 whole cycles
    assert snap["cycles_completed"] == 8 and snap["distance_source"] == "gait_velocity"
    # stance/swing split of the last cycle against the model's per-leg split
    assert snap["cycle_stance_energy"] == pytest.approx(float(pred.leg_stance_energy.sum()), rel=1e-2)
    assert snap["cycle_swing_energy"] == pytest.approx(float(pred.leg_swing_energy.sum()), rel=2e-2)
    assert_no_nan(snap)


def test_the_default_line_fits_keep_the_models_cycle_energy(robot, gait, stream):
    """The defaults (+-2 samples for the derivative, +-1 for the torque at this 500 Hz) on the
    model's stepped phase switches: the cycle's energy within 1 %."""
    core = make_core(robot, gait)
    feed(core, robot, *stream)
    per_cycle = float(predict_energy(robot, gait).leg_energy.sum())
    assert core.snapshot()["cycle_total_energy"] == pytest.approx(per_cycle, rel=1e-2)


def test_odometry_distance(robot, gait, stream):
    core = make_core(robot, gait)
    t = stream[0]
    for tt in np.arange(0.0, 5.1, 0.02):
        core.add_odometry(tt, 0.9 * tt)        # the body really moves at 0.9 m/s
    feed(core, robot, *stream)
    snap = core.snapshot()
    assert snap["distance_source"] == "odometry"
    # up to the last row emitted: k samples before the last (its derivative waits for them)
    k = core.config.sensor.derivative_half_window
    assert snap["distance"] == pytest.approx(0.9 * (t[-1 - k] - t[0]), rel=1e-3)
    per_cycle = core.acc.whole_cycles(1)[0].total_energy
    assert snap["energy_cost"] == pytest.approx(per_cycle / 0.45, rel=1e-6)


def test_reordered_names_give_the_same_numbers(robot, gait, stream):
    a = make_core(robot, gait)
    feed(a, robot, *stream)
    b = make_core(robot, gait)
    names = list(robot.actuator_names)
    perm = np.random.default_rng(0).permutation(len(names))
    t, length, force = stream
    for i in range(len(t)):
        b.add_cylinder_state(t[i], [names[j] for j in perm], length[i].ravel()[perm],
                             force[i].ravel()[perm])
    assert b.snapshot()["energy"] == pytest.approx(a.snapshot()["energy"], rel=1e-12)


def test_unknown_extra_names_are_ignored_and_reported(robot, gait, stream):
    core = make_core(robot, gait)
    t, length, force = stream
    names = list(robot.actuator_names) + ["tail_cylinder"]
    for i in range(50):
        assert core.add_cylinder_state(t[i], names, list(length[i].ravel()) + [0.3],
                                       list(force[i].ravel()) + [1.0]) is None
    assert core.unknown_names.sorted() == ["tail_cylinder"]


@pytest.mark.parametrize("corrupt, reason", [
    (lambda n, l, f: (n, l[:-1], f), "arrays of different sizes"),
    (lambda n, l, f: (n[:-1], l[:-1], f[:-1]), "missing actuator"),
    (lambda n, l, f: (n[:-1] + [n[0]], l, f), "duplicate actuator name"),
    (lambda n, l, f: (n, [math.nan] + l[1:], f), "non-finite value"),
    (lambda n, l, f: (n, l, [math.inf] + f[1:]), "non-finite value"),
    (lambda n, l, f: (n, [0.5] + l[1:], f), "cylinder length out of range"),
    (lambda n, l, f: (n, [0.1] + l[1:], f), "cylinder length out of range"),
])
def test_bad_samples_rejected_counted_never_nan(robot, gait, stream, corrupt, reason):
    core = make_core(robot, gait)
    t, length, force = stream
    names = list(robot.actuator_names)
    good = feed(core, robot, t[:400], length[:400], force[:400])
    energy_before = core.snapshot()["energy"]
    n, l, f = corrupt(names, list(length[400].ravel()), list(force[400].ravel()))
    # names are judged as the sample comes; values and time with its block
    by_name = reason in ("arrays of different sizes", "missing actuator", "duplicate actuator name")
    assert core.add_cylinder_state(t[400], n, l, f) == (reason if by_name else None)
    core.process()
    assert core.rejections == {reason: 1}
    feed(core, robot, t[401:], length[401:], force[401:])
    snap = core.snapshot()
    assert snap["samples_rejected"] == 1 and core.rejections == {reason: 1}
    assert snap["samples_used"] == len(t) - 1
    assert snap["energy"] > energy_before and all(g is None for g in good)
    assert_no_nan(snap)


def test_duplicate_and_backward_stamps(robot, gait, stream):
    core = make_core(robot, gait)
    t, length, force = stream
    t = t.copy()
    t[100] = t[99]           # duplicate
    t[200] = t[150]          # backwards
    assert all(r is None for r in feed(core, robot, t, length, force))   # names all fit
    assert core.snapshot()["samples_rejected"] == 2
    assert core.rejections == {"time stamp not increasing": 2}


def test_gap_bridged_not_stretched(robot, gait, stream):
    t, length, force = stream
    keep = (t < 2.0) | (t > 2.6)
    full = make_core(robot, gait)
    feed(full, robot, t, length, force)
    core = make_core(robot, gait, max_gap=0.1)
    feed(core, robot, t[keep], length[keep], force[keep])
    snap = core.snapshot()
    assert snap["gaps"] == 1
    full_energy = full.snapshot()["energy"]
    missing = 0.6 / 5.0 * full_energy
    assert snap["energy"] == pytest.approx(full_energy - missing, rel=0.03)
    # the cycles touched by the gap are not whole; the others are
    assert snap["cycles_completed"] < full.snapshot()["cycles_completed"]
    assert snap["energy_cost"] == pytest.approx(full.snapshot()["energy_cost"], rel=5e-3)
    assert snap["mean_power"] == pytest.approx(full.snapshot()["mean_power"], rel=1e-2)
    assert_no_nan(snap)


def test_burst_of_samples(robot, gait):
    """A burst at 20 kHz (a driver flushing its buffer) is integrated on its stamps."""
    t = np.unique(np.round(np.concatenate([np.arange(0.0, 1.0, 0.002),
                                           np.arange(1.0, 1.05, 5e-5),
                                           np.arange(1.05, 2.0, 0.002)]), 9))
    length, force, _ = simulate_sensors(robot, gait, t)
    core = make_core(robot, gait)
    assert all(r is None for r in feed(core, robot, t, length, force))
    assert core.snapshot()["mean_power"] == pytest.approx(
        float(predict_energy(robot, gait).leg_energy.sum()) / 0.5, rel=0.02)


def test_no_gait_known_yet(robot, stream):
    core = EnergyMonitorCore(robot)
    feed(core, robot, *stream)
    snap = core.snapshot()
    assert snap["energy"] > 0 and snap["predicted_energy_cost"] == 0.0
    assert snap["energy_cost"] == 0.0 and snap["energy_cost_ratio"] == 0.0
    assert_no_nan(snap)


def test_empty_snapshot_has_no_nan(robot):
    snap = EnergyMonitorCore(robot).snapshot()
    assert snap["samples_used"] == 0
    assert_no_nan(snap)


def test_joint_state_path(robot, gait):
    t = np.arange(0.0, 2.0, 0.002)
    _, _, state = simulate_sensors(robot, gait, t)
    core = make_core(robot, gait)
    names = list(robot.joint_names_full)
    for i in range(len(t)):
        core.add_joint_state(t[i], names, state.theta_dot[i].ravel(), state.torque[i].ravel())
    assert core.add_joint_state(t[-1], names, [0.0] * len(names), [0.0] * len(names)) == "time stamp not increasing"
    assert core.add_joint_state(t[-1] + 1, names, [math.nan] * len(names), [0.0] * len(names)) == "non-finite value"
    mech = float(predict_energy(robot, gait).joint_mechanical_energy.sum())
    assert core.snapshot()["energy"] == pytest.approx(mech * (t[-1] - t[0]) / 0.5, rel=1e-2)


def test_blocks_equal_rows(robot, gait, stream):
    """The accountant gives the same numbers for rows fed one by one or in blocks."""
    from scalf_energy_ros.monitor.monitor import EnergyAccumulator
    from scalf_energy_ros.model.sensing.sensors import process_batch
    t, length, force = stream
    keep = (t < 2.0) | (t > 2.3)
    batch = process_batch(robot, t[keep], length[keep], force[keep])
    est = batch.estimate
    accs = []
    for block in (1, 7, 10_000):
        acc = EnergyAccumulator(robot)
        acc.set_gait(GaitSegment(gait, "paper", 0.0, 0.0))
        for i in range(0, est.t.size, block):
            acc.add_rows(est.t[i:i + block], est.segment[i:i + block],
                         batch.energy_steps[i:i + block])
        accs.append(acc)
    for acc in accs[1:]:
        assert acc.energy == pytest.approx(accs[0].energy, rel=1e-12)
        assert acc.cycles_completed == accs[0].cycles_completed
        assert acc.energy_cost_recent() == pytest.approx(accs[0].energy_cost_recent(), rel=1e-12)
        assert acc.stance_energy == pytest.approx(accs[0].stance_energy, rel=1e-12)
        assert acc.distance()[0] == pytest.approx(accs[0].distance()[0], rel=1e-12)
        assert acc.integrated_time == pytest.approx(accs[0].integrated_time, rel=1e-12)


def _odometry_walk(t):
    """A body that does not walk at the gait's velocity: x = 0.9 t + 0.05 sin(3 t)."""
    return 0.9 * t + 0.05 * np.sin(3.0 * t)


@pytest.mark.parametrize("lag", [0.0, 0.004, 0.013, 0.3])
def test_cycle_distance_does_not_depend_on_when_odometry_arrives(robot, gait, stream, lag):
    """Odometry at 100 Hz delivered ``lag`` s after the cylinder samples of its moment (on the
    bus the two of one tick reach the monitor in either order): every whole cycle's distance
    is the odometry at its boundaries, the same for every lag (before, a cycle that closed
    before its odometry arrived extrapolated or took the gait's nominal 2S)."""
    t, length, force = stream
    odom_t = np.arange(0.0, 5.01, 0.01)
    results = []
    for order in ("odometry first", "samples first"):
        core = make_core(robot, gait)
        names = list(robot.actuator_names)
        j = 0
        for i in range(t.size):
            # odometry of time s is delivered once the samples reach s + lag
            while j < odom_t.size and odom_t[j] + lag <= t[i] + (1e-9 if order ==
                                                                  "odometry first" else -1e-9):
                core.add_odometry(odom_t[j], _odometry_walk(odom_t[j]))
                j += 1
            core.add_cylinder_state(t[i], names, length[i].ravel(), force[i].ravel())
            if i % 10 == 0:
                core.snapshot()                   # the node publishes at 50 Hz
        core.flush()
        cycles = core.acc.whole_cycles(100)
        assert len(cycles) == 8 and core.acc.cycles_without_odometry == 0
        for c in cycles:
            assert c.distance_source == "odometry"
            x = _odometry_walk(odom_t)           # the odometry interpolated at the boundaries
            assert c.distance == pytest.approx(np.interp(c.end, odom_t, x)
                                               - np.interp(c.start, odom_t, x), rel=1e-12)
        results.append([c.distance for c in cycles])
    assert results[0] == results[1]


def test_a_cycle_waits_a_bounded_time_then_says_it_had_no_odometry(robot, gait, stream):
    """Odometry stops at 2.2 s: the cycles after it wait odometry_wait (1 s of samples), then
    take the gait's velocity and are counted, never silently."""
    t, length, force = stream
    core = make_core(robot, gait)
    for s in np.arange(0.0, 2.21, 0.01):
        core.add_odometry(s, _odometry_walk(s))
    names = list(robot.actuator_names)
    completed = []
    for i in range(t.size):
        core.add_cylinder_state(t[i], names, length[i].ravel(), force[i].ravel())
        if i % 50 == 0:
            completed.append((t[i], core.snapshot()["cycles_completed"]))
    # the cycle [2.0, 2.5) (its end after the odometry) is not counted before 3.5 s of samples
    assert all(n <= 3 for s, n in completed if s < 3.5 - 1e-3)
    core.flush()
    snap = core.snapshot()
    cycles = core.acc.whole_cycles(100)
    assert [c.distance_source for c in cycles[:3]] == ["odometry"] * 3
    assert all(c.distance_source == "gait_velocity" for c in cycles[3:])
    assert snap["cycles_without_odometry"] == len(cycles) - 3 > 0


def test_a_cylinder_the_bus_does_not_give_is_named_never_counted_as_zero(robot, gait):
    """The paper's planar leg on the bus of a 3-DoF description: every sample lacks the four
    rolling hips' cylinders. Each is rejected whole, the cylinders are named, no energy."""
    planar = robot.planar()
    t = np.arange(0.0, 1.0, 0.002)
    length, force, _ = simulate_sensors(planar, gait, t)
    core = make_core(robot, gait)
    names = list(planar.actuator_names)
    for i in range(len(t)):
        assert core.add_cylinder_state(t[i], names, length[i].ravel(), force[i].ravel()) \
            == "missing actuator"
    roll = sorted(n for n in robot.actuator_names if n not in names)
    assert len(roll) == 4 and core.silent_names.sorted() == roll
    snap = core.snapshot()
    assert snap["samples_used"] == 0 and snap["samples_rejected"] == len(t)
    assert snap["energy"] == 0.0


def test_every_cylinder_has_its_energy_and_its_supply_side(robot, gait, stream):
    """Per actuator (the twelve of SCalf's description): energy since start, the pump's power
    and energy, the valve's throttling and leakage; they sum to the robot's and legs' figures."""
    core = make_core(robot, gait)
    feed(core, robot, *stream)
    snap = core.snapshot()
    n = len(robot.actuator_names)
    assert n == 12 and snap["actuator_name"] == list(robot.actuator_names)
    for key in ("actuator_energy", "actuator_supply_energy", "actuator_supply_power",
                "actuator_valve_loss_power", "actuator_leakage_power", "actuator_supply_flow"):
        assert len(snap[key]) == n, key
    per_leg = np.reshape(snap["actuator_energy"], robot.actuator_shape).sum(-1)
    assert per_leg == pytest.approx(snap["leg_energy"], rel=1e-12)
    assert sum(snap["actuator_energy"]) == pytest.approx(snap["energy"], rel=1e-12)
    assert sum(snap["actuator_leakage_power"]) == pytest.approx(snap["leakage_power"], rel=1e-12)
    assert sum(snap["actuator_valve_loss_power"]) == pytest.approx(snap["valve_loss_power"],
                                                                   rel=1e-12)
    h = robot.hydraulics
    assert snap["actuator_leakage_power"][0] == pytest.approx(h.supply_pressure * h.leakage_flow[0])
    # the oil each valve draws: p_s Q is its supply power; a still cylinder draws its leakage
    flow = np.asarray(snap["actuator_supply_flow"])
    np.testing.assert_allclose(flow * h.supply_pressure, snap["actuator_supply_power"], rtol=1e-12)
    assert np.all(flow >= np.tile(h.leakage_flow, len(robot.leg_names)) * (1 - 1e-12))
