"""A learned potential plus per-joint residuals (issue 21, item 3c): on a planted two-link
plant whose torques are a gravity gradient plus per-joint Coulomb and viscous friction, the
backfit puts gravity in the potential and friction in the residuals."""
import numpy as np
import pytest

from learning.vector_dynamics import VectorInverseDynamics

from .test_gradient_field import gravity, loop_work, potential

COULOMB, VISCOUS = np.array([0.15, 0.08]), np.array([0.05, 0.03])  # N m, N m s/rad


def friction(q_dot):
    return COULOMB * np.tanh(q_dot / 0.05) + VISCOUS * q_dot


def _data(n=300, seed=0):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-1.2, 1.2, size=(n, 2))
    q_dot = rng.uniform(-1.0, 1.0, size=(n, 2))
    tau = gravity(q) + friction(q_dot) + 0.01 * rng.standard_normal((n, 2))
    return q, q_dot, tau


@pytest.fixture(scope="module")
def fitted():
    q, q_dot, tau = _data()
    return VectorInverseDynamics().fit(q, q_dot, tau)


def test_gravity_goes_to_the_potential_and_friction_to_the_residuals(fitted):
    rng = np.random.default_rng(1)
    q, q_dot = rng.uniform(-1, 1, size=(200, 2)), rng.uniform(-0.8, 0.8, size=(200, 2))
    moving = np.all(np.abs(q_dot) > 0.2, axis=1)  # away from the friction's sign change
    assert np.sqrt(np.mean((fitted.position_part(q) - gravity(q)) ** 2)) < 0.02  # N m, of 2.4 (0.0151 measured)
    err = fitted.residual_torque(q, q_dot) - friction(q_dot)
    assert np.sqrt(np.mean(err[moving] ** 2)) < 0.02  # N m, of 0.15 (0.0150 measured)
    assert np.sqrt(np.mean((fitted.predict(q, q_dot) - gravity(q) - friction(q_dot))[moving] ** 2)) < 0.02
    dv = fitted.potential(q) - potential(q)
    assert np.ptp(dv) < 0.05  # J: V up to its constant


def test_one_round_leaves_more_friction_in_the_field_than_three(fitted):
    """The backfit is what separates them: with r = 0 the field absorbs friction's mean."""
    q, q_dot, tau = _data()
    once = VectorInverseDynamics(n_backfit=1).fit(q, q_dot, tau)
    grid = np.random.default_rng(2).uniform(-1, 1, size=(200, 2))
    e1 = np.sqrt(np.mean((once.position_part(grid) - gravity(grid)) ** 2))
    e3 = np.sqrt(np.mean((fitted.position_part(grid) - gravity(grid)) ** 2))
    assert e3 < 0.9 * e1  # 0.0148 against 0.0173 on this grid


def test_the_position_part_does_no_work_around_loops(fitted):
    assert abs(loop_work(fitted.position_part, radius=0.6)) <= 1e-9


def test_bad_shapes_are_refused():
    with pytest.raises(ValueError, match="one shape"):
        VectorInverseDynamics().fit(np.zeros((5, 2)), np.zeros((5, 1)), np.zeros((5, 2)))
    with pytest.raises(ValueError, match="n_backfit"):
        VectorInverseDynamics(n_backfit=0)
    with pytest.raises(RuntimeError, match="call fit"):
        VectorInverseDynamics().predict(np.zeros((1, 2)), np.zeros((1, 2)))
