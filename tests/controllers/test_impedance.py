"""ImpedanceController and PDPositionController: control law, signs, saturation."""
import math

import numpy as np
import pytest

from controllers import (AnalyticGravity, GainError, ImpedanceController, NoFeedforward,
                         PDPositionController, ViscousOvercompensation)


def test_steady_state_is_exactly_the_virtual_spring():
    ctrl = ImpedanceController(K_imp=3.5, B_imp=0.1, theta_0=0.2, feedforward=NoFeedforward())
    for theta in np.linspace(-1.0, 1.0, 21):
        assert ctrl(0.0, float(theta), 0.0) == 3.5 * (0.2 - float(theta))


def test_damping_opposes_velocity():
    ctrl = ImpedanceController(K_imp=0.0, B_imp=0.1, theta_0=0.0)
    assert ctrl(0.0, 0.0, 2.0) == pytest.approx(-0.2)
    assert ctrl(0.0, 0.0, -2.0) == pytest.approx(0.2)


def test_feedforward_is_added():
    ff = AnalyticGravity(mgr=0.7, mass_error=0.0)
    ctrl = ImpedanceController(K_imp=1.0, B_imp=0.0, theta_0=0.0, feedforward=ff)
    assert ctrl(0.0, 0.5, 0.0) == pytest.approx(-0.5 + 0.7 * math.sin(0.5))
    assert ctrl.last_tau_ff == pytest.approx(0.7 * math.sin(0.5))
    assert ctrl.name == "analytic"


def test_saturation_both_sides():
    ctrl = ImpedanceController(K_imp=20.0, B_imp=0.0, theta_0=0.0, tau_max=5.0)
    assert ctrl(0.0, -1.0, 0.0) == 5.0
    assert ctrl(0.0, 1.0, 0.0) == -5.0
    assert ctrl(0.0, 0.1, 0.0) == pytest.approx(-2.0)
    assert ctrl.n_saturated == 2


def test_returns_python_float_for_speed():
    ctrl = ImpedanceController(K_imp=3.5, B_imp=0.1, feedforward=AnalyticGravity(0.7))
    assert type(ctrl(0.0, 0.3, 0.1)) is float


def test_potentials():
    ctrl = ImpedanceController(K_imp=3.5, B_imp=0.1, theta_0=0.3,
                               feedforward=AnalyticGravity(0.7, mass_error=0.0))
    th = np.linspace(-1.0, 1.0, 5)
    np.testing.assert_allclose(ctrl.potential(th), 1.75 * (th - 0.3) ** 2)
    np.testing.assert_allclose(ctrl.total_potential(th),
                               1.75 * (th - 0.3) ** 2 - 0.7 * (1 - np.cos(th)))
    # all of the viscous over-compensation is residual: only the virtual spring stores
    active = ImpedanceController(K_imp=3.5, B_imp=0.1, feedforward=ViscousOvercompensation())
    np.testing.assert_allclose(active.total_potential(th), 1.75 * th ** 2)


def test_total_potential_gradient_is_minus_static_torque():
    ctrl = ImpedanceController(K_imp=3.5, B_imp=0.1, theta_0=-0.2,
                               feedforward=AnalyticGravity(0.7, mass_error=0.1))
    th = np.linspace(-0.8, 0.8, 17)
    h = 1e-5
    dU = (ctrl.total_potential(th + h) - ctrl.total_potential(th - h)) / (2 * h)
    tau = np.array([ctrl(0.0, float(x), 0.0) for x in th])
    np.testing.assert_allclose(dU, -tau, atol=1e-8)


def test_pd_position_controller_tracks_reference_signs():
    pd = PDPositionController(Kp=50.0, Kd=1.0, theta_ref=lambda t: 0.5 * t,
                              theta_dot_ref=None, tau_max=5.0)
    # at theta = theta_ref and theta_dot = theta_dot_ref the command is zero
    assert pd(1.0, 0.5, 0.5) == pytest.approx(0.0, abs=1e-8)
    # below the reference -> positive torque; moving too fast -> negative
    assert pd(1.0, 0.4, 0.5) == pytest.approx(5.0)
    assert pd(1.0, 0.5, 1.5) == pytest.approx(-1.0)
    pd0 = PDPositionController(Kp=50.0, Kd=1.0, theta_ref=lambda t: 0.0,
                               theta_dot_ref=lambda t: 0.0, tau_max=5.0)
    assert pd0(0.0, 1.0, 0.0) == -5.0


def test_bad_gains_raise_clear_errors():
    with pytest.raises(GainError, match="K_imp"):
        ImpedanceController(K_imp=-1.0, B_imp=0.1)
    with pytest.raises(GainError, match="B_imp"):
        ImpedanceController(K_imp=1.0, B_imp=-0.1)
    with pytest.raises(GainError, match="series spring stiffness"):
        ImpedanceController(K_imp=30.0, B_imp=0.1, k_spring=30.0)
    with pytest.raises(GainError, match="lower K_imp"):
        ImpedanceController(K_imp=45.0, B_imp=0.1)
    with pytest.raises(GainError, match="tau_max"):
        ImpedanceController(K_imp=1.0, B_imp=0.1, tau_max=0.0)
    with pytest.raises(GainError, match="finite"):
        ImpedanceController(K_imp=float("nan"), B_imp=0.1)
    with pytest.raises(GainError, match="feedforward"):
        ImpedanceController(K_imp=1.0, B_imp=0.1, feedforward=3.0)
    with pytest.raises(GainError, match="Kp"):
        PDPositionController(Kp=0.0, Kd=1.0, theta_ref=lambda t: 0.0)
    with pytest.raises(GainError, match="Kd"):
        PDPositionController(Kp=10.0, Kd=-1.0, theta_ref=lambda t: 0.0)
    with pytest.raises(GainError, match="theta_ref"):
        PDPositionController(Kp=10.0, Kd=1.0, theta_ref=0.0)
    assert issubclass(GainError, ValueError)
