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


def test_the_documented_defaults_on_a_torque_ramp():
    """The module's control law with its documented defaults (Kp 8, Kd 0.06 s, 50 Hz): on a
    ramp tau_s = s t with tau_des = 0, u = -Kp s t - Kd s (1 - exp(-2 pi 50 t)), closed form."""
    loop = TorqueLoop(TorqueLoopGains(), DT, tau_max=1e12)
    s, t = 2.0, DT * np.arange(40)
    u = np.array([loop(0.0, x) for x in s * t])
    np.testing.assert_allclose(u, -8.0 * s * t - 0.06 * s * (1.0 - np.exp(-2.0 * math.pi * 50.0 * t)), atol=1e-12)


def test_a_new_loop_starts_at_rest_at_zero_torque():
    """Before any reset: the state is tau_s = 0 N m at rest, so zero in gives exactly zero out,
    and a first sample of 1 N m is a first difference from 0 (one filter step, a / dt)."""
    g = TorqueLoopGains()
    assert TorqueLoop(g, DT, tau_max=5.0)(0.0, 0.0) == 0.0
    a = 1.0 - math.exp(-2.0 * math.pi * 50.0 * DT)
    assert TorqueLoop(g, DT, tau_max=100.0)(1.0, 1.0) == pytest.approx(1.0 - 0.06 * a * 1.0 / DT, rel=1e-12)


def test_saturation_is_at_the_motor_limit_both_ways_and_exact_below():
    loop = TorqueLoop(TorqueLoopGains(Kp=0.0, Kd=0.0), DT, tau_max=5.0)
    assert [loop(x, 0.0) for x in (4.999, 5.0, 5.001, -5.001, -4.999)] == [4.999, 5.0, 5.0, -5.0, -4.999]


def test_gains_are_immutable_and_validated_at_their_boundaries():
    g = TorqueLoopGains()
    with pytest.raises(AttributeError):
        g.Kp = 1.0  # frozen: a loop's gains cannot change under it
    for ok in (dict(Kp=0.0, Kd=0.0), dict(Kp=0.5, Kd=0.5), dict(derivative_cutoff_hz=0.5)):
        TorqueLoopGains(**ok)
    for bad in (dict(Kp=-0.5), dict(Kd=-0.5), dict(Kp=-1e-9)):
        with pytest.raises(ValueError, match="gains must be >= 0"):
            TorqueLoopGains(**bad)
    for bad in (0.0, -0.5):
        with pytest.raises(ValueError, match="derivative_cutoff_hz"):
            TorqueLoopGains(derivative_cutoff_hz=bad)
