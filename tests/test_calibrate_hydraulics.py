"""``scalf-energy calibrate`` with ``scalf/hydraulic_state``: the seals' friction (Eq. 35) and the
valves' leakage, from the chambers' pressures and the supply's flow.

The twin's cylinders have the seals of its config (``seals=True``, physics/twin.py), and its
transducers read
the pressures the servo loop's hydraulic force makes; the changed twin's seals take 1.5 times the
config's friction and its valves leak 3 times as much. Calibrated from the installed config, the
fit must find the twin's values, and the calibrated model must predict a gait it never saw.
"""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from scalf_energy_ros.cli.main import main
from scalf_energy_ros.model.description.config import (gait_from_params, load_params,
                                                         robot_from_params)
from scalf_energy_ros.model.identification.seals import (FrictionSums, seal_friction,
                                                         solve_direction, solve_leakage)
from scalf_energy_ros.model.supply.chain import supply_chain
from scalf_energy_ros.physics.measure import measure_gait
from scalf_energy_ros.physics.params import physics_from_params
from scalf_energy_ros.physics.recording import write_run_bag

START = 1.8e9
SCALE, LEAK = 1.5, 3.0


def test_seal_friction_is_what_the_chain_puts_between_the_chambers_and_the_rod(robot):
    """f_f = p_A A_A - p_B A_B + f: the sign convention of docs/hydraulics.md, step 1."""
    rng = np.random.default_rng(4)
    shape = (200,) + robot.actuator_shape
    v = rng.uniform(-0.5, 0.5, shape)
    f = rng.uniform(-8000, 8000, shape)
    ff = robot.friction.force_of_velocity(v)
    chain = supply_chain(robot.hydraulics, v, f, ff)
    np.testing.assert_allclose(seal_friction(robot.hydraulics, chain.pressure_a,
                                             chain.pressure_b, f), ff, atol=1e-6)


def test_the_friction_fit_recovers_eq35_from_noisy_forces(robot):
    true = dataclasses.replace(robot.friction, viscous_extend=300.0, coulomb_extend=70.0,
                               viscous_retract=250.0, coulomb_retract=65.0)
    rng = np.random.default_rng(7)
    v = rng.uniform(-0.6, 0.6, 40_000)
    y = true.force_of_velocity(v) + rng.normal(0.0, 80.0, v.size)
    v[::97] = np.nan                                   # no derivative: left out
    sums = FrictionSums(robot.friction)                # the start's static term, held
    for block in np.array_split(np.arange(v.size), 7):  # streamed in blocks: the same sums
        sums.add(v[block], y[block])
    ext, ret = solve_direction(sums, 0), solve_direction(sums, 1)
    for fit, b, c in ((ext, 300.0, 70.0), (ret, 250.0, 65.0)):
        assert abs(fit.viscous - b) < 4 * fit.standard_errors[0] < 0.1 * b
        assert abs(fit.coulomb - c) < 4 * fit.standard_errors[1] < 0.1 * c
        assert fit.rms_n == pytest.approx(80.0, rel=0.05)
    assert sums.slow > 0
    none = FrictionSums(robot.friction)
    none.add(np.full(50, 0.1), np.full(50, 90.0))
    assert solve_direction(none, 0) is None            # too few samples: no fit


def test_the_leakage_fit_and_its_error():
    rng = np.random.default_rng(2)
    config = np.full(5000, 6e-5)
    excess = 1.8e-4 + rng.normal(0, 2e-5, 5000)
    lk = solve_leakage(excess, config)
    assert lk.factor == pytest.approx(3.0, abs=3 * lk.standard_error)
    assert 0 < lk.standard_error < 0.02
    assert solve_leakage(excess[:50], config[:50]) is None


@pytest.fixture(scope="module")
def changed(tmp_path_factory):
    """Two training walks and one held-out walk of the changed twin, and its robot."""
    params = load_params()
    robot, gait = robot_from_params(params), gait_from_params(params)
    physics = physics_from_params(params)
    f = robot.friction
    twin = dataclasses.replace(
        robot, friction=dataclasses.replace(
            f, viscous_extend=SCALE * f.viscous_extend, coulomb_extend=SCALE * f.coulomb_extend,
            viscous_retract=SCALE * f.viscous_retract,
            coulomb_retract=SCALE * f.coulomb_retract),
        hydraulics=dataclasses.replace(robot.hydraulics, leakage_flow=tuple(
            LEAK * q for q in robot.hydraulics.leakage_flow)))
    root = tmp_path_factory.mktemp("seals")
    walks = {}
    for name, (v, beta, period) in {"a": (0.6, 0.5, 0.6), "b": (1.0, 0.45, 0.6),
                                    "held": (0.8, 0.6, 0.7)}.items():
        g = gait.replace(step_length=v * beta * period, duty_cycle=beta, gait_cycle=period)
        run, summary = measure_gait(twin, physics, g, "trunk", 6.0, root / name, start=START,
                                    length_noise=1e-5, force_noise=20.0, seed=6,
                                    pressure_noise=5e4, seals=True)
        walks[name] = (g, run, summary)
    return robot, twin, walks, root


def _calibrate(capsys, *args):
    code = main(["calibrate", *map(str, args)])
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def test_a_supply_pressure_no_transducer_reads_is_no_reading(robot, tmp_path):
    """A negative or huge supply pressure is left out and counted, as a chamber's is: on a
    load-sensing pump the config's leakage scales with it, and a reading of 1e300 Pa would
    make the leakage fit's factor 0 without a word."""
    from scalf_energy_ros.bag.typestore import HYDRAULIC_STATE, typestore
    from scalf_energy_ros.bag.writer import DurableBagWriter
    from scalf_energy_ros.calibration.hydraulic import read_track
    from scalf_energy_ros.model.identification.seals import config_leakage
    store, T = typestore(), typestore().types
    bag = tmp_path / "bag"
    out = DurableBagWriter(bag, "mcap", flush_interval=None)
    out.add_topic("/scalf/hydraulic_state", HYDRAULIC_STATE)
    n = len(robot.actuator_names)
    for i, ps in enumerate([2.0e7, -1e9, 1e300, float("nan")]):
        msg = T[HYDRAULIC_STATE](
            header=T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](
                sec=1800000000, nanosec=i * 1_000_000), frame_id="base_link"),
            name=list(robot.actuator_names), pressure_a=np.full(n, 1.2e7),
            pressure_b=np.full(n, 0.8e7), supply_pressure=ps, supply_flow=1e-4)
        out.write("/scalf/hydraulic_state", 1_800_000_000_000_000_000 + i * 1_000_000,
                  bytes(store.serialize_cdr(msg, HYDRAULIC_STATE)))
    out.close()
    track = read_track(bag, robot, None)
    assert track.out_of_range == 2                     # NaN is "not measured", not counted
    assert track.supply_pressure[0] == 2.0e7 and np.isnan(track.supply_pressure[1:]).all()
    sensing = dataclasses.replace(robot.hydraulics, supply_mode="load_sensing")
    leak = config_leakage(sensing, len(robot.leg_names), track.supply_pressure)
    assert np.isfinite(leak[0]) and np.isnan(leak[1:]).all()    # no fit takes them


@pytest.mark.slow
def test_calibrate_finds_the_changed_twins_seals_and_leakage(changed, tmp_path, capsys):
    from scalf_energy_ros.model.prediction.energy import predict_energy
    robot, twin, walks, root = changed
    out = tmp_path / "cal"
    code, stdout, err = _calibrate(capsys, root / "a", root / "b", "--out", out, "--json")
    assert code == 0, err
    d = json.loads(stdout)
    fr = d["hydraulic"]["friction"]
    assert fr["identified"]
    for side in ("extend", "retract"):
        assert fr[side]["viscous"] == pytest.approx(getattr(twin.friction, f"viscous_{side}"),
                                                    rel=0.08)
        assert fr[side]["coulomb"] == pytest.approx(getattr(twin.friction, f"coulomb_{side}"),
                                                    rel=0.05)
    assert d["hydraulic"]["leakage"]["factor"] == pytest.approx(LEAK, rel=0.03)
    assert "robot.friction" not in d["not_identified"]
    assert "robot.hydraulics.leakage_flow" not in d["not_identified"]
    # the calibrated config has them, each commented
    cal = robot_from_params(load_params(out / "calibrated.yaml"))
    assert cal.friction.viscous_extend == pytest.approx(fr["extend"]["viscous"], abs=0.01)
    assert cal.friction.static_extend == robot.friction.static_extend      # held, and said so
    text = (out / "calibrated.yaml").read_text()
    line = next(l for l in text.splitlines() if l.strip().startswith("viscous_retract:"))
    assert "# fitted:" in line and "chamber pressures" in line
    assert "stribeck_velocity" in text.split("/**")[0]        # the header says what is held
    assert "robot.friction.viscous_extend" in (out / "report.md").read_text()
    # a gait it never saw, as the twin itself measures it (its own seals and valves), is
    # predicted within 10 % at the joints and at the pump, and at the pump (where the leakage
    # is a tenth) closer than by the starting config; at the joints the seals' 1.5 x is 2-3 %
    # of the energy, less than the model's own error on the twin (docs/calibration.md)
    g, _, held = walks["held"]
    measured, supply = held["measured_energy_cost_j_per_m"], \
        held["measured_supply_energy_cost_j_per_m"]
    after, before = (predict_energy(r, g, "trunk", supply=True) for r in (cal, robot))
    assert measured == pytest.approx(float(after.energy_cost), rel=0.10)
    assert supply == pytest.approx(float(after.supply.energy_cost), rel=0.10)
    assert abs(supply / float(after.supply.energy_cost) - 1) < abs(
        supply / float(before.supply.energy_cost) - 1)
    # the cycles are measured again with the fitted seals: measured and model, one config
    e = d["energy"]
    assert e["measured_energy_calibrated_j"] > e["measured_energy_j"]


@pytest.mark.slow
def test_without_the_topic_friction_and_leakage_are_not_identified(changed, tmp_path, capsys):
    robot, twin, walks, root = changed
    bare = tmp_path / "bare"
    write_run_bag(bare, twin, dataclasses.replace(walks["a"][1], hydraulic=None), START)
    code, stdout, err = _calibrate(capsys, bare, "--out", tmp_path / "c", "--json")
    assert code == 0, err
    d = json.loads(stdout)
    assert "hydraulic_state" in d["not_identified"]["robot.friction"]
    assert "robot.hydraulics.leakage_flow" in d["not_identified"]
    start, cal = load_params(None), load_params(tmp_path / "c" / "calibrated.yaml")
    assert {k for k in start if start[k] != cal[k]} <= {"robot.body_mass"}


@pytest.mark.slow
@pytest.mark.parametrize("change", ["late", "names", "huge"])
def test_readings_of_other_stamps_or_names_are_said(changed, tmp_path, capsys, change):
    """Readings at no cylinder sample's stamp (half a sample late) identify nothing, and the
    reason says why; readings whose names are not the robot's cylinders are left out, counted
    and said."""
    from scalf_energy_ros.bag.typestore import HYDRAULIC_STATE, typestore
    from scalf_energy_ros.bag.writer import DurableBagWriter
    from scalf_energy_ros.physics.recording import run_records
    robot, twin, walks, root = changed
    store = typestore()
    bag = tmp_path / change
    out = DurableBagWriter(bag, "mcap", flush_interval=None)
    try:
        for topic, msgtype, stamp, data in run_records(twin, walks["a"][1], START):
            if msgtype == HYDRAULIC_STATE:
                msg = store.deserialize_cdr(data, msgtype)
                if change == "late":
                    stamp += 500_000
                    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 10 ** 9)
                elif change == "names":
                    msg.name = [n.upper() for n in msg.name]
                elif stamp % 7 == 0:                       # a hostile or broken transducer
                    msg.pressure_a = np.array([1e300, -5.0] + list(msg.pressure_a[2:]))
                    msg.supply_flow = float("inf")
                data = bytes(store.serialize_cdr(msg, msgtype))
            out.add_topic(topic, msgtype)
            out.write(topic, stamp, data)
    finally:
        out.close()
    code, stdout, err = _calibrate(capsys, bag, "--out", tmp_path / "c", "--json")
    assert code == 0, err
    d = json.loads(stdout)
    if change == "late":
        assert "stamp" in d["not_identified"]["robot.friction"]
    elif change == "huge":                         # left out and said; the fit is the same
        assert "outside what a transducer reads" in err
        fr = d["hydraulic"]["friction"]
        assert fr["identified"]
        assert fr["extend"]["viscous"] == pytest.approx(twin.friction.viscous_extend, rel=0.15)
        assert d["hydraulic"]["leakage"]["factor"] == pytest.approx(LEAK, rel=0.05)
    else:
        assert "left out (names not the robot's cylinders" in err
        assert "names exactly the robot's cylinders" in d["not_identified"]["robot.friction"]


@pytest.mark.slow
def test_the_readings_kept_are_bounded_and_the_rest_counted(changed, monkeypatch, robot):
    from scalf_energy_ros.calibration import hydraulic
    _, twin, walks, root = changed
    full = hydraulic.read_track(root / "a", robot, None)
    assert full.t.size == walks["a"][1].t.size and full.dropped == 0
    assert np.all(np.diff(full.t) > 0) and full.topic == "/scalf/hydraulic_state"
    monkeypatch.setattr(hydraulic, "MAX_READINGS", 500)
    capped = hydraulic.read_track(root / "a", robot, None)
    assert capped.t.size == 500 and capped.dropped == full.t.size - 500
    np.testing.assert_array_equal(capped.pressure_a, full.pressure_a[:500])
    # a bag whose metadata lists no HydraulicState is not read a second time
    bare = root.parent / "bare_meta"
    write_run_bag(bare, twin, dataclasses.replace(walks["a"][1], hydraulic=None), START)
    assert hydraulic.read_track(bare, robot, None) is None
