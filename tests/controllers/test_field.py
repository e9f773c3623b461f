"""controllers.field: a user's field as a feedforward, its declared potential, a delay line."""
import numpy as np
import pytest

from controllers import DelayedField, EnergyTank, FieldFeedforward, GainError, ImpedanceController


def test_a_delay_line_returns_the_field_of_the_angle_n_steps_back():
    d = DelayedField(lambda th: -2.0 * th, delay=0.05, dt=1e-3)
    assert d.steps == 50
    out = [d(0.001 * k, 0.0) for k in range(200)]
    assert out[:51] == [0.0] * 51  # full of the first angle
    np.testing.assert_allclose(out[51:], [-2.0 * 0.001 * (k - 50) for k in range(51, 200)], rtol=0, atol=1e-15)


def test_the_declared_potential_is_checked_and_the_rest_is_residual():
    ff = FieldFeedforward(lambda th, v: -2.0 * th + 0.1 * v, name="lab", position_part=lambda th: -2.0 * th,
                          potential=lambda th: np.asarray(th) ** 2)
    assert ff.position_part(0.3) == pytest.approx(-0.6) and ff(0.3, 1.0) - ff.position_part(0.3) == pytest.approx(0.1)
    assert ff.has_residual and ff.potential(np.array([0.5]))[0] == pytest.approx(0.25)
    with pytest.raises(GainError, match="does not belong to the position part"):
        FieldFeedforward(lambda th, v: 0.0, position_part=lambda th: -2.0 * th, potential=lambda th: -np.asarray(th) ** 2)
    with pytest.raises(GainError, match="together"):
        FieldFeedforward(lambda th, v: 0.0, position_part=lambda th: 0.0)
    bare = FieldFeedforward(lambda th, v: 1.0)
    assert bare.position_part(1.0) == 0.0 and np.all(bare.potential(np.linspace(-1, 1, 5)) == 0.0)


def test_the_tank_guards_a_bare_callable_and_the_law_tells_it_the_gains():
    guard = EnergyTank(lambda th, v: 0.3 * v, dt=1e-3, load_inertia=7.8e-3, mgr=0.7)
    assert guard.name == "field+tank" and guard.position_part(0.4) == 0.0
    h0 = guard.horizon
    ImpedanceController(20.0, 0.1, feedforward=guard)
    assert guard.horizon > h0 and guard.K_imp == 20.0
    # N = ceil(2 t_s (1 + omega_n t_s) / dt), omega_n = sqrt((K + mgr) / J)
    omega = np.sqrt(20.7 / 7.8e-3)
    assert guard.horizon == int(np.ceil(2 * 0.008 * (1 + omega * 0.008) / 1e-3))


def test_the_delay_line_books_its_energy_and_bounds_the_residual_work():
    """(LK) of controllers.field: W equals L/2 sum m Delta_m^2 over the line (brute force), is
    >= 0, and on a random walk every step's residual work obeys r_n Delta_{n+1} + W_{n+1} -
    W_n <= L N Delta_{n+1}^2 (Young's inequality) to rounding.  Without W the bound fails on
    the same walk, and on a steady ramp the price L N cannot be halved (equality there)."""
    L, N = 2.0, 50
    d = DelayedField(lambda th: -L * th, delay=N * 1e-3, dt=1e-3, lipschitz=L)
    theta = np.cumsum(np.random.default_rng(3).normal(0.0, 0.01, 600))
    tau = np.array([d(th, 0.0) for th in theta])
    W = d.storage_history()
    assert W.shape == theta.shape and W.min() >= 0.0 and not W.flags.writeable
    for n in (N + 5, 300, 599):  # brute force over the line's last N steps
        steps = np.diff(theta[n - N:n + 1])
        assert W[n] == pytest.approx(0.5 * L * np.sum(np.arange(1, N + 1) * steps ** 2), rel=1e-9, abs=1e-15)
    r = tau + L * theta  # the residual: the delay error against the undelayed -L theta
    step = np.diff(theta)
    lhs = r[:-1] * step + np.diff(W)
    assert np.max(lhs - L * N * step ** 2) <= 1e-12
    assert np.max(r[:-1] * step - L * N * step ** 2) > 1e-4  # the delay line's energy is needed
    ramp = DelayedField(lambda th: -L * th, delay=N * 1e-3, dt=1e-3, lipschitz=L)
    th = 1e-3 * np.arange(300.0)
    r_ramp = np.array([ramp(x, 0.0) for x in th]) + L * th
    lhs = r_ramp[:-1] * 1e-3 + np.diff(ramp.storage_history())
    np.testing.assert_allclose(lhs[N + 1:], L * N * 1e-6, rtol=1e-6)  # a negative damper L delay, exactly
    assert d.held_energy == pytest.approx(W[-1])
    plain = DelayedField(lambda th: -L * th, delay=N * 1e-3, dt=1e-3)
    plain(0.1, 0.0)
    assert plain.storage_history().size == 0 and not FieldFeedforward(plain).books_storage
    assert FieldFeedforward(d).books_storage
    with pytest.raises(GainError, match="lipschitz"):
        DelayedField(lambda th: th, delay=0.05, dt=1e-3, lipschitz=-1.0)
