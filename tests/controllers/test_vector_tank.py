"""The energy tank for an n-joint residual (issue 21, item 4), on the planted two-joint
plant of test_vector_impedance: a curl residual that makes energy is caught unguarded,
passes in the tank (storage + tank level), and a tank that forgets to book is caught."""
import numpy as np
import pytest

from controllers import GainError, JointImpedance, PotentialFeedforward, VectorEnergyTank

from .test_vector_impedance import _Gravity, _curl, drive, verdict

GAINS = dict(K=np.diag([2.0, 1.0]), B=np.diag([0.05, 0.05]), theta_0=[0.0, 0.0])
DT = 2e-4


def _tanked(capacity=0.05):
    return VectorEnergyTank(PotentialFeedforward(_Gravity()), _curl(1.0), dt=DT, capacity=capacity)


def test_the_curl_residual_is_active_alone_and_passive_in_the_tank():
    bare = JointImpedance(**GAINS, feedforward=lambda q, v: PotentialFeedforward(_Gravity())(q, v) + _curl(1.0)(q, v))
    bare.total_potential = lambda Q: bare.potential(Q) + PotentialFeedforward(_Gravity()).potential(Q)
    assert not verdict(bare, drive(bare, dt=DT)).passive

    tank = _tanked()
    law = JointImpedance(**GAINS, feedforward=tank)
    run = drive(law, dt=DT)
    h = tank.history()
    v = verdict(law, run, extra_storage=h.tank)
    assert v.passive, v
    assert h.tank.min() >= -5e-3  # J: the drain keeps it near 0
    assert 0.05 < h.scale.mean() < 1.0  # some of the residual gets through, not all


class _NeverBooks(VectorEnergyTank):
    """A planted defect: the last step's residual work is never taken out of the tank."""

    def __call__(self, theta, theta_dot):
        self._last = None
        return super().__call__(theta, theta_dot)


def test_a_tank_that_never_books_its_spending_is_caught():
    tank = _NeverBooks(PotentialFeedforward(_Gravity()), _curl(1.0), dt=DT, capacity=0.05)
    law = JointImpedance(**GAINS, feedforward=tank)
    assert not verdict(law, drive(law, dt=DT), extra_storage=tank.history().tank).passive


def test_the_tank_refuses_a_position_part_without_potential_and_bad_numbers():
    with pytest.raises(GainError, match="potential"):
        VectorEnergyTank(_curl(1.0), _curl(1.0), dt=DT)
    with pytest.raises(GainError, match="capacity"):
        VectorEnergyTank(PotentialFeedforward(_Gravity()), _curl(1.0), dt=DT, capacity=-1.0)
