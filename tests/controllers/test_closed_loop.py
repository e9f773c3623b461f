"""Closed-loop 1-DOF load (no MuJoCo) under the impedance controller: the storage
check separates a passive feedforward from a deliberately active one."""
import numpy as np

from controllers import (AnalyticGravity, GPFeedforward, ImpedanceController,
                         ViscousOvercompensation, step_energy, step_power, storage_check)

from .conftest import J_LOAD, MGR, expansion_predictor, simulate_load

TOL = 1e-4  # J: RK4 and the held-torque work are orders of magnitude more accurate than this


def _physical_energy(run):
    """Kinetic + gravity energy of the load (J), zero hanging at rest."""
    return 0.5 * J_LOAD * run.theta_dot ** 2 + MGR * (1.0 - np.cos(run.theta))


def _port_energy(run):
    return step_energy(run.t, step_power(run.tau_ext, run.theta_dot))


def test_viscous_overcompensation_is_flagged_active():
    ctrl = ImpedanceController(K_imp=3.5, B_imp=0.1, theta_0=0.0,
                               feedforward=ViscousOvercompensation(0.4))
    run = simulate_load(ctrl, t_end=3.0)
    # all of it is residual: the feedforward's position part and potential are zero,
    # so the storage is physical energy + virtual spring
    np.testing.assert_array_equal(ctrl.total_potential(run.theta), ctrl.potential(run.theta))
    S = _physical_energy(run) + ctrl.total_potential(run.theta)
    verdict = storage_check(run.t, _port_energy(run), S, tol=TOL)
    assert not verdict.passive
    assert verdict.min_margin < -0.05
    assert verdict.worst_time > 0.3  # after the push, as the oscillation grows
    # The port only ever supplied energy here (a push, then nothing), so the textbook
    # E(t) >= -S(0) is satisfied although the loop runs away: why the verdict uses
    # the storage form (docs/passivity.md).
    assert verdict.textbook_passive


def test_exact_gravity_with_damping_is_passive():
    ctrl = ImpedanceController(K_imp=3.5, B_imp=0.1, theta_0=0.0,
                               feedforward=AnalyticGravity(MGR, mass_error=0.0))
    run = simulate_load(ctrl, t_end=3.0)
    S = _physical_energy(run) + ctrl.total_potential(run.theta)
    verdict = storage_check(run.t, _port_energy(run), S, tol=TOL)
    assert verdict.passive and verdict.textbook_passive
    assert np.max(np.abs(run.theta)) > 0.05  # the push did move the load
    assert ctrl.n_saturated == 0


def test_position_only_gp_feedforward_is_passive(expansion):
    """Paper Sec. VI / claim C7: zero rendered stiffness, a learned gravity-like GP."""
    ff = GPFeedforward(expansion_predictor(expansion, 3), 3, expansion=expansion)
    ctrl = ImpedanceController(K_imp=0.0, B_imp=0.1, theta_0=0.0, feedforward=ff)
    run = simulate_load(ctrl, t_end=2.0)
    S = _physical_energy(run) + ctrl.total_potential(run.theta)
    verdict = storage_check(run.t, _port_energy(run), S, tol=TOL)
    assert verdict.passive
    assert ctrl.n_saturated == 0
