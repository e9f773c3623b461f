"""The rendering and port-energy metrics on planted signals with a closed-form answer (issue 22,
tools/mutants.py on controllers/evaluation.py; its other tests are scenario runs of minutes).
Each test names the defects it kills."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from controllers.evaluation import port_energy_check, rendered_stiffness, rms_over


def test_rms_over_the_masked_samples_and_its_refusals():
    """Kills slips in rms_over (the mask ignored or inverted, mean of squares without the root,
    the shape check's `or` made `and`): sqrt((9 + 16) / 2), and a mask of another shape or with
    no true sample is refused."""
    assert rms_over(np.array([3.0, -4.0, 100.0]), np.array([True, True, False])) == pytest.approx(math.sqrt(12.5))
    for x, m in ((np.ones(3), np.ones(2, bool)), (np.ones(3), np.zeros(3, bool)), (np.ones(2), np.zeros(3, bool))):
        with pytest.raises(ValueError, match="same-shape mask"):
            rms_over(x, m)


def _hysteresis(K_up=3.0, K_down=2.0, band=0.1, theta_0=0.2):
    """A triangle sweep of +-0.5 rad about theta_0 with tau_ext = K_up x + band going up and
    K_down x - band coming down, and a stick segment (|theta_dot| < 0.02) of junk torque."""
    t = np.linspace(0.0, 4.0, 4001)
    x = 0.5 * (2.0 / np.pi) * np.arcsin(np.sin(np.pi * t))  # triangle, +-0.5 rad, 1 rad/s
    v = np.gradient(x, t)
    tau = np.where(v > 0, K_up * x + band, K_down * x - band)
    stick = slice(1000, 1040)
    v[stick], tau[stick] = 0.01, 7.0  # slow samples: left out of both fits
    return x + theta_0, tau, v


def test_rendered_stiffness_fits_each_branch_apart():
    """Kills slips in rendered_stiffness: the branches' speed tests (> min_speed, < -min_speed),
    their fits swapped or offset-shifted, the average of the slopes (0.5 (su + sd)), the error
    (slope - K), the RMS line error over the used samples about theta_0, and the result made
    mutable."""
    theta, tau, v = _hysteresis()
    r = rendered_stiffness(theta, tau, v, K_ideal=2.4, theta_0=0.2)
    assert r.slope_up == pytest.approx(3.0, abs=1e-6) and r.slope_down == pytest.approx(2.0, abs=1e-6)
    assert r.offset_up == pytest.approx(0.1, abs=1e-6) and r.offset_down == pytest.approx(-0.1, abs=1e-6)
    assert r.slope == pytest.approx(2.5, abs=1e-6) and r.error == pytest.approx(0.1, abs=1e-6)
    assert r.K_ideal == 2.4
    assert r.rms_line_error == pytest.approx(float(np.sqrt(np.mean((tau - 2.4 * (theta - 0.2)) ** 2))), rel=1e-12)
    use = np.ones(len(theta), bool)
    use[:2000] = False
    r2 = rendered_stiffness(theta, tau, v, K_ideal=2.4, theta_0=0.2, use=use)
    assert r2.rms_line_error == pytest.approx(rms_over(tau - 2.4 * (theta - 0.2), use), rel=1e-12)
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.slope = 0.0


def test_rendered_stiffness_refuses_a_branch_it_cannot_fit():
    """Kills the refusal's bounds (fewer than 10 samples, a branch spanning under 0.1 rad) slipped,
    or its `or` made `and`."""
    theta, tau, v = _hysteresis()
    with pytest.raises(ValueError, match="too few moving samples"):
        rendered_stiffness(theta, tau, np.abs(v), K_ideal=2.0, theta_0=0.2)  # no downward branch
    small = (theta - 0.2) * 0.15 + 0.2  # each branch spans 0.15 rad: fits
    assert rendered_stiffness(small, tau, v, K_ideal=2.0, theta_0=0.2).slope_up > 0
    tiny = (theta - 0.2) * 0.09 + 0.2  # 0.09 rad: refused
    with pytest.raises(ValueError, match="too few moving samples"):
        rendered_stiffness(tiny, tau, v, K_ideal=2.0, theta_0=0.2)
    up = np.flatnonzero(v > 0.02)[:900:90]  # 10 upward samples spread over 0.8 rad: fitted
    use = np.zeros(len(theta), bool)
    use[up] = True
    use[np.flatnonzero(v < -0.02)] = True
    assert rendered_stiffness(theta, tau, v, K_ideal=2.0, theta_0=0.2, use=use).slope_up == pytest.approx(3.0)
    use[up[0]] = False  # 9: refused
    with pytest.raises(ValueError, match="too few moving samples"):
        rendered_stiffness(theta, tau, v, K_ideal=2.0, theta_0=0.2, use=use)
    # a branch spanning exactly 0.1 rad (0 to 0.1, both exact) is fitted: the bound is "under 0.1"
    x = np.concatenate([np.linspace(0.0, 0.1, 50), np.linspace(0.1, 0.0, 50)])
    vx = np.concatenate([np.full(50, 1.0), np.full(50, -1.0)])
    assert rendered_stiffness(x, 2.0 * x, vx, K_ideal=2.0).slope == pytest.approx(2.0)


def test_samples_at_exactly_min_speed_are_left_out_on_both_branches():
    """Kills the downward branch's `theta_dot < -min_speed` made `<=`: the upward one keeps only
    samples faster than min_speed (`>`), so a sample at exactly -min_speed is left out as one at
    +min_speed is; planted junk torque at exactly +-0.02 rad/s leaves both fits exact."""
    theta, tau, v = _hysteresis()
    junk = np.arange(3000, 3200)
    v, tau = v.copy(), tau.copy()
    v[junk[:100]], v[junk[100:]] = 0.02, -0.02
    tau[junk] = 9.0
    r = rendered_stiffness(theta, tau, v, K_ideal=2.4, theta_0=0.2)
    assert r.slope_up == pytest.approx(3.0, abs=1e-6) and r.slope_down == pytest.approx(2.0, abs=1e-6)


def test_port_energy_of_planted_lossless_and_active_runs():
    """Kills slips in port_energy_check's storage (the potential or the extra storage dropped,
    added with the wrong sign), its margin E - (S - S(0)), and the actuator's power tau_s
    theta_dot: tau_ext = 1 N m at 1 rad/s supplies E = t; a physical energy of t/2 plus a
    potential of t/4 and a tank of t/4 stores exactly that (margin 0, passive at tol 1e-9), a
    storage of 2 t is active by t."""
    t = np.linspace(0.0, 2.0, 201)
    one = np.ones_like(t)
    r = port_energy_check(t, one, one, 0.5 * t, 0.25 * t, 3.0 * one, tol=1e-9, extra_storage=0.25 * t)
    np.testing.assert_allclose(r.energy, t, atol=1e-12)
    np.testing.assert_allclose(r.storage, t, atol=1e-12)
    np.testing.assert_allclose(r.margin, 0.0, atol=1e-12)
    np.testing.assert_allclose(r.power, 1.0) and np.testing.assert_allclose(r.actuator_power, 3.0)
    np.testing.assert_allclose(r.actuator_energy, 3.0 * t, atol=1e-12)
    assert r.verdict.passive and r.interval.passive and r.strict.passive
    active = port_energy_check(t, one, one, 2.0 * t, None, one, tol=1e-9)
    np.testing.assert_allclose(active.margin, -t, atol=1e-12)
    assert not active.verdict.passive and not active.interval.passive
    assert active.interval.max_violation == pytest.approx(2.0, abs=1e-9)
    # output-strict with the promised damping 0.5 N m s/rad: 0.5 x 2 s of 1 (rad/s)^2 is owed
    strict = port_energy_check(t, one, one, 0.5 * t, None, one, tol=1e-9, damping=0.5)
    assert strict.interval.passive and strict.strict.max_violation == pytest.approx(0.0, abs=1e-9)
    short = port_energy_check(t, one, one, 0.6 * t, None, one, tol=1e-9, damping=0.5)
    assert short.interval.passive and not short.strict.passive
