"""The one integration (model/sensing/integration.py): the array and per-sample forms of the trapezoid
agree to the bit, block by block as one, and never across a segment change."""
import numpy as np

from scalf_energy_ros.model.sensing.integration import trapezoid, trapezoid_step


def _rows(rng, n=500):
    t = np.cumsum(rng.uniform(1e-4, 3e-3, n))
    seg = np.cumsum(rng.random(n) < 0.02)            # a new segment now and then
    power = rng.normal(0.0, 200.0, (n, 4, 2))
    return t, seg, power


def test_the_array_and_the_per_sample_form_agree_to_the_bit():
    t, seg, power = _rows(np.random.default_rng(3))
    steps, last = trapezoid(t, seg, power)
    prev = None
    for i in range(t.size):
        row = power[i].ravel().tolist()
        assert trapezoid_step(t[i], seg[i], row, prev) == steps[i].ravel().tolist()
        prev = (t[i], seg[i], row)
    assert last[0] == t[-1] and last[1] == seg[-1] and (last[2] == power[-1]).all()


def test_blocks_give_the_steps_of_the_whole():
    t, seg, power = _rows(np.random.default_rng(4))
    whole, _ = trapezoid(t, seg, power)
    parts, prev = [], None
    for a, b in ((0, 1), (1, 1), (1, 77), (77, 300), (300, 500)):
        steps, prev = trapezoid(t[a:b], seg[a:b], power[a:b], prev)
        parts.append(steps)
    assert np.array_equal(np.concatenate(parts), whole)


def test_no_step_into_the_first_row_or_across_a_segment():
    t = np.array([0.0, 0.1, 0.2, 0.3])
    seg = np.array([0, 0, 1, 1])
    power = np.array([1.0, 3.0, 5.0, 7.0])
    steps, _ = trapezoid(t, seg, power)
    assert np.allclose(steps, [0.0, 0.2, 0.0, 0.6])
    assert trapezoid_step(0.4, 2, [1.0], (0.3, 1, [7.0])) == [0.0]
    assert np.isclose(trapezoid_step(0.4, 1, [1.0], (0.3, 1, [7.0]))[0], 0.4)
