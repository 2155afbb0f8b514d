"""Sensor noise: its settings, and that the measured outputs carry exactly that noise."""

import math

import numpy as np
import pytest

from suspensim import DEFAULT_NOISE, NO_NOISE, Passive, RandomRoad, SensorNoise, SuspensionError
from suspensim import simulate


def test_settings():
    assert DEFAULT_NOISE.std == (1e-4, 0.03)
    assert NO_NOISE.std == (0.0, 0.0)
    noise = SensorNoise(2e-4, 0.1)
    np.testing.assert_allclose(noise.covariance(), np.diag([4e-8, 0.01]), rtol=1e-15)
    off = noise.off()
    assert off.std == (0.0, 0.0) and (off.travel_noise, off.acc_noise) == (2e-4, 0.1)
    assert SensorNoise(0.0, 0.0).std == (0.0, 0.0)


@pytest.mark.parametrize("kwargs, message", [
    (dict(travel_noise=-1e-4), "travel_noise must be >= 0; got -0.0001"),
    (dict(acc_noise=math.nan), "acc_noise must be finite"),
    (dict(acc_noise="loud"), "acc_noise must be a number; got 'loud'"),
])
def test_bad_noise(kwargs, message):
    with pytest.raises(SuspensionError, match=message):
        SensorNoise(**kwargs)


def test_measured_outputs_carry_white_noise_of_the_given_std(car):
    """The passive car reads no sensor: measured - true is the noise alone."""
    noise = SensorNoise(travel_noise=3e-4, acc_noise=0.05)
    road = RandomRoad("C", 35.0)
    n, steps = 4, 20_000
    noisy = simulate(Passive(), road, car=car, duration=steps * 1e-3, samples=n, seed=8,
                     noise=noise)
    clean = simulate(Passive(), road, car=car, duration=steps * 1e-3, samples=n, seed=8,
                     noise=NO_NOISE)
    # the physics does not see the noise when no law reads the sensors
    np.testing.assert_array_equal(noisy.signals["acc"], clean.signals["acc"])
    np.testing.assert_allclose(clean.signals["travel_measured"],
                               clean.signals["swsc"] * car.z_max, rtol=1e-14, atol=1e-20)
    v_travel = noisy.signals["travel_measured"] - noisy.signals["swsc"] * car.z_max
    v_acc = noisy.signals["acc_measured"] - noisy.signals["acc"]
    m = n * steps
    for v, std in ((v_travel, 3e-4), (v_acc, 0.05)):
        # sample variance of m Gaussian samples: standard error sqrt(2/m) relative
        assert abs(np.mean(v**2) / std**2 - 1) < 5 * math.sqrt(2 / m)
        assert abs(np.mean(v)) < 5 * std / math.sqrt(m)
        # white: lag-1 correlation within 5 standard errors 1/sqrt(m) of zero
        lag1 = np.mean(v[:, 1:] * v[:, :-1]) / np.mean(v**2)
        assert abs(lag1) < 5 / math.sqrt(m)
    # the two sensors are independent
    corr = np.mean(v_travel * v_acc) / (3e-4 * 0.05)
    assert abs(corr) < 5 / math.sqrt(m)
