"""The two LAPACK calls of the GP's hot loop, without scipy.linalg's wrappers.

``scipy.linalg.cholesky(K, lower=True)`` and ``cho_solve((L, True), b)`` reach LAPACK's
dpotrf / dpotrs through a batch dispatcher, ``asarray`` and shape checks.  The GP's
objective (learning/gp/regressor.py) runs them about 700 times per SEM fit at n = 100, where that
overhead cost about as much as the factorisation (cProfile, benchmarks/bench_classify_rig.py,
issue 18).  Same routines, same arguments as scipy passes: the same numbers, bit for bit.
"""
from __future__ import annotations

import numpy as np
from scipy.linalg.lapack import dpotrf, dpotri, dpotrs

__all__ = ["cholesky_lower", "cho_solve_lower", "inverse_from_cholesky"]


def cholesky_lower(K: np.ndarray, overwrite: bool = False) -> np.ndarray:
    """Lower Cholesky factor of the square float64 matrix ``K`` (dpotrf, the upper
    triangle zeroed); ``numpy.linalg.LinAlgError`` when K is not positive definite.
    ``overwrite``: a Fortran-ordered K is factorised in place (spoiled on failure)."""
    L, info = dpotrf(K, lower=1, clean=1, overwrite_a=int(overwrite))
    if info > 0:
        raise np.linalg.LinAlgError(f"{info}-th leading minor of the array is not positive definite")
    if info < 0:
        raise ValueError(f"LAPACK dpotrf: illegal value in argument {-info}")
    return L


def cho_solve_lower(L: np.ndarray, b: np.ndarray) -> np.ndarray:
    """K^-1 b from the lower Cholesky factor ``L`` of K (dpotrs)."""
    x, info = dpotrs(L, b, lower=1)
    if info != 0:
        raise ValueError(f"LAPACK dpotrs: illegal value in argument {-info}")
    return x


def inverse_from_cholesky(L: np.ndarray) -> np.ndarray:
    """K^-1 from its lower Cholesky factor (LAPACK dpotri), symmetrised."""
    inv, info = dpotri(L, lower=1)
    if info != 0:
        raise np.linalg.LinAlgError(
            f"LAPACK dpotri failed (info={info}); the kernel matrix is singular: "
            "raise sigma_n or remove duplicate samples"
        )
    # dpotri fills the lower triangle; the input's strict upper triangle is 0
    full = inv + inv.T
    full.flat[:: full.shape[0] + 1] *= 0.5
    return full
