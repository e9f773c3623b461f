"""LoadFriction against docs/design.md's law (issue 22, tools/mutants.py on testbed/friction.py).

f_c(theta) = c0 + c1 |m g r sin theta| (0.05 + 0.15 |m g r sin theta| N m), a static level
static_ratio f_c (1.3) at rest decaying to f_c with the Stribeck curve exp(-(v / v_s)^2),
v_s = 0.1 rad/s.  Each test names the planted defects it kills."""
import math

import pytest

from testbed.friction import LoadFriction

LAW = LoadFriction(c0=0.05, mgr=0.7)  # the documented c1, static_ratio, v_stribeck defaults


def test_the_documented_defaults():
    """Kills a changed default c1 (0.15), static_ratio (1.3) or v_stribeck (0.1 rad/s): docs/design.md
    section 2 states all three; c0 and mgr default to the model's (None)."""
    f = LoadFriction()
    assert (f.c0, f.c1, f.mgr, f.static_ratio, f.v_stribeck) == (None, 0.15, None, 1.3, 0.1)


@pytest.mark.parametrize("theta", [0.0, 0.4, -1.1, 2.5, -3.0])
def test_coulomb_level_is_c0_plus_c1_times_the_gravity_load(theta):
    """Kills + / - or * / / slips in f_c, abs() dropped (negative theta, theta past pi/2 would
    lower the level) and the sin taken of another angle."""
    expected = 0.05 + 0.15 * abs(0.7 * math.sin(theta))
    assert LAW.coulomb(theta) == pytest.approx(expected, rel=1e-14)


@pytest.mark.parametrize("theta", [0.3, -2.0])
def test_the_stribeck_curve_at_rest_at_the_stribeck_speed_and_fast(theta):
    """Kills the static level off (1.0 + (ratio - 1) ... sign or factor slips), v = theta_dot * v_s
    instead of / v_s, exp(-v v) as exp(+v v) or exp(-v / v), and a level that depends on the
    direction of motion: f(0) = 1.3 f_c, f(v_s) = f_c (1 + 0.3 / e), f(+-10 v_s) = f_c."""
    fc = LAW.coulomb(theta)
    assert LAW.level(theta, 0.0) == pytest.approx(1.3 * fc, rel=1e-14)
    for v in (0.1, -0.1):
        assert LAW.level(theta, v) == pytest.approx(fc * (1.0 + 0.3 * math.exp(-1.0)), rel=1e-14)
    for v in (0.05, -0.05):
        assert LAW.level(theta, v) == pytest.approx(fc * (1.0 + 0.3 * math.exp(-0.25)), rel=1e-14)
    for v in (1.0, -1.0):
        assert LAW.level(theta, v) == pytest.approx(fc, rel=1e-12)


def test_resolved_fills_only_what_the_law_left_to_the_model():
    """Kills resolved() taking the model's value over a given one, or the two swapped."""
    r = LoadFriction().resolved(c0=0.05, mgr=0.7)
    assert (r.c0, r.mgr) == (0.05, 0.7)
    given = LoadFriction(c0=0.2, mgr=1.5).resolved(c0=0.05, mgr=0.7)
    assert (given.c0, given.mgr) == (0.2, 1.5)
    assert LoadFriction(c0=0.2).resolved(c0=0.05, mgr=0.7).mgr == 0.7


@pytest.mark.parametrize("missing", [dict(mgr=0.7), dict(c0=0.05), {}])
def test_an_unresolved_law_refuses_to_evaluate(missing):
    """Kills the resolution check dropped (or 'or' made 'and'): a law without c0 or mgr names the fix."""
    f = LoadFriction(**missing)
    for call in (lambda: f.coulomb(0.3), lambda: f.level(0.3, 0.0)):
        with pytest.raises(ValueError, match="rig.config.friction"):
            call()


def test_the_refusals_and_their_boundaries():
    """Kills `not value > 0` made `>= 0`, the c1 == 0 exemption dropped or widened to other
    fields, and `static_ratio < 1` made `<= 1`: 0 is refused for c0, mgr and v_stribeck, allowed
    for c1; static_ratio 1 (no Stribeck rise) is allowed, 0.99 refused."""
    for name in ("c0", "mgr", "v_stribeck"):
        for bad in (0.0, -0.1):
            with pytest.raises(ValueError, match=f"LoadFriction.{name} must be positive"):
                LoadFriction(**{name: bad})
    with pytest.raises(ValueError, match="LoadFriction.c1 must be positive"):
        LoadFriction(c1=-0.1)
    assert LoadFriction(c0=0.05, mgr=0.7, c1=0.0).coulomb(1.0) == 0.05
    flat = LoadFriction(c0=0.05, mgr=0.7, static_ratio=1.0)
    assert flat.level(0.5, 0.0) == flat.coulomb(0.5)
    with pytest.raises(ValueError, match="static_ratio must be >= 1"):
        LoadFriction(static_ratio=0.99)
