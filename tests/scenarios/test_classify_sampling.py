"""classify accepts datasets from other rigs at other rates (DESIGN.md section 5)."""
import numpy as np
import pytest

from learning import Dataset, DatasetError
from scenarios.classify import PI_20HZ, sampling


def _ds(t):
    z = np.zeros_like(t)
    return Dataset(t=t, theta=np.sin(t), theta_dot=np.cos(t), theta_ddot=z, tau=z, meta={})


def test_window_and_prior_follow_the_sample_rate():
    at20 = sampling(_ds(np.arange(400) * 0.05))
    at100 = sampling(_ds(np.arange(2000) * 0.01))
    assert at20["window_samples"] == 5 and at20["pi"] == pytest.approx(PI_20HZ)
    assert at100["window_samples"] == 25  # the same 0.25 s
    # the same switching rate per second: pi^(samples per second) is rate-independent
    assert at100["pi"] ** 100 == pytest.approx(at20["pi"] ** 20)


def test_non_uniform_time_is_refused():
    t = np.cumsum(np.r_[0.0, np.full(199, 0.05)])
    t[100:] += 0.03
    with pytest.raises(DatasetError, match="not uniformly sampled"):
        sampling(_ds(t))


def test_too_short_for_the_window_at_a_high_rate():
    with pytest.raises(DatasetError, match="needs at least 204"):
        sampling(_ds(np.arange(150) * 0.01))
