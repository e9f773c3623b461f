"""The momentum observer started from motion (issue 22: the initial momentum taken as 0
instead of p[0] survived, no test started the observer moving)."""
from __future__ import annotations

import numpy as np
import pytest

from controllers import MomentumObserver

J, MGR, DT, K_O = 7.8e-3, 0.7, 1e-3, 50.0
A, W = 1.0, 2.0 * np.pi * 1.5  # theta = A sin(W t): starts at 0 rad with 9.4 rad/s


def _pendulum(t: np.ndarray, tau_ext: np.ndarray):
    """theta, theta_dot, tau_s of J theta'' = tau_s - mgr sin theta + tau_ext along theta = A sin(W t)."""
    th, thd, thdd = A * np.sin(W * t), A * W * np.cos(W * t), -A * W * W * np.sin(W * t)
    return th, thd, J * thdd + MGR * np.sin(th) - tau_ext


def _observer():
    return MomentumObserver(J, lambda th, thd: MGR * np.sin(th), gain=K_O, dt=DT)


def test_no_external_torque_gives_no_residual_from_a_moving_start():
    """Exact model, no tau_ext, the load already at 9.4 rad/s (p(0) = 0.074 N m s): the
    residual is 0 up to the rectangle rule's error, dt/2 |d(J theta'')/dt| = dt/2 J A W^3
    (3.2 mN m here), from the first sample on; p(0) taken as 0 would start it at K_O p(0) = 3.7 N m."""
    t = DT * np.arange(2000)
    th, thd, tau_s = _pendulum(t, np.zeros_like(t))
    r = _observer().run(th, thd, tau_s)
    bound = 0.5 * DT * J * A * W ** 3
    assert np.max(np.abs(r)) < 1.1 * bound, (
        f"residual {np.max(np.abs(r)):.3g} N m without any external torque (at step {np.argmax(np.abs(r))})")


def test_a_push_on_a_moving_load_is_a_first_order_lowpass():
    """A 0.2 N m step of tau_ext at 0.5 s while the load swings: dr/dt = K_O (tau_ext - r),
    so r = 0.2 (1 - exp(-K_O (t - 0.5))) after it, 0 before (De Luca and Mattone 2005)."""
    t = DT * np.arange(1500)
    push = np.where(t >= 0.5, 0.2, 0.0)
    th, thd, tau_s = _pendulum(t, push)
    r = _observer().run(th, thd, tau_s)
    lp = np.where(t >= 0.5, 0.2 * (1.0 - np.exp(-K_O * np.clip(t - 0.5, 0.0, None))), 0.0)
    assert np.max(np.abs(r - lp)) < 0.02, f"residual off the first-order response by {np.max(np.abs(r - lp)):.3g} N m"
    assert r[-1] == pytest.approx(0.2, abs=0.01)


def test_a_constant_torque_on_a_free_moving_load_leaves_no_residual():
    """No gravity, no friction, tau_s = 10 N m from 2 rad/s: p_k = p_0 + 10 k dt exactly, the
    observer's rectangle rule is exact, r = 0 to rounding (p_1 taken for p_0 would give
    -K_O 10 dt = -0.5 N m)."""
    n = 400
    thd = 2.0 + 10.0 / J * DT * np.arange(n)
    obs = MomentumObserver(J, lambda th, thd: np.zeros_like(th), gain=K_O, dt=DT)
    r = obs.run(np.zeros(n), thd, np.full(n, 10.0))
    assert np.max(np.abs(r)) < 1e-9, f"residual {np.max(np.abs(r)):.3g} N m for an exactly modelled load"


def test_the_default_observer_is_a_20_ms_lowpass_and_window_means_are_of_abs():
    """Defaults K_O = 50 1/s, dt = 1 ms (the docstring's 20 ms time constant): a 1 N m step
    of tau_ext on a resting load gives r(20 ms) = 1 - (1 - K_O dt)^20 = 0.636 N m.  The window
    mean |r| of +-1 alternating is 1, not 0, through the class or an instance."""
    obs = MomentumObserver(J, lambda th, thd: np.zeros_like(th))
    n = 100
    thd = 1.0 / J * DT * np.arange(n)  # tau_ext = 1 N m, tau_s = 0: the load accelerates
    r = obs.run(np.zeros(n), thd, np.zeros(n))
    assert r[20] == pytest.approx(1.0 - (1.0 - 50.0 * 1e-3) ** 20, rel=1e-9)
    alt = np.tile([1.0, -1.0], 10)
    np.testing.assert_array_equal(MomentumObserver.window_mean_abs(alt, 4), np.ones(5))
    np.testing.assert_array_equal(obs.window_mean_abs(alt, 4), np.ones(5))


@pytest.mark.parametrize("kwargs, match", [
    (dict(inertia=0.0), "inertia"), (dict(gain=0.0), "gain"), (dict(dt=0.0), "dt"),
    (dict(gain=1000.0, dt=1e-3), "gain x dt"),  # K_O dt = 1: the boundary is unstable
])
def test_refuses_each_bad_setting_at_its_boundary(kwargs, match):
    from controllers.errors import GainError
    args = dict(inertia=J, gain=K_O, dt=DT) | kwargs
    with pytest.raises(GainError, match=match):
        MomentumObserver(args.pop("inertia"), lambda th, thd: th, **args)


@pytest.mark.parametrize("signals", [
    (np.zeros(5), np.zeros(4), np.zeros(5)), (np.zeros(5), np.zeros(5), np.zeros(4)),
    (np.zeros((5, 1)), np.zeros((5, 1)), np.zeros((5, 1))),
    (np.array([0, np.nan, 0.0]), np.zeros(3), np.zeros(3)), (np.zeros(3), np.array([0, np.inf, 0.0]), np.zeros(3)),
    (np.zeros(3), np.zeros(3), np.array([0, np.nan, 0.0])),
])
def test_refuses_signals_of_unequal_length_or_not_finite(signals):
    from controllers.errors import SignalError
    with pytest.raises(SignalError):
        _observer().run(*signals)


def test_gain_and_dt_are_keyword_only():
    """MomentumObserver(M, model, 50.0) could be read as either setting: refused."""
    with pytest.raises(TypeError):
        MomentumObserver(J, lambda th, thd: th, 50.0)
