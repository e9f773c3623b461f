"""The speed paths of the exact GP (issue 18) against the straightforward computation, bit for bit.

``learning.gp.packed.marginal_packed`` (the refits' marginal likelihood with each pair's kernel
once) against ``learning.gp.objective.objective(..., "marginal", ...)``; ``kernels.se_ard_self``
(exp on the pairs) against ``kernels.se_ard``; the in-place Cholesky of ``GaussianProcess`` against
scipy's on a copy of the Gram; ``block_leave_out._window_blocks`` (blocks by flat index) against
fancy indexing with explicit identity rows.  Equality, not closeness: the optimiser's iterates and
the SEM's labels depend on every bit.
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import cholesky

from learning.gp.block_leave_out import _window_blocks
from learning.gp.kernels import pairwise_sq_diffs, se_ard, se_ard_self
from learning.gp.leave_out import window_exclusions
from learning.gp.objective import objective
from learning.gp.packed import marginal_packed
from learning.gp.regressor import CholeskyError, GaussianProcess


class _Factor:
    """The regressor's jitter policy, counting its calls."""

    def __init__(self):
        self.gp, self.calls = GaussianProcess(), 0

    def __call__(self, K):
        self.calls += 1
        return self.gp._factor(K)


@pytest.mark.parametrize("n", [2, 3, 17, 64, 100, 151])
def test_marginal_packed_is_the_objective_bit_for_bit(n):
    rng = np.random.default_rng(n)
    for d in (1, 4):
        X = rng.standard_normal((n, d))
        y = rng.standard_normal(n)
        D = pairwise_sq_diffs(X)
        for _ in range(4):
            p = np.concatenate([rng.uniform(-1.5, 1.5, d), rng.uniform(-1, 1, 1), rng.uniform(-4, 0, 1)])
            v0, g0 = objective(p, X, y, "marginal", True, D, _Factor())
            v1, g1 = marginal_packed(p, y, D, _Factor())
            assert v1 == v0
            assert np.array_equal(g1, g0)


def test_marginal_packed_is_not_a_copy_of_a_fixed_answer():
    """A planted change (another sigma_n) changes value and gradient: the equality above is not vacuous."""
    rng = np.random.default_rng(0)
    X, y = rng.standard_normal((30, 3)), rng.standard_normal(30)
    D = pairwise_sq_diffs(X)
    p = np.array([0.1, -0.2, 0.3, 0.0, -2.0])
    q = p.copy()
    q[-1] = -2.1
    (v0, g0), (v1, g1) = marginal_packed(p, y, D, _Factor()), marginal_packed(q, y, D, _Factor())
    assert v0 != v1 and not np.allclose(g0, g1)


def test_marginal_packed_jitter_policy_as_the_objective():
    """Duplicated inputs with a tiny sigma_n: plain Cholesky fails, the regressor's jitter policy
    runs on the full K, and the result is the objective's, bit for bit."""
    rng = np.random.default_rng(3)
    X = np.repeat(rng.standard_normal((10, 2)), 3, axis=0)
    y = rng.standard_normal(30)
    D = pairwise_sq_diffs(X)
    p = np.array([0.5, 0.5, 0.0, -20.0])
    f = _Factor()
    v1, g1 = marginal_packed(p, y, D, f)
    assert f.calls == 1  # the plain attempt failed: the policy was asked
    v0, g0 = objective(p, X, y, "marginal", True, D, _Factor())
    assert v1 == v0 and np.array_equal(g1, g0)
    with pytest.raises(CholeskyError):
        marginal_packed(p, y, D, GaussianProcess(jitter=False)._factor)


@pytest.mark.parametrize("n", [1, 2, 5, 90, 301])
def test_se_ard_self_is_se_ard(n):
    rng = np.random.default_rng(n)
    A = rng.standard_normal((n, 4))
    ls = rng.uniform(0.3, 3.0, 4)
    assert np.array_equal(se_ard_self(A, ls, 1.7), se_ard(A, A, ls, 1.7))


@pytest.mark.parametrize("n", [5, 120, 400])
def test_gp_factor_in_place_is_scipys_on_a_copy(n):
    rng = np.random.default_rng(n)
    X = rng.standard_normal((n, 3))
    y = np.sin(X[:, 0]) + 0.1 * rng.standard_normal(n)
    gp = GaussianProcess(lengthscale=[0.7, 1.1, 2.0], sigma_y=1.2, sigma_n=0.1, optimizer=None).fit(X, y)
    K = se_ard(gp._Xs, gp._Xs, gp.lengthscale_, gp.sigma_y_)
    K.flat[:: n + 1] += gp.sigma_n_ ** 2
    assert gp.jitter_ == 0.0
    assert np.array_equal(gp.L_, cholesky(K, lower=True))


def test_gp_factor_in_place_falls_back_to_the_jitter_policy():
    """Duplicates and a tiny sigma_n: the in-place attempt fails and the policy factorises a fresh K."""
    rng = np.random.default_rng(1)
    X = np.repeat(rng.standard_normal((8, 2)), 4, axis=0)
    gp = GaussianProcess(lengthscale=[1.0, 1.0], sigma_y=1.0, sigma_n=1e-10, optimizer=None).fit(X, rng.standard_normal(32))
    K = se_ard(gp._Xs, gp._Xs, gp.lengthscale_, gp.sigma_y_)
    K.flat[:: 33] += gp.sigma_n_ ** 2
    assert gp.jitter_ > 0.0
    assert np.array_equal(gp.L_, GaussianProcess()._factor(K)[0])


def _blocks_straightforward(P, ex):
    valid = ex >= 0
    idx = np.where(valid, ex, 0)
    M = P[idx[:, :, None], idx[:, None, :]]
    vv = valid[:, :, None] & valid[:, None, :]
    eye = np.broadcast_to(np.eye(ex.shape[1], dtype=bool), M.shape)
    return np.where(vv, M, eye.astype(float)), valid, idx


@pytest.mark.parametrize("window", [1, 5])
def test_window_blocks_as_fancy_indexing(window):
    rng = np.random.default_rng(window)
    nominal = rng.random(200) > 0.3
    ex = window_exclusions(nominal, window)
    m = int(nominal.sum())
    A = rng.standard_normal((m, m))
    P = A @ A.T
    for got, want in zip(_window_blocks(P, ex), _blocks_straightforward(P, ex)):
        assert np.array_equal(got, want)
