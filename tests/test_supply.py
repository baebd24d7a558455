"""The hydraulic chain from the supply to the joint (model.supply): the breakdown closes over
random states, three states by hand, the supply modes' rules, and every bad parameter."""
import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import CONFIG
from scalf_energy_ros.model.description.config import load_params, robot_from_params
from scalf_energy_ros.model.errors import InvalidParameterError
from scalf_energy_ros.model.equations.hydraulics import friction_force
from scalf_energy_ros.model.supply.chain import supply_chain

# the config's supply (its values live there), for the two pitch cylinders of the hand sums
BASE = robot_from_params(load_params(CONFIG)).planar().hydraulics
P = replace(BASE, rod_diameter=(0.025, 0.025))     # the hand calculations' rod
A_A = math.pi / 4 * 0.040 ** 2                     # 1.2566e-3 m^2
A_B = math.pi / 4 * (0.040 ** 2 - 0.025 ** 2)      # 7.6576e-4 m^2
ALPHA2 = (A_B / A_A) ** 2                          # 0.371337890625


def chain(v, f, ff, params=P):
    shape = (1, 1, 2)
    return supply_chain(params, np.full(shape, v), np.full(shape, f), np.full(shape, ff))


def parts(c):
    return (c.load_power + c.friction_power + c.meter_in_loss + c.meter_out_loss
            + c.return_power + c.leakage_power)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.floats(-0.5, 0.5), min_size=8, max_size=8),
       st.lists(st.floats(-30_000.0, 30_000.0), min_size=8, max_size=8),
       st.sampled_from(["pressure_compensated", "fixed_displacement", "load_sensing"]))
@pytest.mark.slow
def test_the_breakdown_closes_to_rounding(v, f, mode):
    params = replace(BASE, supply_mode=mode)
    v = np.array(v).reshape(1, 4, 2)
    ff = friction_force(_friction(), v)
    c = supply_chain(params, v, np.array(f).reshape(1, 4, 2), ff)
    assert np.allclose(parts(c), c.supply_power, rtol=1e-9, atol=1e-9 * np.abs(c.supply_power).max())
    assert np.all(np.isfinite(c.supply_power)) and np.all(c.shaft_power >= c.pump_power)


def _friction():
    from scalf_energy_ros.model import load_config
    return load_config()[0].friction


def test_extending_by_hand():
    """0.07 m/s out, pushing 5000 N (f = -5000 N in tension), friction 80 N: F_h = 5080 N,
    p_A = (5080 + A_B (0.5e6 + alpha^2 21e6)) / (A_A + alpha^2 A_B) = 7.4201 MPa,
    p_B = 0.5e6 + alpha^2 (21e6 - p_A) = 5.5427 MPa; supply 21e6 (A_A 0.07 + 5e-6) = 1952.26 W."""
    c = chain(0.07, -5000.0, 80.0)
    assert float(c.pressure_a[0, 0, 0]) == pytest.approx(7.420131e6, rel=1e-6)
    assert float(c.pressure_b[0, 0, 0]) == pytest.approx(5.542720e6, rel=1e-6)
    assert float(c.supply_power[0, 0, 0]) == pytest.approx(21e6 * (A_A * 0.07 + 5e-6))
    assert float(c.load_power[0, 0, 0]) == pytest.approx(350.0)          # 5000 N x 0.07 m/s
    assert float(c.meter_in_loss[0, 0, 0]) == pytest.approx((21e6 - 7.420131e6) * A_A * 0.07,
                                                             rel=1e-6)
    assert not c.beyond_supply.any()


def test_retracting_by_hand():
    """0.05 m/s in, pulling 3000 N, friction -60 N: F_h = -3060 N,
    p_B = (0.5e6 A_A + 21e6 A_A / alpha^2 + 3060) / (A_A / alpha^2 + A_B) = 18.0137 MPa,
    p_A = 0.5e6 + (21e6 - p_B) / alpha^2 = 8.5420 MPa; supply 21e6 (A_B 0.05 + 5e-6)."""
    c = chain(-0.05, 3000.0, -60.0)
    assert float(c.pressure_b[0, 0, 0]) == pytest.approx(18.013692e6, rel=1e-6)
    assert float(c.pressure_a[0, 0, 0]) == pytest.approx(8.542023e6, rel=1e-6)
    assert float(c.supply_power[0, 0, 0]) == pytest.approx(21e6 * (A_B * 0.05 + 5e-6))
    assert float(c.load_power[0, 0, 0]) == pytest.approx(150.0)          # pulling in: work done


def test_braking_costs_the_supply_all_the_same():
    """Extending at 0.1 m/s while the load pulls the rod out (f = +4000 N in tension: braking
    a falling leg): the load power is -400 W, the supply still pays p_s A_A v, and the valves
    turn all of it and the load's 400 W into heat (valve loss 2.99 kW > supply 2.74 kW)."""
    c = chain(0.1, 4000.0, 100.0)
    assert float(c.load_power[0, 0, 0]) == pytest.approx(-400.0)
    assert float(c.supply_power[0, 0, 0]) == pytest.approx(21e6 * (A_A * 0.1 + 5e-6))
    assert float(c.valve_loss[0, 0, 0]) > float(c.supply_power[0, 0, 0])  # braking is heat


def test_force_beyond_supply_is_flagged_and_finite():
    push, pull = P.force_limits()
    assert push[0] == pytest.approx(21e6 * A_A - 0.5e6 * A_B)
    assert pull[0] == pytest.approx(21e6 * A_B - 0.5e6 * A_A)
    c = chain(0.05, -1.2 * float(push[0]), 50.0)
    assert c.beyond_supply.all() and np.isfinite(c.supply_power).all()
    assert not chain(0.05, -0.5 * float(push[0]), 50.0).beyond_supply.any()


@pytest.mark.parametrize("change, message", [
    (dict(rod_diameter=(0.040, 0.022)), "narrower than the piston"),
    (dict(rod_diameter=(0.050, 0.025)), "narrower than the piston"),
    (dict(supply_pressure=0.0), "supply_pressure"),
    (dict(supply_pressure=-1.0), "supply_pressure"),
    (dict(return_pressure=21e6), "below the supply pressure"),
    (dict(return_pressure=25e6), "below the supply pressure"),
    (dict(leakage_flow=(-1e-6, 0.0)), "leakage_flow"),
    (dict(pump_efficiency=0.0), "pump_efficiency"),
    (dict(pump_efficiency=1.2), "pump_efficiency"),
    (dict(pump_efficiency=-0.5), "pump_efficiency"),
    (dict(supply_mode="turbo"), "supply_mode"),
    (dict(supply_pressure=float("nan")), "supply_pressure"),
])
def test_bad_parameters_are_refused(change, message):
    with pytest.raises(InvalidParameterError, match=message):
        replace(BASE, **change)


def test_shapes_are_checked():
    with pytest.raises(InvalidParameterError, match="n_legs, 2"):
        supply_chain(P, np.zeros(2), np.zeros(2), np.zeros(2))
