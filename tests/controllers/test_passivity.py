"""Port energy, the passivity observer and the storage-based verdict on known systems."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from controllers import (PassivityObserver, SignalError, cumulative_energy,
                         passivity_observer, port_power, storage_check)

M, K = 1.0, 10.0


def _force_profile(seed, t_end=6.0):
    rng = np.random.default_rng(seed)
    knots = np.linspace(0.0, t_end, 61)
    values = rng.normal(0.0, 2.0, knots.size)
    values[0] = 0.0
    return lambda t: float(np.interp(t, knots, values))


def _msd(b, force, t_end=6.0, n=12001):
    """Mass-spring-damper m x'' + b x' + k x = F(t) from rest."""
    t = np.linspace(0.0, t_end, n)
    sol = solve_ivp(lambda ti, y: [y[1], (force(ti) - b * y[1] - K * y[0]) / M],
                    (0.0, t_end), [0.0, 0.0], t_eval=t, rtol=1e-10, atol=1e-12,
                    max_step=0.01)
    x, v = sol.y
    F = np.array([force(ti) for ti in t])
    return t, x, v, F


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_passive_mass_spring_damper(seed):
    force = _force_profile(seed)
    t, x, v, F = _msd(0.5, force)
    P = port_power(F, v)
    E = cumulative_energy(t, P)
    S = 0.5 * M * v ** 2 + 0.5 * K * x ** 2
    obs = passivity_observer(t, P, initial_storage=0.0, tol=1e-6)
    assert obs.passive and not obs.active.any()
    assert obs.min_energy >= -1e-6
    verdict = storage_check(t, E, S, tol=1e-6)
    assert verdict.passive and verdict.textbook_passive
    assert verdict.min_margin >= -1e-6
    assert verdict.tol == 1e-6
    # and the margin is the dissipated energy, which is strictly positive at the end
    assert E[-1] - S[-1] > 0.01


def test_active_negative_damper_is_flagged():
    force = _force_profile(5)
    b_sys = -0.5

    # Random push for 1 s, then a passive environment (a damper c = 0.2 on the port)
    # that absorbs the energy the active system generates.
    def env(t, v):
        return force(t) if t < 1.0 else -0.2 * v

    t = np.linspace(0.0, 6.0, 12001)
    sol = solve_ivp(lambda ti, y: [y[1], (env(ti, y[1]) - b_sys * y[1] - K * y[0]) / M],
                    (0.0, 6.0), [0.0, 0.0], t_eval=t, rtol=1e-10, atol=1e-12,
                    max_step=0.01)
    x, v = sol.y
    F = np.array([env(ti, vi) for ti, vi in zip(t, v)])
    P = port_power(F, v)
    E = cumulative_energy(t, P)
    S = 0.5 * M * v ** 2 + 0.5 * K * x ** 2
    obs = passivity_observer(t, P, tol=1e-3)
    assert not obs.passive and obs.first_active_time is not None
    assert obs.first_active_time > 0.0
    verdict = storage_check(t, E, S, tol=1e-3)
    assert not verdict.passive
    assert verdict.min_margin < -0.1
    assert not verdict.textbook_passive


def test_storage_check_catches_growth_the_textbook_form_misses():
    # Port supplies nothing, storage grows from S(0) = 1 J: active, yet E >= -S(0).
    t = np.linspace(0.0, 1.0, 11)
    E = np.zeros_like(t)
    S = 1.0 + t
    v = storage_check(t, E, S, tol=1e-3)
    assert v.textbook_passive and not v.passive
    assert v.min_margin == pytest.approx(-1.0)
    assert v.worst_time == pytest.approx(1.0)
    assert v.min_energy == 0.0


def test_online_observer_matches_vectorised():
    rng = np.random.default_rng(0)
    t = np.cumsum(rng.uniform(0.5e-3, 1.5e-3, 500))
    P = rng.normal(-0.01, 1.0, t.size)
    res = passivity_observer(t, P, initial_storage=0.05, tol=1e-3)
    obs = PassivityObserver(initial_storage=0.05, tol=1e-3)
    energies = [obs.update(p, dt) for p, dt in zip(P, np.diff(t, prepend=t[0]))]
    np.testing.assert_allclose(energies, res.energy)
    assert obs.active == (not res.passive)
    assert obs.min_energy == pytest.approx(min(0.0, res.min_energy))


def test_cumulative_energy_starts_at_zero_and_integrates():
    t = np.linspace(0.0, 2.0, 2001)
    E = cumulative_energy(t, 3.0 * np.ones_like(t))
    assert E[0] == 0.0 and E[-1] == pytest.approx(6.0)


def test_bad_signals_raise():
    t = np.linspace(0.0, 1.0, 5)
    with pytest.raises(SignalError, match="must match"):
        cumulative_energy(t, np.ones(4))
    with pytest.raises(SignalError, match="strictly increasing"):
        cumulative_energy(t[::-1], np.ones(5))
    with pytest.raises(SignalError, match="NaN"):
        port_power(np.array([1.0, np.nan]), np.ones(2))
    with pytest.raises(SignalError, match="sampled together"):
        port_power(np.ones(3), np.ones(2))
    with pytest.raises(SignalError, match="tol"):
        storage_check(t, np.zeros(5), np.zeros(5), tol=-1.0)
    with pytest.raises(SignalError, match="not a lower bound"):
        storage_check(t, np.zeros(5), np.zeros(5), tol=0.0, storage_lower_bound=1.0)
