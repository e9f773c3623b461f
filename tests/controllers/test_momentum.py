"""The generalized-momentum observer recovers a known external torque step."""
from __future__ import annotations

import math

import numpy as np
import pytest

from controllers import GainError, MomentumObserver, PDPositionController


def test_closed_form_first_order_response_to_a_step():
    """Exact model, M thdd = tau_s - n(theta) + tau_ext with a 0.3 N m step at 0.5 s:
    r = 0.3 (1 - exp(-K (t - 0.5))) to the discretisation's O(K dt) error."""
    M, K, dt, mgr = 7.8e-3, 50.0, 1e-4, 0.7
    n = int(2.0 / dt)
    t = np.arange(n) * dt
    tau_ext = np.where(t >= 0.5, 0.3, 0.0)
    tau_s = 0.2 * np.sin(3 * t)
    th, thd = np.zeros(n), np.zeros(n)
    for i in range(n - 1):  # semi-implicit Euler of the load
        thd[i + 1] = thd[i] + dt * (tau_s[i] - mgr * math.sin(th[i]) + tau_ext[i]) / M
        th[i + 1] = th[i] + dt * thd[i + 1]
    obs = MomentumObserver(M, lambda a, b: mgr * np.sin(a), gain=K, dt=dt)
    r = obs.run(th, thd, tau_s)
    expect = np.where(t >= 0.5, 0.3 * (1 - np.exp(-K * (t - 0.5))), 0.0)
    assert np.abs(r - expect).max() < 0.3 * 0.02


@pytest.mark.parametrize("theta0, amplitude", [(0.0, 0.4), (0.0, -0.4), (0.5, 0.4)])
def test_recovers_a_hand_step_on_the_rig(theta0, amplitude):
    """A push of 0.4 N m (0.15 s raised-cosine ramps, 1.5 s plateau) on the rig held by
    PD at theta0; the observer with the exact gravity model on the measured signals
    (quantised encoder, filtered velocity, noisy torque sensor).  Tolerance: the load's
    static dry-friction level at theta0 (0.065 N m at 0, 0.132 at 0.5 rad) + 0.01 N m:
    the model has no friction, and at rest friction holds part of the push (measured
    errors 0.053, 0.056 and 0.096 N m)."""
    from testbed import HandEpisode, HandPerturbation, Rig, run

    rig = Rig()
    pd = PDPositionController(20.0, 0.5, lambda t: theta0, lambda t: 0.0, tau_max=rig.tau_max)
    hand = HandPerturbation((HandEpisode(1.0, 1.5, amplitude),))
    traj = run(rig, pd, 3.5, seed=0, theta_init=theta0, hand=hand)
    obs = MomentumObserver(rig.load_inertia, lambda th, thd: rig.mgr * np.sin(th), gain=50.0, dt=traj.dt)
    r = obs.run(traj.theta_meas, traj.theta_dot_meas, traj.tau_meas)
    plateau = (traj.t > 1.3) & (traj.t < 2.3)
    quiet = (traj.t > 0.5) & (traj.t < 0.95) | (traj.t > 3.0)
    tol = rig.config.friction.level(theta0, 0.0) + 0.01
    assert np.mean(traj.tau_ext[plateau]) == pytest.approx(amplitude, abs=0.01)
    assert abs(np.mean(r[plateau]) - np.mean(traj.tau_ext[plateau])) < tol
    assert np.sign(np.mean(r[plateau])) == np.sign(amplitude) and abs(np.mean(r[plateau])) > 0.25
    assert np.abs(r[quiet]).max() < tol
    win = MomentumObserver.window_mean_abs(r, 50)  # the 20 Hz samples' windows
    assert win.shape == (70,) and win[30:44].min() > 0.25 and win[12:19].max() < tol


def test_refuses_unstable_gains():
    with pytest.raises(GainError, match="gain x dt"):
        MomentumObserver(1e-2, np.sin, gain=2000.0, dt=1e-3)
    with pytest.raises(GainError, match="inertia"):
        MomentumObserver(-1.0, np.sin)
