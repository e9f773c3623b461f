"""The sensor models against closed form, a peer library and their documented values
(issue 22: `make mutants` left 38 of 56 mutants of testbed/sensors.py alive)."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.signal import cont2discrete

from testbed.sensors import SensorModel, lowpass_coefficient


@pytest.mark.parametrize("fc, dt", [(50.0, 1e-3), (100.0, 1e-3), (5.0, 2e-3), (300.0, 5e-4)])
def test_lowpass_coefficient_is_the_zero_order_hold_discretisation(fc, dt):
    """scipy's ZOH discretisation of 1 / (tau s + 1), tau = 1 / (2 pi fc): y_k+1 = p y_k +
    (1 - p) x_k, so a = 1 - p; and the filter's step response is 1 - exp(-t / tau) at the samples."""
    tau = 1.0 / (2.0 * math.pi * fc)
    num, den, _ = cont2discrete(([1.0], [tau, 1.0]), dt, method="zoh")
    a = lowpass_coefficient(fc, dt)
    assert a == pytest.approx(1.0 + den[1], rel=1e-12) and a == pytest.approx(float(np.ravel(num)[-1]), rel=1e-12)
    y, ys = 0.0, []
    for _ in range(30):
        y += a * (1.0 - y)
        ys.append(y)
    np.testing.assert_allclose(ys, 1.0 - np.exp(-dt * np.arange(1, 31) / tau), rtol=1e-12)


@pytest.mark.parametrize("bad", [0.0, -0.5, -50.0])
def test_lowpass_coefficient_refuses_a_cutoff_that_is_not_positive(bad):
    with pytest.raises(ValueError, match="cutoff must be positive"):
        lowpass_coefficient(bad, 1e-3)
    assert 0.0 < lowpass_coefficient(0.5, 1e-3) < 0.01  # a slow filter is fine


def test_documented_defaults_and_immutability():
    """docs/design.md section 2: 2^18-count encoders, 0.005 N m of torque noise."""
    s = SensorModel()
    assert s.encoder_bits == 18 and s.tau_noise == 0.005
    assert s.encoder_step == 2.0 * math.pi / 2 ** 18
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.tau_noise = 0.0


@pytest.mark.parametrize("kwargs", [dict(encoder_bits=8), dict(encoder_bits=32), dict(tau_noise=0.0),
                                    dict(velocity_cutoff_hz=0.5)])
def test_settings_at_their_boundaries_are_accepted(kwargs):
    SensorModel(**kwargs)


@pytest.mark.parametrize("kwargs, match", [
    (dict(encoder_bits=7), "encoder_bits"), (dict(encoder_bits=33), "encoder_bits"),
    (dict(tau_noise=-1e-9), "tau_noise"), (dict(tau_noise=-0.5), "tau_noise"),
    (dict(velocity_cutoff_hz=0.0), "velocity_cutoff_hz"), (dict(velocity_cutoff_hz=-0.5), "velocity_cutoff_hz"),
])
def test_settings_past_their_boundaries_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SensorModel(**kwargs)


@pytest.mark.parametrize("bits", [10, 14, 18])
def test_an_encoder_reads_the_nearest_count(bits):
    """2^bits counts per revolution: readings are whole counts, within half a count of the
    angle, and 0.4 / 0.6 of a count round to 0 / 1 count."""
    s = SensorModel(encoder_bits=bits)
    q = 2.0 * math.pi / 2 ** bits
    assert s.encoder_step == pytest.approx(q, rel=1e-15)
    x = np.random.default_rng(3).uniform(-3.0, 3.0, 5000)
    r = s.quantise(x)
    np.testing.assert_allclose(r / q, np.round(r / q), atol=1e-6)
    assert np.max(np.abs(r - x)) <= 0.5 * q * (1 + 1e-9)
    assert s.quantise(0.4 * q) == 0.0 and s.quantise(0.6 * q) == pytest.approx(q) and s.quantise(-0.6 * q) == pytest.approx(-q)


def test_torque_noise_is_white_with_its_standard_deviation():
    s = SensorModel(tau_noise=0.005)
    e = s.torque_noise(40000, np.random.default_rng(11))
    assert e.shape == (40000,) and np.std(e) == pytest.approx(0.005, rel=0.02) and abs(np.mean(e)) < 1e-4
    assert abs(np.corrcoef(e[:-1], e[1:])[0, 1]) < 0.02  # white: no correlation from one step to the next
    assert np.array_equal(SensorModel(tau_noise=0.0).torque_noise(7, np.random.default_rng(0)), np.zeros(7))


def test_a_noise_free_sensor_draws_nothing_from_the_generator():
    """Kills ``tau_noise > 0`` made ``> -1`` (zeros drawn as N(0, 0) samples): with the noise
    off nothing random is drawn, so whatever the run draws next from the same generator does
    not depend on how many noise samples the run has."""
    rng, ref = np.random.default_rng(3), np.random.default_rng(3)
    assert np.array_equal(SensorModel(tau_noise=0.0).torque_noise(500, rng), np.zeros(500))
    assert rng.random() == ref.random()
