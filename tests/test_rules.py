"""The one rule set of the sensor path (model/sensing/rules.py): float and array forms agree, time rules
do what docs/nodes.md says, and random hostile streams never give NaN, inf, a falling energy or
unbounded state."""
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from scalf_energy_ros.monitor.monitor import EnergyMonitorCore, MonitorConfig
from scalf_energy_ros.monitor.names import MAX_NAMES, NameMap, NameTally, SampleError
from scalf_energy_ros.model.sensing import rules as R
from scalf_energy_ros.model.sensing.rules import SampleRules, SensorPathConfig
from scalf_energy_ros.model.sensing.sensors import BlockSensorPath, process_batch, simulate_sensors
from scalf_energy_ros.model.prediction.energy import predict_energy


@pytest.fixture(scope="module")
def walk(robot, gait):
    t = np.arange(0.0, 2.0, 0.002)
    length, force, _ = simulate_sensors(robot, gait, t)
    return t, length, force


def clock(**kw):
    return SensorPathConfig(**kw)


def test_future_stamp_rejected_and_stream_goes_on():
    c = R.SensorClock(clock())
    assert c.accept(10.0, 10.0) == (None, False)
    # 2038-01-19: a bit flip in the seconds, or a sensor clock running ahead
    assert c.accept(2147483647.0, 10.002)[0] == R.REJECT_FUTURE
    assert c.accept(10.002, 10.004) == (None, False)        # the next good sample is used
    assert c.accept(10.6, 10.006)[0] == R.REJECT_FUTURE      # 0.594 s ahead > max_future 0.5
    assert c.accept(10.4, 10.008)[0] is None                 # 0.392 s ahead: allowed (a gap)


def test_clock_jump_back_rebases_after_n_samples():
    c = R.SensorClock(clock(clock_jump_samples=5))
    for i in range(10):
        assert c.accept(100.0 + 0.002 * i, 100.0 + 0.002 * i) == (None, False)
    # the sensor clock is stepped back by 50 s (time sync) and stays there
    got = [c.accept(50.0 + 0.002 * i, 100.02 + 0.002 * i) for i in range(8)]
    assert [g[0] for g in got[:4]] == [R.REJECT_TIME] * 4
    assert got[4] == (None, True)                            # 5th consistent one: new base
    assert got[5] == got[6] == got[7] == (None, False)
    assert c.jumps == 1 and c.last_jump.jump == pytest.approx(50.008 - 100.018)


def test_repeats_and_strays_do_not_rebase():
    c = R.SensorClock(clock(clock_jump_samples=3))
    c.accept(1.0)
    for _ in range(10):                                      # the same stamp again and again
        assert c.accept(1.0)[0] == R.REJECT_TIME
    assert c.jumps == 0 and c.last_t == 1.0
    assert c.accept(1.0 + 1e-6)[0] == R.REJECT_TOO_SOON       # closer than min_interval


def test_forward_jump_reported_when_receive_times_show_no_gap():
    c = R.SensorClock(clock())
    c.accept(0.0, 1000.0)
    assert c.accept(5.0, 1000.002) == (None, True)           # 5 s in the stamps, 2 ms received
    assert c.jumps == 1 and c.last_jump.jump == pytest.approx(5.0 - 0.002)
    c.accept(5.002, 1000.004)
    assert c.accept(6.0, 1001.0) == (None, True)             # a real dropout: both show it
    assert c.jumps == 1


stamps = st.lists(st.one_of(st.floats(-1e3, 1e3), st.sampled_from([math.nan, math.inf, 0.0]),
                            st.floats(0, 0.3).map(lambda d: -d)),   # steps, some backwards
                  min_size=1, max_size=80)


@settings(max_examples=150, deadline=None)
@given(steps=stamps, future=st.booleans())
def test_block_form_equals_the_rule(steps, future):
    """accept_block is accept() sample by sample, for any stamps (the shortcut included)."""
    steps = [0.002 if not math.isfinite(s) else s * 1e-3 for s in steps]
    t = 100.0 + np.cumsum(steps)
    r = t - 0.6 * (np.arange(t.size) % 7 == 3) if future else None
    a, b = R.SensorClock(clock(clock_jump_samples=3)), R.SensorClock(clock(clock_jump_samples=3))
    reason, new = a.accept_block(t, r)
    for i in range(t.size):
        why, seg = b.accept(float(t[i]), None if r is None else float(r[i]))
        assert (reason[i] or None) == why and bool(new[i]) == seg, i
    assert (a.last_t, a.jumps) == (b.last_t, b.jumps)


def test_value_rules(robot, walk):
    t, length, force = walk
    rules = SampleRules(robot)
    L, F, T = length[:60].copy(), force[:60].copy(), t[:60].copy()
    L[3, 0, 0], F[4, 1, 1], T[5] = math.nan, math.inf, math.nan
    L[6, 2, 1] = 0.9                                          # beyond the stroke
    F[7, 0, 0] = 1e308                                        # beyond the load cell's range
    F[8, 3, 0] = -6e4                                         # (50 kN: force_sensor_range)
    arr = rules.cylinder_reasons(T, L, F)
    assert arr[3] == arr[4] == arr[5] == R.REJECT_NONFINITE
    assert arr[6] == R.REJECT_RANGE and arr[7] == arr[8] == R.REJECT_FORCE
    assert sum(x == "" for x in arr) == 54


def test_joint_rule_bounds(robot):
    rules = SampleRules(robot)
    ok = [1.0] * 8, [100.0] * 8
    assert rules.joint_reason(1.0, *ok) is None
    assert rules.joint_reason(1.0, [16.0] + [0.0] * 7, [0.0] * 8) == R.REJECT_JOINT   # > 15 rad/s
    assert rules.joint_reason(1.0, [0.0] * 8, [1e308] * 8) == R.REJECT_JOINT
    assert rules.joint_reason(math.nan, *ok) == R.REJECT_NONFINITE


def test_huge_force_cannot_poison_the_energy(robot, gait, walk):
    """Issue: forces of 1e308 with in-range lengths made the energy overflow and then read 0."""
    t, length, force = walk
    force = force.copy()
    force[100:110] = 1e308
    core = EnergyMonitorCore(robot)
    for i in range(t.size):
        core.add_cylinder_state(t[i], robot.actuator_names, length[i].ravel(), force[i].ravel())
    core.flush()
    snap = core.snapshot()
    assert snap["samples_rejected"] == 10
    assert core.rejections == {R.REJECT_FORCE: 10}
    clean = process_batch(robot, np.delete(t, range(100, 110)),
                          np.delete(length, range(100, 110), 0), np.delete(force, range(100, 110), 0))
    assert snap["energy"] == pytest.approx(clean.energy, rel=1e-9)


def test_block_path_and_monitor_share_the_time_rule(robot, walk):
    """A stray future stamp and a clock that jumps back: the batch, the block path in blocks of
    77 and the monitor fed one sample at a time give the same accepted rows and energy
    (receive times known)."""
    t, length, force = walk
    t = t.copy()
    receive = t.copy()
    t[300] = 2.0e9                               # a bit flip: far in the future
    t[600:] -= 30.0                              # the sensor clock stepped back for good
    batch = process_batch(robot, t, length, force, SensorPathConfig(), receive)
    block = BlockSensorPath(robot)
    energies = [block.push(t[a:a + 77], length[a:a + 77], force[a:a + 77], receive[a:a + 77])
                .energy_steps.sum() for a in range(0, t.size, 77)]
    energies.append(block.finish().energy_steps.sum())
    core = EnergyMonitorCore(robot)
    for i in range(t.size):
        core.add_cylinder_state(t[i], robot.actuator_names, length[i].ravel(), force[i].ravel(),
                                receive[i])
    core.flush()
    assert batch.check.reason[300] == R.REJECT_FUTURE
    assert (batch.check.reason == R.REJECT_TIME).sum() == 9      # clock_jump_samples - 1
    assert block.rejections == core.rejections == {R.REJECT_FUTURE: 1, R.REJECT_TIME: 9}
    assert batch.gaps == block.gaps == core.path.gaps == 1
    assert sum(energies) == pytest.approx(batch.energy, rel=1e-12)
    assert core.acc.energy == pytest.approx(batch.energy, rel=1e-12)
    assert core.path.clock.jumps == block.clock.jumps == 1


# -- names ---------------------------------------------------------------------------------------

def test_duplicate_check_is_linear_and_names_capped(robot):
    names = NameMap(robot.actuator_names, 4)
    with pytest.raises(SampleError, match="too many names"):
        names.order([f"n{i}" for i in range(MAX_NAMES + 1)])
    dup = list(robot.actuator_names) + ["x"] * 40 + [robot.actuator_names[0]]
    with pytest.raises(SampleError, match=f"duplicate actuator name: {robot.actuator_names[0]}, x"):
        names.order(dup)


def test_unknown_names_bounded():
    tally = NameTally(limit=4)
    tally.update(["a" * 10_000, "b", "c\x00d", "e", "f", "g"])
    assert len(tally) == 4 and tally.not_remembered == 2
    assert len(tally.describe()) < 200 and "\\x00" in tally.describe()


# -- the fuzz test ---------------------------------------------------------------------------------

nasty = st.one_of(st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 0.9, 0.0,
                                   -3e4, 3e4, 5e-324]),
                  st.floats(allow_nan=True, allow_infinity=True))
planted = st.tuples(st.booleans(), st.integers(0, 7), nasty)   # (in force?, index, value)
sample = st.tuples(                               # mostly good samples, as on a real bus
    st.sampled_from(["next"] * 6 + ["repeat", "back", "future", "jump", "tiny"]),
    st.sampled_from(["ok"] * 4 + ["shuffle", "dup", "unknown", "missing", "many"]),
    st.one_of(st.just([]), st.lists(planted, min_size=1, max_size=2)),
)


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.large_base_example,
                                 HealthCheck.data_too_large])
@given(st.lists(sample, min_size=150, max_size=400), st.integers(0, 2 ** 32 - 1))
@pytest.mark.slow
def test_fuzz_monitor_never_nan_inf_or_falling(robot, walk, events, seed):
    """Random streams with NaN/inf/huge values, stamps that repeat, jump or run ahead, names
    shuffled, duplicated, unknown or too many: the energy is finite and never falls, every
    sample is either used or counted, and the monitor's state stays bounded."""
    t0, length, force = walk
    rng = np.random.default_rng(seed)
    core = EnergyMonitorCore(robot, MonitorConfig(sensor=SensorPathConfig(clock_jump_samples=4)))
    names = list(robot.actuator_names)
    now, last_energy, offered = 1000.0, 0.0, 0
    for i, (when, naming, plant) in enumerate(events):
        j = i % t0.size
        L, F = length[j].ravel().tolist(), force[j].ravel().tolist()
        for in_force, k, v in plant:
            (F if in_force else L)[k] = v
        now += 0.002
        stamp = {"next": now, "repeat": now - 0.002, "back": now - rng.uniform(0, 100),
                 "future": now + rng.uniform(0.6, 1e9), "jump": now + rng.uniform(0.2, 0.45),
                 "tiny": now - 0.002 + 1e-7}[when]
        n = list(names)
        if naming == "shuffle":
            order = rng.permutation(8)
            n, L, F = [n[k] for k in order], [L[k] for k in order], [F[k] for k in order]
        elif naming == "dup":
            n[3] = n[0]
        elif naming == "unknown":
            n, L, F = n + [f"x{rng.integers(1e9)}"], L + [1.0], F + [1.0]
        elif naming == "missing":
            n, L, F = n[:-1], L[:-1], F[:-1]
        elif naming == "many":
            n = n + [f"y{k}" for k in range(MAX_NAMES)]
            L, F = L + [0.3] * MAX_NAMES, F + [0.0] * MAX_NAMES
        core.add_cylinder_state(stamp, n, L, F, now)
        offered += 1
        snap = core.snapshot()
        raw = core.acc.energy_actuator                 # the accumulator itself, not cleaned
        assert np.isfinite(raw).all() and math.isfinite(core.acc.stance_energy + core.acc.swing_energy)
        assert all(math.isfinite(v) for v in _floats(snap)), snap
        assert snap["energy"] == pytest.approx(float(raw.sum()), rel=1e-12, abs=1e-12)
        assert snap["energy"] >= last_energy
        last_energy = snap["energy"]
        assert snap["samples_used"] + snap["samples_rejected"] == offered
        assert core.buffered <= 2 * core.path.k + 2
        assert len(core.unknown_names) <= 32
        assert core.intake.names.cached_layouts <= 64
    core.flush()
    assert np.isfinite(core.acc.energy_actuator).all() and core.acc.energy >= last_energy


def _floats(snap):
    for v in snap.values():
        if isinstance(v, float):
            yield v
        elif isinstance(v, list):
            yield from (x for x in v if isinstance(x, float))


def test_no_samples_is_no_reasons(robot):
    """An empty block (a window that ends before a block's first sample) has no reasons."""
    rules = SampleRules(robot, SensorPathConfig())
    empty = np.empty((0,) + robot.actuator_shape)
    out = rules.cylinder_reasons(np.empty(0), empty, empty)
    assert out.shape == (0,)


def test_a_swing_exactly_at_its_limit_is_allowed(robot, gait):
    """beta 0.8 at T 0.5 s swings (1 - 0.8) 0.5 = 0.09999999999999998 s in floating point: it is
    at the 0.1 s limit, not below it (it was refused with 'a swing of 0.1000 s, shorter than
    0.1000 s'); a swing really below the limit still is not."""
    from scalf_energy_ros.model.prediction.feasibility import check_feasible
    from scalf_energy_ros.model.equations.limits import swing_time_ok
    at = gait.replace(duty_cycle=0.8)
    assert (1 - 0.8) * 0.5 < 0.1 and swing_time_ok(robot, at)
    check_feasible(robot, at, "paper")
    assert not swing_time_ok(robot, gait.replace(duty_cycle=0.8001))


def test_an_infeasible_gait_set_is_integrated_once(robot, gait, monkeypatch):
    """The force limit is judged on the integration's own peaks: a set whose last gait needs
    more than the supply gives is integrated once, gait by gait, and raises with that gait; a
    kinematic limit raises before anything is integrated."""
    import dataclasses

    import scalf_energy_ros.model.prediction.energy as energy
    from scalf_energy_ros.model.errors import GaitLimitError, UnreachableError
    from scalf_energy_ros.model.prediction.feasibility import check_feasible
    integrated = []
    real = energy._integrate

    def counting(robot, gait, *args, **kwargs):
        integrated.append(np.size(gait.step_length))
        return real(robot, gait, *args, **kwargs)
    monkeypatch.setattr(energy, "_integrate", counting)
    weak = dataclasses.replace(robot, hydraulics=dataclasses.replace(robot.hydraulics,
                                                                     supply_pressure=6e6))
    steps = np.array([0.10, 0.12, 0.14, 0.16, 0.30])
    ok = predict_energy(weak, gait.replace(step_length=steps), check=False)
    assert ok.extras["feasible"].tolist() == [True, True, True, True, False]
    integrated.clear()
    with pytest.raises(GaitLimitError, match=r"S=0\.3 m.*beyond the"):
        check_feasible(weak, gait.replace(step_length=steps))
    assert sum(integrated) == steps.size
    integrated.clear()
    with pytest.raises(UnreachableError):
        check_feasible(robot, gait.replace(standing_height=np.array([0.6, 0.9])))
    assert integrated == []
