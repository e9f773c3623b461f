"""learning/gp/linalg.py: the LAPACK calls without scipy's wrappers give scipy's numbers."""
import numpy as np
import pytest
from scipy.linalg import cho_solve, cholesky

from learning.gp.linalg import cho_solve_lower, cholesky_lower


def test_same_numbers_as_scipy_bit_for_bit():
    rng = np.random.default_rng(0)
    for n in (1, 7, 100, 331):
        A = rng.normal(size=(n, n))
        K = A @ A.T + n * np.eye(n)
        L = cholesky_lower(K)
        assert np.array_equal(L, cholesky(K, lower=True, check_finite=False))
        assert np.allclose(L @ L.T, K) and not np.any(np.triu(L, 1))
        b = rng.normal(size=n)
        assert np.array_equal(cho_solve_lower(L, b), cho_solve((L, True), b, check_finite=False))


def test_not_positive_definite_is_a_linalg_error():
    with pytest.raises(np.linalg.LinAlgError, match="not positive definite"):
        cholesky_lower(np.array([[1.0, 2.0], [2.0, 1.0]]))
