"""Feedforward implementations, the registry and its errors."""
import math

import numpy as np
import pytest

from controllers import (FEEDFORWARD_NAMES, AnalyticGravity, CoulombOvercompensation, ExpansionMismatchError,
                         FeatureMismatchError, GPFeedforward, NoFeedforward,
                         UnknownFeedforwardError, ViscousOvercompensation,
                         evaluate_feedforward, make_feedforward)

from .conftest import Expansion, expansion_predictor


def test_names_and_protocol(expansion):
    ffs = [NoFeedforward(), AnalyticGravity(0.7), ViscousOvercompensation(), CoulombOvercompensation(0.7, 0.2),
           GPFeedforward(expansion_predictor(expansion, 3), 3, expansion=expansion),
           GPFeedforward(expansion_predictor(expansion, 4), 4, use_sgn=True, expansion=expansion)]
    assert sorted(f.name for f in ffs) == sorted(FEEDFORWARD_NAMES)
    for f in ffs:  # the 1 kHz path works in plain floats and math, not numpy scalars
        assert type(f(0.3, 0.1)) is float and type(f.position_part(0.3)) is float, f.name


@pytest.mark.parametrize("which", ["none", "analytic", "viscous", "coulomb", "gp", "gp-sgn"])
def test_position_part_has_the_potential_and_the_rest_is_residual(expansion, which):
    """tau_ff = p(theta) + r: -dU/dtheta = p at 41 angles; r = 0 exactly when has_residual is False,
    and r != 0 somewhere when it is True."""
    ff = {"none": NoFeedforward(), "analytic": AnalyticGravity(0.7), "viscous": ViscousOvercompensation(0.3),
          "coulomb": CoulombOvercompensation(0.7, 0.2),
          "gp": GPFeedforward(expansion_predictor(expansion, 3), 3, expansion=expansion),
          "gp-sgn": GPFeedforward(lambda x, f=expansion_predictor(expansion, 4): f(x) + 0.1 * x[3], 4,
                                  use_sgn=True, expansion=expansion)}[which]  # a 0.1 N m Coulomb band
    th = np.linspace(-1.5, 1.5, 41)
    h = 1e-5
    dU = (ff.potential(th + h) - ff.potential(th - h)) / (2 * h)
    p = np.array([ff.position_part(float(x)) for x in th])
    np.testing.assert_allclose(-dU, p, atol=1e-7)
    r = np.array([[ff(float(x), v) - ff.position_part(float(x)) for v in (-1.0, -0.01, 0.0, 0.5)] for x in th])
    if ff.has_residual:
        assert np.max(np.abs(r)) > 1e-3
        assert np.all(r[:, 1:3] == 0.0) or which == "viscous"  # nothing inside the sgn deadband
    else:
        assert np.all(r == 0.0)


def test_coulomb_overcompensation_injects_c_per_rad():
    ff = CoulombOvercompensation(0.716, c=0.2)
    for v in (-2.0, -0.1, 0.3, 1.0):
        assert (ff(0.4, v) - ff.position_part(0.4)) * v == pytest.approx(0.2 * abs(v))
    assert ff(0.4, 0.01) == ff.position_part(0.4) == pytest.approx(0.716 * math.sin(0.4))


def test_analytic_gravity_value_and_potential():
    ff = AnalyticGravity(mgr=0.716, mass_error=0.10)
    assert ff(0.5, 3.0) == pytest.approx(1.1 * 0.716 * math.sin(0.5))
    th = np.linspace(-1.5, 1.5, 41)
    h = 1e-5
    dU = (ff.potential(th + h) - ff.potential(th - h)) / (2 * h)
    np.testing.assert_allclose(dU, -evaluate_feedforward(ff, th), atol=1e-8)
    assert ff.potential(np.array(0.0)) == 0.0


def test_viscous_overcompensation_injects_power():
    ff = ViscousOvercompensation()
    assert ff.beta_hat == 0.4
    assert ff.has_residual and ff.position_part(0.7) == 0.0
    for v in (-2.0, -0.1, 0.3, 1.0):
        assert ff(0.2, v) * v > 0.0


def test_gp_position_only_ignores_velocity(expansion):
    ff = GPFeedforward(expansion_predictor(expansion, 3), 3, expansion=expansion)
    assert ff.name == "gp"
    assert ff(0.3, 5.0) == ff(0.3, -5.0) == ff(0.3, 0.0)
    assert ff.potential is not None


def test_gp_sgn_feature_with_deadband(expansion):
    seen = []
    ff = GPFeedforward(expansion_predictor(expansion, 4, seen), 4, use_sgn=True,
                       sgn_deadband=0.02)
    assert ff.name == "gp-sgn"
    for v in (0.5, -0.5, 0.01, -0.019, 0.0, 0.021, -0.03):
        ff(0.1, v)
    assert seen == [1.0, -1.0, 0.0, 0.0, 0.0, 1.0, -1.0]
    assert ff.potential is None and ff.has_residual  # built without an expansion: no potential


def test_gp_reuses_buffer(expansion):
    ids = set()
    base = expansion_predictor(expansion, 3)

    def predict_one(x):
        ids.add(id(x))
        return base(x)

    ff = GPFeedforward(predict_one, 3)
    for th in np.linspace(-1, 1, 10):
        ff(float(th), 0.0)
    assert len(ids) == 1


def test_feature_count_mismatch_errors(expansion):
    with pytest.raises(FeatureMismatchError, match="does not match the feedforward"):
        GPFeedforward(expansion_predictor(expansion, 4), 4, use_sgn=False)
    with pytest.raises(FeatureMismatchError, match="does not match the feedforward"):
        GPFeedforward(expansion_predictor(expansion, 3), 3, use_sgn=True)
    with pytest.raises(FeatureMismatchError, match="'gp-sgn'"):
        make_feedforward("gp", predict_one=lambda x: 0.0, n_features=4)
    with pytest.raises(FeatureMismatchError, match="integer"):
        GPFeedforward(lambda x: 0.0, 3.5)
    with pytest.raises(FeatureMismatchError, match="callable"):
        GPFeedforward(None, 3)


def test_expansion_must_reproduce_the_predictor(expansion):
    wrong = Expansion(expansion.centers, expansion.weights * 1.01, expansion.lengthscale,
                      expansion.offset)
    with pytest.raises(ExpansionMismatchError, match="does not reproduce"):
        GPFeedforward(expansion_predictor(expansion, 3), 3, expansion=wrong)
    # opting out is possible, explicitly
    GPFeedforward(expansion_predictor(expansion, 3), 3, expansion=wrong,
                  check_expansion=False)
    with pytest.raises(ExpansionMismatchError, match="lacks attribute"):
        GPFeedforward(expansion_predictor(expansion, 3), 3, expansion=object())


def test_registry_builds_each_name(expansion):
    assert make_feedforward("none").name == "none"
    assert make_feedforward("analytic", mgr=0.7).mass_error == 0.10
    assert make_feedforward("viscous-overcomp", beta_hat=0.3).beta_hat == 0.3
    gp = make_feedforward("gp", predict_one=expansion_predictor(expansion, 3),
                          n_features=3, expansion=expansion)
    assert gp.name == "gp" and gp.potential is not None
    gps = make_feedforward("gp-sgn", predict_one=expansion_predictor(expansion, 4),
                           n_features=4)
    assert gps.name == "gp-sgn"


def test_registry_errors_list_valid_names():
    with pytest.raises(UnknownFeedforwardError) as info:
        make_feedforward("gravity")
    msg = str(info.value)
    assert "'gravity'" in msg
    for name in FEEDFORWARD_NAMES:
        assert name in msg
    assert isinstance(info.value, ValueError)
    with pytest.raises(UnknownFeedforwardError, match="bad arguments"):
        make_feedforward("analytic", mass=0.7)
    with pytest.raises(UnknownFeedforwardError, match="use_sgn"):
        make_feedforward("gp", predict_one=lambda x: 0.0, n_features=3, use_sgn=True)


def test_tabulated_feedforward_matches_exact_gp(expansion):
    from controllers import TabulatedFeedforward

    exact = GPFeedforward(expansion_predictor(expansion, 3), 3, expansion=expansion)
    table = TabulatedFeedforward(exact)
    rng = np.random.default_rng(7)
    for th in rng.uniform(-1.99, 1.99, 500):
        assert table(float(th), 0.3) == pytest.approx(exact(float(th), 0.3), abs=1e-9)
    # outside the table: the exact feedforward, not an extrapolation
    assert table(2.5, 0.0) == exact(2.5, 0.0)
    assert table.potential is exact.potential and table.name == "gp"


def test_tabulated_gp_sgn_follows_the_sign_class(expansion):
    from controllers import TabulatedFeedforward

    base = expansion_predictor(expansion, 4)
    coulomb = 0.1  # N m per unit of the sgn feature: each class is a different function
    exact = GPFeedforward(lambda x: base(x) + coulomb * x[3], 4, use_sgn=True)
    table = TabulatedFeedforward(exact)
    for v in (-0.5, -0.01, 0.0, 0.01, 0.5):  # inside and outside the deadband
        for th in (-1.2, 0.05, 0.9):
            assert table(th, v) == pytest.approx(exact(th, v), abs=1e-9)
    assert table(0.3, 0.5) - table(0.3, -0.5) == pytest.approx(2 * coulomb, abs=1e-9)


def test_tabulated_split_is_position_part_and_residual(expansion):
    """The guard's one-lookup split equals (position_part, ff - position_part) of the exact model,
    in and outside the table."""
    from controllers import TabulatedFeedforward

    base = expansion_predictor(expansion, 4)
    exact = GPFeedforward(lambda x: base(x) + 0.1 * x[3], 4, use_sgn=True, expansion=expansion)
    table = TabulatedFeedforward(exact)
    for th in (-2.4, -1.2, 0.05, 0.9, 2.3):
        for v in (-0.5, -0.01, 0.0, 0.5):
            p, r = table.split(th, v)
            assert p == pytest.approx(exact.position_part(th), abs=1e-9)
            assert r == pytest.approx(exact(th, v) - exact.position_part(th), abs=1e-9)
            assert r == (0.0 if abs(v) <= 0.02 else r) and (abs(r) == pytest.approx(0.1, abs=1e-9) or abs(v) <= 0.02)
