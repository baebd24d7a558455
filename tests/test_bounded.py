"""Bounded-memory summaries: decimated series and the energy at the monitor's stamp."""
import numpy as np
import pytest

from scalf_energy_ros.analysis.bounded import Decimator, EnergyAtStamp


def _blocks(n_blocks=20, size=100):
    t = np.arange(n_blocks * size) * 0.01
    steps = np.random.default_rng(1).uniform(0.5, 1.5, t.size)
    return t, steps, [(t[i:i + size], steps[i:i + size]) for i in range(0, t.size, size)]


def test_energy_at_a_stamp_asked_before_its_samples():
    t, steps, blocks = _blocks()
    e = EnergyAtStamp(history=3)
    e.ask(t[1234])
    for b in blocks:
        e.add(*b)
    e.finish()
    assert e.value == pytest.approx(steps[:1235].sum(), rel=1e-12)


def test_energy_at_a_stamp_asked_late_from_the_history():
    t, steps, blocks = _blocks()
    e = EnergyAtStamp(history=3)
    for b in blocks[:15]:
        e.add(*b)
    e.ask(t[1350])                        # inside the last three blocks
    assert e.value == pytest.approx(steps[:1351].sum(), rel=1e-12)
    e.ask(t[150])                         # older stamps are ignored: the latest counts
    assert e.value == pytest.approx(steps[:1351].sum(), rel=1e-12)


def test_energy_at_a_stamp_too_old_is_unknown_and_after_the_end_is_the_total():
    t, steps, blocks = _blocks()
    old = EnergyAtStamp(history=3)
    for b in blocks:
        old.add(*b)
    old.ask(t[100])
    old.finish()
    assert old.value is None              # not a wrong number
    late = EnergyAtStamp(history=3)
    late.ask(t[-1] + 5.0)
    for b in blocks:
        late.add(*b)
    assert late.value is None             # more samples might still come
    late.finish()
    assert late.value == pytest.approx(steps.sum(), rel=1e-12)


def test_energy_before_the_first_sample_is_zero():
    _, _, blocks = _blocks(2)
    e = EnergyAtStamp()
    e.ask(-1.0)
    e.add(*blocks[0])
    assert e.value == 0.0


def test_decimator_keeps_a_bounded_evenly_spaced_series():
    d = Decimator(limit=1000)
    for a in range(0, 100_000, 777):
        x = np.arange(a, min(a + 777, 100_000))
        d.add(t=x, y=2 * x)
    s = d.series()
    assert 1000 <= s["t"].size <= 2000
    assert np.all(np.diff(s["t"]) == d.stride) and np.all(s["y"] == 2 * s["t"])
