"""The torque loop's derivative filter against the closed-form first-order filter
(issue 22: the filter removed, a raw difference, survived: no test checked the loop's
noise or response)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from testbed import TorqueLoop, TorqueLoopGains

DT, FC = 1e-3, 50.0


def _derivative_readout(tau_s: np.ndarray) -> np.ndarray:
    """-u with tau_des = 0, Kp = 0, Kd = 1 s: the loop's estimate of d(tau_s)/dt (N m/s)."""
    loop = TorqueLoop(TorqueLoopGains(Kp=0.0, Kd=1.0, derivative_cutoff_hz=FC), DT, tau_max=1e12)
    loop.reset(float(tau_s[0]))
    return -np.array([loop(0.0, float(x)) for x in tau_s])


def test_sensor_noise_gain_is_the_first_order_filters():
    """White torque noise sigma through the differenced, filtered path y += a (dx/dt - y):
    var y = 2 a^2 / (2 - a) sigma^2 / dt^2 (sum of the squared impulse response), against
    2 sigma^2 / dt^2 for a raw difference: at 50 Hz and 1 kHz 0.20 of the raw noise's std."""
    sigma, n = 0.005, 40000
    x = np.random.default_rng(22).normal(0.0, sigma, n)
    y = _derivative_readout(x)[100:]
    a = 1.0 - math.exp(-2.0 * math.pi * FC * DT)
    expected = math.sqrt(2.0 * a * a / (2.0 - a)) * sigma / DT
    raw = math.sqrt(2.0) * sigma / DT
    assert expected / raw == pytest.approx(0.205, abs=0.005)
    assert np.std(y) == pytest.approx(expected, rel=0.03), (
        f"derivative noise {np.std(y):.3g} N m/s; the 50 Hz filter gives {expected:.3g}, a raw difference {raw:.3g}")


def test_ramp_response_is_the_filters_exponential():
    """A torque ramp of slope s from rest: the filtered derivative is s (1 - exp(-2 pi fc t))
    at the samples (the filter is the exact discretisation of 1 / (tau s + 1)), reaching 63 %
    of s after one time constant, 3.2 ms, where a raw difference would jump to s at once."""
    s, n = 2.0, 40
    tau_s = s * DT * np.arange(n)
    y = _derivative_readout(tau_s)
    t = DT * np.arange(n)
    np.testing.assert_allclose(y, s * (1.0 - np.exp(-2.0 * math.pi * FC * t)), atol=1e-9)
    assert y[3] == pytest.approx(s * (1 - math.exp(-2 * math.pi * FC * 3 * DT)), rel=1e-9) and y[3] < 0.7 * s
