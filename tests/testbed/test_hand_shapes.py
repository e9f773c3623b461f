"""The hand's ramp-release pushes and the identify knobs a sweep turns."""
from __future__ import annotations

import numpy as np
import pytest

from testbed import HandEpisode, HandPerturbation


def test_ramp_release_is_a_linear_ramp_then_a_sudden_release():
    hand = HandPerturbation((HandEpisode(1.0, 1.0, -0.3, "ramp-release"),))
    t = np.array([0.99, 1.0, 1.25, 1.5, 1.999, 2.0, 2.001])
    assert hand.torque(t) == pytest.approx([0.0, 0.0, -0.075, -0.15, -0.2997, 0.0, 0.0])
    with pytest.raises(ValueError, match="shape"):
        HandEpisode(0.0, 1.0, 0.1, "wobbly")


def test_release_share_zero_keeps_the_protocols_schedules():
    a = HandPerturbation.random(16.5, np.random.default_rng(3))
    b = HandPerturbation.random(16.5, np.random.default_rng(3), release_share=0.0)
    c = HandPerturbation.random(16.5, np.random.default_rng(3), release_share=1.0)
    assert a == b and all(e.shape == "smooth" for e in a.episodes)
    assert all(e.shape == "ramp-release" for e in c.episodes)


def test_identify_knobs_change_the_run_and_the_defaults_do_not():
    from scenarios.identify import IdentifyConfig, run_identify

    ref = run_identify(IdentifyConfig(seed=4, duration=10.0)).dataset
    same = run_identify(IdentifyConfig(seed=4, duration=10.0, torque_noise=0.005, friction_scale=1.0)).dataset
    assert np.array_equal(ref.tau, same.tau)
    noisy = run_identify(IdentifyConfig(seed=4, duration=10.0, torque_noise=0.05)).dataset
    rough = run_identify(IdentifyConfig(seed=4, duration=10.0, friction_scale=3.0)).dataset
    slow = run_identify(IdentifyConfig(seed=4, duration=10.0, rate_hz=10.0)).dataset
    assert np.std(noisy.tau - ref.tau) > 0.005  # the smoother leaves part of 0.05 N m white noise
    assert not np.array_equal(rough.tau, ref.tau) and slow.n_samples == ref.n_samples // 2
    small = run_identify(IdentifyConfig(seed=4, duration=10.0, push_amplitude=(0.1, 0.1))).hand
    assert all(abs(abs(e.amplitude) - 0.1) < 1e-12 for e in small.episodes)


def test_trapezoid_and_step_shapes():
    hand = HandPerturbation((HandEpisode(1.0, 1.0, 0.4, "trapezoid"), HandEpisode(3.0, 0.5, -0.2, "step")), ramp=0.2)
    t = np.array([1.1, 1.5, 1.9, 2.01, 2.999, 3.0, 3.25, 3.5])
    assert hand.torque(t) == pytest.approx([0.2, 0.4, 0.2, 0.0, 0.0, -0.2, -0.2, 0.0])
    mixed = HandPerturbation.random(60.0, np.random.default_rng(1), shape="step", release_share=0.5,
                                    fraction=(0.45, 0.55))
    assert {e.shape for e in mixed.episodes} == {"step", "ramp-release"}
    assert 0.45 <= mixed.share_of(60.0) <= 0.55


def test_family_knobs_reach_both_plants():
    from scenarios.cli.common import UsageError
    from scenarios.identify import IdentifyConfig, run_identify

    ref = run_identify(IdentifyConfig(seed=4, duration=10.0)).dataset
    biased = run_identify(IdentifyConfig(seed=4, duration=10.0, torque_bias=0.05)).dataset
    assert np.allclose(biased.tau - ref.tau, 0.05)  # the logged reading only: the same run underneath
    for knob in (dict(coulomb_scale=2.0), dict(stribeck_scale=2.0), dict(torque_kp_scale=0.5),
                 dict(velocity_filter_scale=1.5), dict(push_shape="step")):
        assert not np.array_equal(run_identify(IdentifyConfig(seed=4, duration=10.0, **knob)).dataset.tau, ref.tau)
    with pytest.raises(UsageError, match="plant 'ode' only"):
        IdentifyConfig(mgr_scale=1.2)
    ode = run_identify(IdentifyConfig(seed=4, duration=10.0, plant="ode"))
    heavy = run_identify(IdentifyConfig(seed=4, duration=10.0, plant="ode", mgr_scale=1.5, push_shape="trapezoid"))
    assert ode.dataset.meta["plant"]["mgr_Nm"] == pytest.approx(0.88) and heavy.plant["mgr_Nm"] == pytest.approx(1.32)
    assert {e.shape for e in heavy.hand.episodes} == {"trapezoid"} and ode.dataset.n_samples == 200
    # the ODE run's gravity torque: tau ~ m g r sin(theta) where the load moves slowly and nobody pushes
    for r in (ode, heavy):
        ds = r.dataset
        m = (ds.label == 0) & (np.abs(ds.theta) > 0.5) & (np.abs(ds.theta_ddot) < 0.5)
        slope = np.polyfit(np.sin(ds.theta[m]), ds.tau[m], 1)[0]
        assert slope == pytest.approx(r.plant["mgr_Nm"], rel=0.1)
