"""potential_lower_bound against the potential's true minimum on a dense grid (issue 22:
a factor 2 dropped from the bound survived)."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from learning.potential import erf_potential, potential_lower_bound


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


GOOD = dict(centers=[0.1, -0.4], weights=[0.3, -0.2], lengthscale=0.5, offset=0.05)


@pytest.mark.parametrize("field, value", [
    ("centers", [np.nan, 0.0]), ("centers", [0.0, np.inf]), ("weights", [np.nan, 0.0]), ("weights", [0.0, -np.inf]),
    ("offset", np.nan), ("offset", np.inf),
    ("lengthscale", 0.0), ("lengthscale", -0.5), ("lengthscale", np.inf), ("lengthscale", np.nan),
])
def test_each_bad_field_alone_is_refused(field, value):
    from learning.errors import ExpansionMismatchError
    from learning.potential import validate_expansion
    validate_expansion(_exp(**GOOD))  # the others are fine
    with pytest.raises(ExpansionMismatchError):
        validate_expansion(_exp(**(GOOD | {field: value})))


@pytest.mark.parametrize("lengthscale", [0.5, 1e-3, 3.0])
def test_any_positive_lengthscale_is_accepted(lengthscale):
    from learning.potential import validate_expansion
    assert validate_expansion(_exp(**(GOOD | {"lengthscale": lengthscale})))[2] == lengthscale


def test_the_bound_at_zero_range_and_its_refusals():
    """theta_max = 0: U(0) = 0, the bound -sum |w| l sqrt(2 pi) (the offset term vanishes)."""
    from learning.errors import ExpansionMismatchError
    e = _exp(**GOOD)
    assert potential_lower_bound(e, 0.0) == pytest.approx(-0.5 * 0.5 * np.sqrt(2 * np.pi), rel=1e-12)
    assert potential_lower_bound(e, 0.5) == pytest.approx(-0.05 * 0.5 - 0.5 * 0.5 * np.sqrt(2 * np.pi), rel=1e-12)
    for bad in (-0.5, -1e-9, np.inf, np.nan):
        with pytest.raises(ExpansionMismatchError, match="theta_max"):
            potential_lower_bound(e, bad)


def test_paper_potential_is_the_printed_formula_and_flat_at_its_centres():
    """Paper Sec. VI as printed: E_i(x) = sqrt(2 pi) / sigma_y l^2 erf(-(x - x_i)^2 / (l^2 sqrt 2)),
    evaluated here term by term with math.erf; each term is even about x_i (dE/dx = 0 there)."""
    import math

    from learning.potential import paper_potential_as_printed
    c, w, l, sy = np.array([0.2, -0.7]), np.array([0.9, -0.4]), 0.3, 1.7
    x = np.array([-1.0, -0.7, 0.0, 0.2, 0.65])
    expected = [sum(wi * math.sqrt(2 * math.pi) / sy * l ** 2 * math.erf(-(xx - ci) ** 2 / (l ** 2 * math.sqrt(2)))
                    for ci, wi in zip(c, w)) for xx in x]
    np.testing.assert_allclose(paper_potential_as_printed(x, c, w, l, sy), expected, rtol=1e-13)
    one = paper_potential_as_printed(np.array([0.2 - 1e-4, 0.2 + 1e-4]), c[:1], w[:1], l, sy)
    assert one[0] == pytest.approx(one[1], rel=1e-12)  # even about its centre
