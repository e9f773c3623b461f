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


class _Relay(VectorEnergyTank):
    """A planted defect: the scale of the tank before docs/arm.md section 12's fix, 1 whenever
    the residual would pay back, whatever the level (a relay on the sign of r . theta_dot)."""

    def __call__(self, theta, theta_dot):
        v = np.asarray(theta_dot, dtype=float)
        if self._last is not None:
            g, v_prev = self._last
            self.tank = min(self.tank - float(g @ (0.5 * (v_prev + v))) * self.dt, self.capacity)
        T, r = self.tank, np.asarray(self.residual(theta, theta_dot), dtype=float)
        spend = float(r @ v) * self.dt
        a = 1.0 if spend <= 0.0 or spend <= T else max(T, 0.0) / spend
        self._last = (a * r, v)
        self._log_T.append(T)
        self._log_a.append(a)
        self._log_g.append(a * r)
        return np.asarray(self.position(theta, theta_dot), dtype=float) + a * r


def test_the_scale_fades_with_the_level_on_either_sign_and_the_relay_does_not():
    """a <= T / reserve whatever the sign of the residual's work (no switching at the control
    rate with the tank empty), and horizon steps of the predicted work fit in the level."""
    steps = []
    for horizon in (1, 23):
        tank = VectorEnergyTank(PotentialFeedforward(_Gravity()), _curl(1.0), dt=DT, capacity=0.05, horizon=horizon)
        law = JointImpedance(**GAINS, feedforward=tank)
        _, _, V, _ = drive(law, dt=DT, loops=3)
        h = tank.history()
        level = np.clip(h.tank, 0.0, None)
        assert np.all(h.scale <= level / tank.reserve + 1e-12)
        work = DT * horizon * np.sum(h.applied * V, axis=1)
        ok = h.tank >= 0.0
        assert np.all(work[ok] <= h.tank[ok] + 1e-12)  # J
        steps.append(np.abs(np.diff(h.scale)).max())  # per step: the fade follows the level (0.035)
    relay = _Relay(PotentialFeedforward(_Gravity()), _curl(1.0), dt=DT, capacity=0.05)
    law = JointImpedance(**GAINS, feedforward=relay)
    drive(law, dt=DT, loops=3)
    h = relay.history()
    empty = h.tank < 0.1 * relay.reserve
    assert empty.any() and h.scale[empty].max() == 1.0  # full residual from an empty tank
    assert np.abs(np.diff(h.scale)).max() > 10 * max(steps)  # and a relay's jumps (0.54)


def test_the_tank_refuses_a_position_part_without_potential_and_bad_numbers():
    with pytest.raises(GainError, match="potential"):
        VectorEnergyTank(_curl(1.0), _curl(1.0), dt=DT)
    with pytest.raises(GainError, match="capacity"):
        VectorEnergyTank(PotentialFeedforward(_Gravity()), _curl(1.0), dt=DT, capacity=-1.0)
    with pytest.raises(GainError, match="reserve"):
        VectorEnergyTank(PotentialFeedforward(_Gravity()), _curl(1.0), dt=DT, capacity=0.01, reserve=0.02)
    with pytest.raises(GainError, match="horizon"):
        VectorEnergyTank(PotentialFeedforward(_Gravity()), _curl(1.0), dt=DT, horizon=0)


def test_the_tank_books_the_residual_by_the_step_power_rule_and_keeps_at_most_its_capacity():
    """Level i = min(level i-1 - dt g_i-1 . (v_i-1 + v_i) / 2, capacity), to rounding: the
    left- or right-point velocity would be off by the residual's work on the velocity's change."""
    from controllers import joint_step_power

    for sense in (1.0, -1.0):  # counter-clockwise the curl draws on the tank, clockwise it pays in
        tank = _tanked()
        law = JointImpedance(**GAINS, feedforward=tank)
        _, _, V, _ = drive(law, dt=DT, sense=sense, loops=1)
        h = tank.history()
        booked = DT * joint_step_power(h.applied, V)
        level = [tank.capacity]
        for b in booked[:-1]:
            level.append(min(level[-1] - b, tank.capacity))
        assert np.allclose(h.tank, level, rtol=0, atol=1e-12)
        assert h.tank.max() <= tank.capacity
    # and the rule matters here: the left-point booking drifts from it by more than rounding
    left = np.concatenate([[0.0], np.cumsum(DT * np.sum(h.applied * V, axis=1))[:-1]])
    mid = np.concatenate([[0.0], np.cumsum(booked)[:-1]])
    assert np.max(np.abs(left - mid)) > 1e-6
