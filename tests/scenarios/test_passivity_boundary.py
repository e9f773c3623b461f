"""The dissipation inequality over every interval flips where linear theory says the
loop turns active.

Impedance K_imp = 3.5, B_imp = 0.1 on a load with 0.01 N m s/rad viscous friction,
plus a feedforward beta_hat theta_dot: the net damping B_imp + 0.01 - beta_hat changes
sign at beta_hat = 0.11 N m s/rad.  Same strikes on both sides of it.
"""
import numpy as np
import pytest

from controllers import ViscousOvercompensation
from scenarios.protocols.passivity import TOL, simulate_passivity
from testbed import Rig, random_strikes


@pytest.fixture(scope="module")
def strikes():
    return random_strikes(12.0, np.random.default_rng(11), n=8)


@pytest.mark.parametrize("beta_hat, passive", [(0.08, True), (0.14, False)])
def test_verdict_at_the_damping_boundary(strikes, beta_hat, passive):
    pe = simulate_passivity(Rig(), ViscousOvercompensation(beta_hat), 12.0, strikes=strikes).energy
    assert pe.interval.passive is passive
    assert pe.verdict.passive is passive  # the t = 0 form agrees here: the injection grows without bound
    if passive:
        assert pe.interval.max_violation < TOL / 10  # not a near miss
    else:
        assert pe.interval.max_violation > 10 * TOL
