"""Sensor noise does not bias the measured energy (issue 34, item 3; docs/sensing.md).

|tau theta_dot| and the friction's |x_p'| rectify noise: the central difference of lengths with
10 um noise at 1 kHz reads a twin's walk 1-3 % high, and 5x that noise 25-75 % high. The
default line fits (+-5 samples for the derivative, +-3 for the torque at 1 kHz) keep the bias
within 1 % at the twin's noise and 2 % at 5x, against the noise-free measurement of the same
walk, with either estimator as the reference. The twin walks once; the noise is added to what
its sensors read, so the walk is the same on every side."""
import numpy as np
import pytest

from scalf_energy_ros.model.description.config import load_params
from scalf_energy_ros.model.description.params import Gait
from scalf_energy_ros.model.sensing.rules import SensorPathConfig
from scalf_energy_ros.model.sensing.sensors import add_sensor_noise, process_batch
from scalf_energy_ros.physics.offline import run_twin
from scalf_energy_ros.physics.params import physics_from_params

LENGTH_NOISE, FORCE_NOISE = 1e-5, 20.0          # the twin's default sensors (simulate --help)
CENTRAL = SensorPathConfig(derivative_half_window=1, torque_half_window=0)
SEEDS = (0, 1, 2)


@pytest.fixture(scope="module")
def walk(robot):
    """The gait where noise costs most of the grid's (0.6 m/s, beta 0.5, T 0.8 s: slow joints,
    small powers), 5 s on the rig; its first 2 s (the start-up) left out."""
    gait = Gait(0.6 * 0.5 * 0.8, 0.8, 0.08, 0.6, 0.5)
    run = run_twin(robot, physics_from_params(load_params()), gait, "paper", 5.0)
    keep = run.t >= 2.0
    return run.t[keep], run.length[keep], run.force[keep]


def _energy(robot, t, length, force, config=SensorPathConfig()):
    return process_batch(robot, t, length, force, config).energy


def _noisy(robot, walk, scale, config):
    t, length, force = walk
    return np.mean([_energy(robot, t, *add_sensor_noise(np.random.default_rng(s), length, force,
                                                        scale * LENGTH_NOISE,
                                                        scale * FORCE_NOISE), config)
                    for s in SEEDS])


@pytest.mark.parametrize("scale, bound", [(1, 0.01), (5, 0.02)])
def test_the_default_fits_read_noisy_sensors_without_bias(robot, walk, scale, bound):
    clean = _energy(robot, *walk)
    clean_central = _energy(robot, *walk, CENTRAL)
    noisy = _noisy(robot, walk, scale, SensorPathConfig())
    assert noisy == pytest.approx(clean, rel=bound)
    assert noisy == pytest.approx(clean_central, rel=bound)
    # what the fits cost a noise-free walk: their averaging spreads the steps a little
    assert clean == pytest.approx(clean_central, rel=0.01)


def test_the_central_difference_reads_the_same_noise_high(robot, walk):
    """The bias the defaults remove is there: the central difference and each sample's own
    torque read the same noisy walk high (measured: +3.3 % at the twin's noise, +75 % at 5x)."""
    clean = _energy(robot, *walk, CENTRAL)
    assert _noisy(robot, walk, 1, CENTRAL) > 1.015 * clean
    assert _noisy(robot, walk, 5, CENTRAL) > 1.3 * clean
