"""potential_lower_bound against the potential's true minimum on a dense grid (issue 22:
a factor 2 dropped from the bound survived)."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from controllers.potential import erf_potential, potential_lower_bound


def _exp(centers, weights, lengthscale, offset):
    return SimpleNamespace(centers=np.asarray(centers, float), weights=np.asarray(weights, float),
                           lengthscale=lengthscale, offset=offset)


def test_the_bound_is_attained_by_a_narrow_bump_between_zero_and_the_range_end():
    """One kernel of width l = 0.05 rad at 1.5 rad, weight 1 N m, no offset: U falls by the
    whole Gaussian integral, w l sqrt(2 pi) = 0.1253 J, between 0 and 3 rad; the bound is exact
    in that limit, and a bound of half of it (w l sqrt(pi/2)) would lie above the minimum."""
    e = _exp([1.5], [1.0], 0.05, 0.0)
    grid = np.linspace(-3.0, 3.0, 120001)
    u_min = float(np.min(erf_potential(grid, e.centers, e.weights, e.lengthscale, e.offset)))
    assert u_min == pytest.approx(-0.05 * np.sqrt(2 * np.pi), rel=1e-9)  # closed form of the minimum
    bound = potential_lower_bound(e, 3.0)
    assert bound <= u_min + 1e-12, f"bound {bound:.4f} J lies above the potential's minimum {u_min:.4f} J"
    assert bound == pytest.approx(u_min, rel=1e-6)  # and it is tight here


def test_the_bound_holds_for_random_expansions_with_an_offset():
    rng = np.random.default_rng(22)
    grid = np.linspace(-1.5, 1.5, 30001)
    for _ in range(20):
        n = int(rng.integers(1, 12))
        e = _exp(rng.uniform(-1.5, 1.5, n), rng.normal(0.0, 1.0, n), float(rng.uniform(0.02, 0.5)),
                 float(rng.normal(0.0, 0.3)))
        u = erf_potential(grid, e.centers, e.weights, e.lengthscale, e.offset)
        assert potential_lower_bound(e, 1.5) <= u.min() + 1e-12
