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
