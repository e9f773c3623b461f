"""The n-joint tank's dissipation credit (controllers.vector_credit; docs/arm.md section 14), on
the planted two-joint plant of test_vector_impedance (constant M, 0.01 N m s/rad per joint,
no gravity): the measured dissipation P is the plant's damping work in closed form; a curl
residual in the credited tank passes the verdict and gets more of its residual through
than without the credit; a credit that pays more than was dissipated is caught."""
import numpy as np
import pytest

from controllers import GainError, JointImpedance, PotentialFeedforward, VectorCreditTank, VectorEnergyTank

from .test_vector_impedance import DAMPING, M, _Gravity, _curl, verdict

GAINS = dict(K=np.diag([2.0, 1.0]), B=np.diag([0.05, 0.05]), theta_0=[0.0, 0.0])
DT = 2e-4


def _energy(theta, theta_dot):
    """The planted plant's load energy (J): kinetic only, it has no gravity."""
    return 0.5 * theta_dot @ M @ theta_dot


def drive(law, *, radius=0.4, period=1.0, loops=3, sense=1.0):
    """test_vector_impedance.drive, with the port's measurements handed to ``law.observe_port``
    before each call (tau_ext of the step before and the command applied over it, as
    testbed.run does)."""
    n = int(loops * period / DT)
    w = 2 * np.pi / period
    q, v, tau_ext, tau = np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2)
    Q, V, T = np.empty((n, 2)), np.empty((n, 2)), np.empty((n, 2))
    Minv = np.linalg.inv(M)
    observe = getattr(law, "observe_port", None)
    for i in range(n):
        t = i * DT
        if observe is not None:
            observe(np.zeros(2), tau_ext, tau)
        ref = radius * np.array([1 - np.cos(w * t), -sense * np.sin(w * t)])
        ref_dot = radius * w * np.array([np.sin(w * t), -sense * np.cos(w * t)])
        tau_ext = 50.0 * (ref - q) + 2.0 * (ref_dot - v)
        tau = law(t, q, v)
        Q[i], V[i], T[i] = q, v, tau_ext
        v = v + DT * Minv @ (tau + tau_ext - DAMPING * v)
        q = q + DT * v
    return DT * np.arange(n), Q, V, T


def _credited(cls=VectorCreditTank, **kw):
    return cls(PotentialFeedforward(_Gravity()), _curl(1.0), dt=DT, energy=_energy, capacity=0.05, **kw)


def test_the_measured_dissipation_is_the_plants_damping_work():
    tank = _credited()
    _, _, V, _ = drive(JointImpedance(**GAINS, feedforward=tank), loops=1)
    P = tank.dissipation()
    # the plant dissipates DAMPING |v|^2; eq. (1) books it with the step rule's mean velocity
    # (semi-implicit Euler: the damper acts on the new velocity)
    work = np.concatenate([[0.0], np.cumsum(DAMPING * np.sum(V[1:] * V[1:], axis=1) * DT)])
    assert P[-1] > 1e-3  # J: it is measurable
    assert np.max(np.abs(P - work)) < 1e-2 * P[-1]


def test_the_credit_lets_more_residual_through_and_stays_passive():
    plain = VectorEnergyTank(PotentialFeedforward(_Gravity()), _curl(1.0), dt=DT, capacity=0.05)
    credited = _credited()
    for tank in (plain, credited):
        law = JointImpedance(**GAINS, feedforward=tank)
        run = drive(law)
        v = verdict(law, run, extra_storage=tank.history().tank)
        assert v.passive, v
    # the loops' damping pays the curl: the credited tank lets through more of it
    assert credited.history().scale.mean() > 1.5 * plain.history().scale.mean()


class _OverCredit(VectorCreditTank):
    """A planted defect: twice the measured dissipation is credited."""

    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        self.efficiency = 2.0 * 0.9


def test_a_credit_beyond_the_dissipation_is_caught():
    """Without the law's damper (B = 0: its dissipation is slack the verdict would hide an
    over-credit in) the plant's own 0.01 N m s/rad is all there is to credit."""
    undamped = dict(GAINS, B=np.zeros((2, 2)))
    for cls, passive in ((VectorCreditTank, True), (_OverCredit, False)):
        tank = _credited(cls)
        law = JointImpedance(**undamped, feedforward=tank)
        assert verdict(law, drive(law), extra_storage=tank.history().tank).passive is passive, cls.__name__
    # and a credit that forgets the load's energy (H = 0) pays its kinetic swings out as dissipation
    tank = VectorCreditTank(PotentialFeedforward(_Gravity()), _curl(1.0), dt=DT, energy=lambda q, v: 0.0, capacity=0.05)
    law = JointImpedance(**GAINS, feedforward=tank)
    assert not verdict(law, drive(law), extra_storage=tank.history().tank).passive


def test_bad_credit_settings_are_refused():
    with pytest.raises(GainError, match="efficiency"):
        _credited(efficiency=1.0)
    with pytest.raises(GainError, match="energy"):
        VectorCreditTank(PotentialFeedforward(_Gravity()), _curl(1.0), dt=DT, energy=None)
