"""The momentum-analytic baseline's residual against the true tau_ext (issue 22: its
model's gravity sign flipped survived, no test compared a baseline's residual with
tau_ext).  A synthetic run in closed form: theta = A sin(W t), J theta'' = tau_s -
mgr sin theta + tau_ext, pushes of known size; no MuJoCo."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from learning import Dataset
from controllers import ANALYTIC_MASS_ERROR as MASS_ERROR
from scenarios.sweep.detection import detect
from testbed.identification import samples_from_signals

J, MGR, DT = 7.8e-3, 0.7, 1e-3
A, W = 1.0, 2.0 * np.pi / 8.0  # a slow identification sweep over +-1 rad


def ident_tau_ext(push_nm=0.3):
    t = DT * np.arange(16000)
    tau_ext = np.zeros_like(t)
    for start in (2.0, 6.0, 11.0):  # three 1 s pushes with 0.2 s smooth edges
        rise = np.clip((t - start) / 0.2, 0, 1) * np.clip((start + 1.0 - t) / 0.2, 0, 1)
        tau_ext += push_nm * np.sin(0.5 * np.pi * rise) ** 2
    return tau_ext


def _ident():
    t = DT * np.arange(16000)
    th, thd, thdd = A * np.sin(W * t), A * W * np.cos(W * t), -A * W * W * np.sin(W * t)
    tau_ext = ident_tau_ext()
    tau_s = J * thdd + MGR * np.sin(th) - tau_ext
    s = samples_from_signals(t, th, tau_s, tau_ext, DT)
    traj = SimpleNamespace(theta_meas=th, theta_dot_meas=thd, tau_meas=tau_s, dt=DT)
    plant = {"mgr_Nm": MGR, "load_inertia_kgm2": J}
    return SimpleNamespace(traj=traj, dataset=Dataset(**s.arrays()), plant=plant), s, th, thdd


def test_momentum_analytic_score_is_the_window_mean_of_tau_ext_up_to_its_model_error():
    """With the observer's model 10 % heavy, r = tau_ext + 0.1 (J theta'' + mgr sin theta)
    up to the observer's 20 ms lag, so each window's mean |r| lies within 0.1 max|J theta'' +
    mgr sin theta| (0.07 N m) plus the lag (0.05 N m on the pushes' edges); a flipped gravity
    sign would add 2 mgr |sin theta|, up to 1.2 N m."""
    ident, s, th, thdd = _ident()
    d = detect(ident, "momentum-analytic", {})
    model_error = MASS_ERROR * np.max(np.abs(J * thdd + MGR * np.sin(th)))
    # a first-order lowpass trails a signal by at most max|d tau_ext/dt| / K_O (K_O = 50 1/s)
    lag = np.max(np.abs(np.gradient(ident_tau_ext(), DT))) / 50.0
    err = np.abs(d.score - s.tau_ext_abs)
    assert np.max(err) < model_error + lag, (
        f"momentum-analytic score is {np.max(err):.3f} N m off the window mean |tau_ext| "
        f"(sample {np.argmax(err)}); its 10 % model error allows {model_error:.3f}")
    pushed, quiet = s.tau_ext_abs > 0.25, s.tau_ext_abs < 1e-9
    assert np.all(d.score[pushed] > 0.25 - model_error) and np.all(d.score[quiet] < model_error + 0.01)
    assert np.array_equal(d.labels[pushed], np.ones(pushed.sum())) and d.labels[quiet].mean() < 0.05
