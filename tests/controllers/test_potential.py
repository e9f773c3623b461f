"""The erf storage potential of the position-only GP feedforward (docs/design.md section 4)."""
import numpy as np
import pytest

from controllers import (GPFeedforward, erf_potential, evaluate_feedforward,
                         expansion_potential, paper_potential_as_printed,
                         potential_lower_bound)

from .conftest import Expansion, expansion_predictor


def test_derivative_of_erf_potential_is_minus_gp_feedforward(expansion):
    ff = GPFeedforward(expansion_predictor(expansion, 3), 3, expansion=expansion)
    th = np.random.default_rng(3).uniform(-1.5, 1.5, 200)
    h = 1e-5
    dU = (ff.potential(th + h) - ff.potential(th - h)) / (2 * h)
    tau = evaluate_feedforward(ff, th)
    np.testing.assert_allclose(dU, -tau, atol=1e-7)
    assert np.max(np.abs(tau)) > 0.1  # the check is not vacuous


def test_potential_is_zero_at_zero(expansion):
    assert expansion_potential(np.array(0.0), expansion) == pytest.approx(0.0, abs=1e-15)
    shifted = Expansion(expansion.centers + 0.3, expansion.weights, 0.2, -0.5)
    assert expansion_potential(np.array([0.0]), shifted)[0] == pytest.approx(0.0, abs=1e-15)


def test_potential_matches_quadrature(expansion):
    from scipy.integrate import quad
    from controllers import expansion_torque
    params = (np.asarray(expansion.centers), np.asarray(expansion.weights),
              expansion.lengthscale, expansion.offset)
    for th in (-1.4, -0.3, 0.7, 1.5):
        integral, _ = quad(lambda s: float(expansion_torque(np.array(s), *params)), 0.0, th)
        assert erf_potential(np.array(th), *params) == pytest.approx(-integral, abs=1e-9)


def test_lower_bound_holds_on_range(expansion):
    th = np.linspace(-1.5, 1.5, 3001)
    U = expansion_potential(th, expansion)
    lb = potential_lower_bound(expansion, theta_max=1.5)
    assert np.all(U >= lb)
    assert np.isfinite(lb)


def test_paper_formula_as_printed_is_not_an_antiderivative(expansion):
    c, w, l = np.asarray(expansion.centers), np.asarray(expansion.weights), 0.42
    sigma_y = 1.0
    th = np.linspace(-1.2, 1.2, 101)
    h = 1e-5
    dE = (paper_potential_as_printed(th + h, c, w, l, sigma_y)
          - paper_potential_as_printed(th - h, c, w, l, sigma_y)) / (2 * h)
    # the paper's own kernel convention: sigma_y exp(-(x - x_i)^2 / l^2)
    K_t_w = (sigma_y * np.exp(-((th[:, None] - c) ** 2) / l ** 2)) @ w
    assert np.max(np.abs(dE - K_t_w)) > 0.1
    # single centre: dE/dx vanishes at the centre where the kernel is at its peak
    one = np.array([0.0])
    dE0 = (paper_potential_as_printed(np.array(h), one, np.ones(1), l, 1.0)
           - paper_potential_as_printed(np.array(-h), one, np.ones(1), l, 1.0)) / (2 * h)
    assert abs(float(dE0[()])) < 1e-6


def test_controllers_load_neither_the_gp_nor_mujoco():
    """At run time, too (docs/design.md section 6): importing the controllers loads, of
    learning, only the structures it hands on (the potential, the rigid-body basis, the
    errors), and neither the GP (learning.gp.regressor) nor MuJoCo nor the testbed."""
    import subprocess
    import sys
    code = ("import sys, controllers; "
            "ok = {'learning', 'learning.potential', 'learning.rigid_body', 'learning.errors'}; "
            "bad = [m for m in sys.modules if (m.split('.')[0] == 'learning' and m not in ok) "
            "or m.split('.')[0] in ('mujoco', 'testbed')]; "
            "print(bad); sys.exit(1 if bad else 0)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
