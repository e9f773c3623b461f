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
